"""The linear-noise theory of N drawn beside Fig. 5: its limits and its escapement term."""

from __future__ import annotations

import math

import numpy as np
import pytest

from horolab.figures.accuracy_theory import accuracy_linear_noise, record_fraction

FIG5 = {
    "inertia_kg_m2": 1.0,
    "omega0_rad_per_s": math.sqrt(9.80665),
    "alpha_r_rad": 0.05,
    "noise_intensity_Nm2_s": (1e-3) ** 2 * 2e-5,
}


def theory(a, m0, q):
    return accuracy_linear_noise(np.asarray(a), np.asarray(m0), quality_factor=q, **FIG5)


def test_phase_diffusion_gives_n_linear_in_the_entropy_per_period():
    a = np.array([0.06, 0.1, 0.2])
    out = theory(a, 1e-3, 4000.0)
    np.testing.assert_allclose(out["N_phase"] / a**2, out["N_phase"][0] / a[0] ** 2, rtol=1e-12)
    # N_φ = 4 I ω0 Q Θ ΔS/(σ²Δt) with ΔS = π I ω0² A²/(Q Θ): Θ cancels
    w, i, d = FIG5["omega0_rad_per_s"], FIG5["inertia_kg_m2"], FIG5["noise_intensity_Nm2_s"]
    theta = 300.0
    ds = math.pi * i * w**2 * a**2 / (4000.0 * theta)
    np.testing.assert_allclose(out["N_phase"], 4 * i * w * 4000.0 * theta * ds / d, rtol=1e-12)
    # at equal ΔS (A² ∝ Q), N_φ ∝ Q: the paper's "4× smaller" for Q = 1000 against 4000
    lo = theory([0.05 * 1.5], 1e-3, 1000.0)["N_phase"]
    hi = theory([0.05 * 3.0], 1e-3, 4000.0)["N_phase"]
    assert hi / lo == pytest.approx(4.0, rel=1e-12)


def test_amplitude_feed_through_lowers_n_more_at_large_amplitude_and_high_q():
    a = np.array([0.07, 0.15, 0.3])
    for q in (1000.0, 4000.0):
        out = theory(a, math.pi * a**2 * FIG5["omega0_rad_per_s"] ** 2 / (4 * q * 0.05), q)
        loss = out["N"] / out["N_phase"]
        assert np.all(loss <= 1.0) and np.all(np.diff(loss) < 0)
    at = 0.3
    m = [math.pi * at**2 * FIG5["omega0_rad_per_s"] ** 2 / (4 * q * 0.05) for q in (1e3, 4e3)]
    r1 = theory([at], m[0], 1000.0)
    r4 = theory([at], m[1], 4000.0)
    assert (r4["N"] / r4["N_phase"])[0] < (r1["N"] / r1["N_phase"])[0]
    assert math.isnan(theory([0.04], 1e-3, 1000.0)["N"][0])  # below α_r: no clock


def test_escapement_term_is_the_first_harmonic_of_the_grasshopper_torque():
    """dT/dA from the describing function against a numerical Fourier integral."""
    w, i, ar = FIG5["omega0_rad_per_s"], FIG5["inertia_kg_m2"], FIG5["alpha_r_rad"]
    m0 = 2e-3
    t0 = 2 * math.pi / w
    psi = (np.arange(2_000_000) + 0.5) * (2 * math.pi / 2_000_000)

    def period(a):
        alpha, vel = a * np.cos(psi), -np.sin(psi)
        torque = -m0 * np.sign(alpha - ar * np.sign(vel))  # the driving form (docs/model.md, C1)
        k = -np.mean(torque * np.cos(psi)) * 2 / a  # in-phase part: extra stiffness
        return t0 * (1 - k / (2 * i * w**2))

    a, h = 0.12, 2e-3
    numeric = (period(a + h) - period(a - h)) / (2 * h)
    out = theory([a], m0, 4000.0)
    assert out["dT_dA_s_per_rad"][0] - t0 * a / 8 == pytest.approx(numeric, rel=1e-3)


def test_record_fraction_against_a_simulated_ar1_process():
    """The share of an AR(1) variance a record of n samples sees about its own mean."""
    rng = np.random.default_rng(3)
    tau, n, m = 50.0, 200, 4000
    r = math.exp(-1 / tau)
    x = np.empty((m, n))
    x[:, 0] = rng.standard_normal(m)
    for i in range(1, n):
        x[:, i] = r * x[:, i - 1] + math.sqrt(1 - r * r) * rng.standard_normal(m)
    s2 = x.var(axis=1, ddof=1)
    expected = record_fraction(n, tau)
    assert abs(s2.mean() - expected) < 4 * s2.std(ddof=1) / math.sqrt(m)
    assert record_fraction(10**5, 10.0) == pytest.approx(1.0, abs=1e-3)  # long record
    assert record_fraction(20, 1e4) < 0.01  # short record: almost none
