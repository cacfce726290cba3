"""`reproduce escapement-error`: the circular error apart from the escapement error, and
the escapement error against Airy's theorem for the four escapements.

The runs are noiseless RK4 with events (periods to ~1e-11 s), so the tolerances are
those of Airy's first order (tests/test_engine_escapements.py): for the escapements
whose torque is odd in the velocity, an error of order ε² of T0, ε = M/(I ω0² A); for
the two that push toward the centre, the remainder (A²/4 + ε)·|δT|.
"""

from __future__ import annotations

import numpy as np
import pytest

from horolab.config import clock_from_config
from horolab.figures import FIGURE_NAMES, figure_module
from horolab.figures.base import Context
from horolab.figures.common import fig5_config

_P = clock_from_config(fig5_config()).pendulum
#: I ω0², the gravity torque per radian of the fig5 pendulum, N m
STIFFNESS_NM = _P.inertia * _P.omega0**2


@pytest.fixture(scope="module")
def output(tmp_path_factory):
    ctx = Context(out_dir=tmp_path_factory.mktemp("fig"), quick=True, cache=False)
    return figure_module("escapement-error").compute(ctx)


def _series(output, name):
    t = output.table
    rows = t["series"] == name
    return {k: np.asarray(v[rows], dtype=float) for k, v in t.items() if k != "series"}


def test_registered_and_not_judged(output):
    assert "escapement-error" in FIGURE_NAMES
    assert output.numbers["verdict"].startswith("not judged, because")
    assert set(np.unique(output.table["series"])) == {
        "grasshopper",
        "chronometer",
        "deadbeat",
        "recoil",
    }


def test_amplitudes_are_where_the_torques_energy_balance_puts_them(output):
    mod = figure_module("escapement-error")
    t0 = output.numbers["small_amplitude_period_s"]
    for name, unit in mod.ESCAPEMENTS.items():
        s = _series(output, name)
        want = mod.amplitude_grid_rad(unit, len(s["torque_Nm"]))
        eps = s["torque_Nm"] / (STIFFNESS_NM * s["amplitude_rad"])
        np.testing.assert_array_less(np.abs(s["amplitude_rad"] / want - 1), 2 / mod.Q + eps)
        # the circular error is the free pendulum's at that amplitude, growing with it
        assert np.all(np.diff(s["circular_error_s"]) > 0)
        assert np.all(s["circular_error_s"] > 0) and t0 > 1.9


@pytest.mark.parametrize("name", ["chronometer", "deadbeat"])
def test_a_torque_odd_in_the_velocity_has_no_first_order_error(output, name):
    s = _series(output, name)
    t0 = output.numbers["small_amplitude_period_s"]
    eps = s["torque_Nm"] / (STIFFNESS_NM * s["amplitude_rad"])
    assert np.all(s["airy_escapement_error_s"] == 0.0)
    np.testing.assert_array_less(np.abs(s["escapement_error_s"]), eps**2 * t0)
    # far below the circular error the drive brings with the amplitude
    np.testing.assert_array_less(100 * np.abs(s["escapement_error_s"]), s["circular_error_s"])


@pytest.mark.parametrize("name", ["grasshopper", "recoil"])
def test_a_push_toward_the_centre_gains_as_airy_says(output, name):
    s = _series(output, name)
    err, airy, a = s["escapement_error_s"], s["airy_escapement_error_s"], s["amplitude_rad"]
    eps = s["torque_Nm"] / (STIFFNESS_NM * a)
    assert np.all(err < 0) and np.all(np.diff(err) < 0)  # gains, more with more drive
    np.testing.assert_array_less(np.abs(err - airy), (a**2 / 4 + eps) * np.abs(airy))
    dev = output.numbers[name]["max_rel_deviation_from_airy"]
    assert dev == pytest.approx(np.max(np.abs(err / airy - 1)))
