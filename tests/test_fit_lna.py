"""The linear-noise period model behind ``horolab fit``: oracles and its own law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from horolab.config import apply_set, clock_from_config, load_preset
from horolab.errors import HorolabError
from horolab.fit.lna import Periodogram, linear_period_model


def _clock(*sets: str):
    cfg = load_preset("fig5")
    for s in sets:
        cfg = apply_set(cfg, s)
    return clock_from_config(cfg)


def test_small_amplitude_limits():
    """At small amplitude: 1 − ρ → 2π/Q, s_a² → qT/(2I²ω0²), s_p² → qT/(2I²A²ω0⁴).

    The corrections are O(A²) (the pendulum's anharmonicity) and O(M_F0) (the
    escapement's error in the period), so a 0.05 rad swing must agree to ~1e-3.
    """
    c = _clock("escapement.alpha_r_rad=0.01", "escapement.torque_Nm=0.00025")
    m = linear_period_model(c)
    p = c.pendulum
    w0, inertia, q = p.omega0, p.inertia, m.intensity_N2m2s
    a = m.amplitude_rad
    assert 0.02 < a < 0.08
    tol = 2 * a * a
    assert (1 - m.rho) == pytest.approx(2 * math.pi / p.quality_factor, rel=tol)
    assert m.amplitude_var_rad2 == pytest.approx(q * m.period_s / (2 * inertia**2 * w0**2), rel=tol)
    assert m.phase_var_s2 == pytest.approx(
        q * m.period_s / (2 * inertia**2 * a**2 * w0**4), rel=tol
    )


def test_slope_is_circular_plus_escapement_error():
    """g = dT/dA: the circular error T0·A/8 plus the relay's Airy term, and the relay
    alone (the paper's sign) flips the escapement's part only."""
    c = _clock()
    m = linear_period_model(c)
    a, p = m.amplitude_rad, c.pendulum
    circ = p.free_period_s(a * (1 + 1e-6)) - p.free_period_s(a * (1 - 1e-6))
    circ /= 2e-6 * a
    assert circ == pytest.approx(p.small_amplitude_period_s * a / 8, rel=a * a)
    esc = m.slope_s_per_rad - circ
    # d/dA [−k sqrt(1 − r²/A²) / A], k = 4 M_F0 / (I ω0³)
    mf, ar = c.escapement.torque_Nm, c.escapement.alpha_r_rad
    k = 4 * mf / (p.inertia * p.omega0**3)
    expect = -k * (
        ar**2 / (a**4 * math.sqrt(1 - (ar / a) ** 2)) - math.sqrt(1 - (ar / a) ** 2) / a**2
    )
    assert esc == pytest.approx(expect, rel=1e-5)


def test_spectrum_integrates_to_the_variance():
    m = linear_period_model(_clock())
    ac = m.autocovariance(4)
    assert ac[0] == pytest.approx(m.period_variance_s2(), rel=1e-6)
    # a correlated series: the amplitude's memory makes successive periods alike
    assert ac[1] > 0


def test_simulated_series_has_the_models_variance_and_correlation():
    """The model's own generator against its closed forms (4 standard errors)."""
    m = linear_period_model(_clock("noise.std_Nm=0.01", "pendulum.quality_factor=300"))
    rng = np.random.default_rng(11)
    runs = np.array([m.simulate(4000, rng) for _ in range(40)])
    d = runs - runs.mean(axis=1, keepdims=True)
    var = (d * d).mean(axis=1)
    c1 = (d[:, 1:] * d[:, :-1]).mean(axis=1)
    ac = m.autocovariance(1)
    se = var.std(ddof=1) / math.sqrt(var.size)
    assert abs(var.mean() - ac[0]) < 4 * se + 2 * ac[0] / 4000 * m.relaxation_periods
    r1 = c1 / var
    assert abs(r1.mean() - ac[1] / ac[0]) < 4 * r1.std(ddof=1) / math.sqrt(r1.size) + 0.01


def test_whittle_prefers_the_true_model():
    """The likelihood peaks near the Q that made the data (a sign check of the method)."""
    truth = _clock("noise.std_Nm=0.003", "pendulum.quality_factor=1000")
    m = linear_period_model(truth)
    pg = Periodogram(m.simulate(3000, np.random.default_rng(2)))
    qs = [250, 1000, 4000]
    ll = [
        pg.loglike(
            linear_period_model(_clock("noise.std_Nm=0.003", f"pendulum.quality_factor={q}"))
        )
        for q in qs
    ]
    assert ll[1] > ll[0] and ll[1] > ll[2]


def test_no_steady_swing_is_a_clear_error():
    with pytest.raises(HorolabError, match="no steady swing"):
        linear_period_model(_clock("escapement.torque_Nm=1e-9"))
