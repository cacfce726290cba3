"""GasParams: the paper's defaults, validation, and the energy-balance prediction."""

from __future__ import annotations

import math

import pytest

from horolab.errors import HorolabError
from horolab.gas import GasParams, predicted_heating_time, predicted_temperature


def test_defaults_are_the_papers():
    p = GasParams()
    assert (p.n_particles, p.diameter, p.length, p.restitution) == (10, 0.01, 1.0, 0.999)
    assert (p.dt, p.kick_sd, p.kick) == (0.01, 0.01, "normal")
    assert p.free_length == pytest.approx(0.9)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"n_particles": 0}, "n_particles = 0"),
        ({"n_particles": 2.5}, "n_particles"),
        ({"n_particles": 101}, "do not fit"),
        ({"diameter": 0.0}, "diameter"),
        ({"restitution": 0.0}, r"restitution = 0.0 must be in \(0, 1\]"),
        ({"restitution": 1.01}, "restitution"),
        ({"wall_restitution": -1.0}, "wall_restitution"),
        ({"dt": -0.01}, "dt"),
        ({"kick_sd": -1.0}, "kick_sd"),
        ({"kick_sd": math.nan}, "kick_sd"),
        ({"kick": "cauchy"}, "kick = 'cauchy'"),
        ({"steps": 0}, "steps"),
        ({"initial_kT": -0.1}, "initial_kT"),
        ({"length": math.inf}, "length"),
    ],
)
def test_bad_values_raise_one_line_errors(changes, match):
    with pytest.raises(HorolabError, match=match) as info:
        GasParams(**changes)
    assert "\n" not in str(info.value)


def test_predicted_temperature_formula():
    p = GasParams()
    expected = (math.sqrt(math.pi) * 0.9 * 1e-4 / (2 * 0.01 * 9 * (1 - 0.999**2))) ** (2 / 3)
    assert predicted_temperature(p) == pytest.approx(expected, rel=1e-12)
    assert predicted_temperature(p) == pytest.approx(0.5814, abs=1e-4)
    assert predicted_temperature(p.replace(restitution=1.0)) == math.inf
    assert predicted_temperature(p.replace(kick_sd=0.0)) == 0.0
    # kT ~ (kick_sd^2 / (1 - eps^2))^(2/3)
    r = predicted_temperature(p.replace(kick_sd=0.02)) / predicted_temperature(p)
    assert r == pytest.approx(4 ** (2 / 3), rel=1e-12)


def test_predicted_heating_time():
    p = GasParams()
    assert predicted_heating_time(p) == pytest.approx(101.27, abs=0.05)
    assert predicted_heating_time(p.replace(initial_kT=predicted_temperature(p))) == 0.0
    assert math.isnan(predicted_heating_time(p.replace(kick_sd=0.0)))


@pytest.mark.parametrize(
    "changes",
    [{"dt": 1e300}, {"dt": 1e4}, {"dt": 0.01, "initial_kT": 1e6}],
)
def test_a_step_that_crosses_the_box_is_refused(changes):
    refused = r"dt = .*across the whole free length.*use dt <="
    with pytest.raises(HorolabError, match=refused) as info:
        GasParams(**changes)
    assert "\n" not in str(info.value)


def test_the_suggested_step_limit_is_accepted_and_just_above_refused():
    import re

    with pytest.raises(HorolabError) as info:
        GasParams(dt=1e4)
    limit = float(re.search(r"use dt <= ([0-9.e+-]+)", str(info.value)).group(1))
    GasParams(dt=limit * 0.99)
    with pytest.raises(HorolabError):
        GasParams(dt=limit * 1.02)
