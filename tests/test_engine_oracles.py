"""Physics oracles for the fixed-step engine, tolerances from the scheme's error.

Velocity Verlet is second order for smooth forces: for a harmonic oscillator its
relative period error is (ω0 Δt)²/24 at leading order. The escapement torque is
discontinuous: a switch inside a step is resolved to within one step, so energy
per switch is exact only to within M_F0·|Δα_step| (first order in Δt).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from horolab import (
    ChronometerEscapement,
    Clock,
    DeadbeatEscapement,
    GrasshopperEscapement,
    Integration,
    NoEscapement,
    NoNoise,
    Pendulum,
    WhiteNoise,
    simulate,
)


def free_clock(amplitude: float, dt: float, q: float = 1e12) -> Clock:
    return Clock(
        Pendulum(quality_factor=q),
        NoEscapement(),
        NoNoise(),
        Integration(
            dt_s=dt, transient_periods=0, start="amplitude", initial_amplitude_rad=amplitude
        ),
    )


@pytest.mark.parametrize("amplitude", [0.01, 0.5, 2.0, 3.0])
def test_free_period_matches_agm(amplitude):
    dt = 1e-4
    clock = free_clock(amplitude, dt)
    r = simulate(clock, periods=3, seed=0)
    exact = clock.pendulum.free_period_s(amplitude)
    w0dt = clock.pendulum.omega0 * dt
    # leading-order Verlet error for the harmonic case is (ω0Δt)²/24; the pendulum's
    # local stiffness ω0² cos α never exceeds ω0², but at large amplitude the slow
    # passage near the top weights the error differently: allow (ω0Δt)²/6 (4× harmonic)
    tol = w0dt**2 / 6
    rel = np.abs(r.periods["period_s"] / exact - 1)
    assert np.all(rel < tol), (rel, tol)
    # and it is not accidentally exact: the error is of the expected order
    assert rel.max() > w0dt**2 / 1000 or amplitude < 0.1


def test_scheme_is_second_order():
    """Fit log(period error) against log Δt: slope 2 for velocity Verlet."""
    dts = np.array([8e-4, 4e-4, 2e-4, 1e-4])
    errs = []
    for dt in dts:
        clock = free_clock(1.0, dt)
        r = simulate(clock, periods=2, seed=0)
        errs.append(abs(r.periods["period_s"][0] - clock.pendulum.free_period_s(1.0)))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.1)


def _steady(esc, q=4000.0, dt=2e-5, periods=5, transient=3, noise=None):
    clock = Clock(
        Pendulum(quality_factor=q),
        esc,
        noise or NoNoise(),
        Integration(dt_s=dt, transient_periods=transient),
    )
    return clock, simulate(clock, periods=periods, seed=1)


@pytest.mark.parametrize("torque, alpha_r", [(0.002, 0.05), (0.005, 0.3), (0.01, 0.5)])
def test_grasshopper_energy_per_cycle(torque, alpha_r):
    clock, r = _steady(GrasshopperEscapement(torque, alpha_r))
    w_max = clock.pendulum.omega0 * r.summary["mean_amplitude_rad"] * 1.1
    tol = 2 * torque * w_max * clock.integration.dt_s  # two switches, each within one step
    assert r.summary["mean_amplitude_rad"] > alpha_r
    np.testing.assert_allclose(r.periods["energy_in_J"], 4 * torque * alpha_r, rtol=0, atol=tol)


def test_paper_literal_form_takes_energy_out():
    torque, alpha_r = 0.002, 0.05
    clock = Clock(
        Pendulum(quality_factor=1e9),
        GrasshopperEscapement(torque, alpha_r, form="paper"),
        NoNoise(),
        Integration(dt_s=2e-5, transient_periods=0, start="amplitude", initial_amplitude_rad=0.4),
    )
    r = simulate(clock, periods=5, seed=1)
    tol = 2 * torque * clock.pendulum.omega0 * 0.45 * clock.integration.dt_s
    np.testing.assert_allclose(r.periods["energy_in_J"], -4 * torque * alpha_r, rtol=0, atol=tol)
    assert np.all(np.diff(r.periods["amplitude_rad"]) < 0)


@pytest.mark.parametrize("swings, impulses", [("one", 1), ("both", 2)])
def test_chronometer_energy_per_cycle(swings, impulses):
    torque, half = 0.02, 0.02
    clock, r = _steady(ChronometerEscapement(torque, half, swings))
    tol = impulses * 2 * torque * clock.pendulum.omega0 * 0.5 * clock.integration.dt_s
    np.testing.assert_allclose(
        r.periods["energy_in_J"], impulses * torque * 2 * half, rtol=0, atol=tol
    )
    assert np.all(r.periods["ticks"] == impulses)


def test_steady_amplitude_small_amplitude_formula():
    """A² = 4 Q α_r M_F0 / (π I ω0²), reached from a start 50 % too high."""
    q, alpha_r, target = 500.0, 0.02, 0.03
    pend = Pendulum(quality_factor=q)
    torque = target**2 * math.pi * pend.inertia * pend.omega0**2 / (4 * q * alpha_r)
    clock = Clock(
        pend,
        GrasshopperEscapement(torque, alpha_r),
        NoNoise(),
        Integration(
            dt_s=2e-4, transient_periods=800, start="amplitude", initial_amplitude_rad=1.5 * target
        ),
    )
    r = simulate(clock, periods=10, seed=0)
    formula = math.sqrt(4 * q * alpha_r * torque / (math.pi * pend.inertia * pend.omega0**2))
    # After 800 periods (10 relaxation times Q/2π) the start is forgotten. The formula is
    # leading order: the relay's in-phase torque stiffens the pendulum by
    # δω²/ω0² = (A/Qα_r)·√(1 − α_r²/A²), and dissipation ∝ ω, so δA/A ≈ −¼ of that;
    # the pendulum's nonlinearity adds ≈ A²/16. Allow twice the first plus the second.
    first_order = target / (4 * q * alpha_r) * math.sqrt(1 - (alpha_r / target) ** 2)
    tol = 2 * first_order + target**2 / 16
    amp = np.mean(r.periods["amplitude_rad"])
    assert abs(amp / formula - 1) < tol
    assert abs(amp / clock.predicted_amplitude_rad() - 1) < tol


def test_action_ratio_is_good_to_an_ulp():
    """ρ(m) = (E − m1 K)/(πm/4) by Legendre's AGM sums against the same sums in 50
    digits (1 ulp for m ≤ ½, a few beyond), and against scipy's E and K, whose
    difference loses digits at small m (so at 1e-13); the series below m = 0.01 meets
    the AGM form there."""
    from decimal import Decimal, localcontext

    from scipy.special import ellipe, ellipkm1

    from horolab.model.pendulum import _action_ratio

    def reference(m: float) -> float:
        with localcontext() as ctx:
            ctx.prec = 50
            md = Decimal(m)
            a, b, c, total, weight = Decimal(1), (1 - md).sqrt(), md.sqrt(), Decimal(0), 1
            for _ in range(30):
                a, b, c = (a + b) / 2, (a * b).sqrt(), c * c / (2 * (a + b))
                total += weight * c * c
                weight *= 2
            return float((1 - 2 * total / md) / a)

    for m in np.linspace(0.01, 0.99, 99):
        m = float(m)
        r = _action_ratio(m, 1.0 - m)
        assert r == pytest.approx(reference(m), rel=(1.2 if m <= 0.5 else 4) * 2.0**-52)
        closed = (ellipe(m) - (1.0 - m) * ellipkm1(1.0 - m)) / (0.25 * math.pi * m)
        assert r == pytest.approx(closed, rel=1e-13)
    assert _action_ratio(1.0, 0.0) == 4.0 / math.pi  # E(1) = 1, m1 K → 0
    below, above = _action_ratio(0.01 - 1e-17, 0.99), _action_ratio(0.01, 0.99)
    assert below == pytest.approx(above, rel=1e-15)


@pytest.mark.parametrize("amplitude", [1e-4, 0.05, 0.19, 0.21, 1.0, 2.5, 3.1])
def test_dissipation_per_cycle_is_the_quadrature_of_the_orbit(amplitude):
    """The closed form 16γω0(E − (1 − m)K) (series below m = 0.01) against the integral
    γ∮α'dα done numerically in the angle φ of α = A sin φ on the exact orbit, with
    cos α − cos A = 2 sin((A − α)/2) sin((A + α)/2) (no cancellation at small A)."""
    from scipy.integrate import quad

    p = Pendulum(quality_factor=700.0)

    def speed(phi: float) -> float:
        al = amplitude * math.sin(phi)
        gap = 2.0 * math.sin(0.5 * (amplitude - al)) * math.sin(0.5 * (amplitude + al))
        return p.omega0 * math.sqrt(2.0 * max(gap, 0.0)) * amplitude * math.cos(phi)

    val, err = quad(speed, -0.5 * math.pi, 0.5 * math.pi, epsabs=0, epsrel=1e-13, limit=200)
    assert p.dissipation_per_cycle_J(amplitude) == pytest.approx(
        2.0 * p.damping_Nms * val, rel=1e-12
    )
    # the harmonic limit π I ω0² A² / Q, with its first correction (1 − 5A²/96)
    if amplitude < 0.1:
        harmonic = math.pi * p.inertia * p.omega0**2 * amplitude**2 / p.quality_factor
        assert p.dissipation_per_cycle_J(amplitude) == pytest.approx(
            harmonic * (1 - 5 * amplitude**2 / 96), rel=amplitude**4
        )


@pytest.mark.parametrize("q", [50.0, 1000.0, 20000.0])
def test_constant_work_amplitude_is_the_root_of_the_energy_balance(q):
    """The relay's and the chronometer's work per period is constant above threshold:
    their steady amplitude comes from the fixed point m = c/ρ(m) of the dissipation
    (no root finder). It equals scipy's brentq root of W(A) − D(A) to brentq's own
    tolerance, over torques from a swing at threshold to one beyond π/2 (where the
    fixed point declines and brentq answers, None included past the top)."""
    from scipy.optimize import brentq

    from horolab.model.clock import steady_amplitude_rad

    p = Pendulum(length_m=0.5, quality_factor=q)
    fast = 0
    for torque in np.geomspace(1e-6, 0.5, 60).tolist():
        for esc in (GrasshopperEscapement(torque, 0.05), ChronometerEscapement(torque, 0.05)):
            lo, hi = 0.05 * (1 + 1e-9), math.pi * (1 - 1e-9)

            def balance(a, esc=esc):
                return esc.energy_per_cycle_J(a) - p.dissipation_per_cycle_J(a)

            root = None
            if balance(lo) > 0 and balance(hi) <= 0:
                root = brentq(balance, lo, hi, xtol=1e-14, rtol=1e-13)
            got = steady_amplitude_rad(p, esc)
            a = p.amplitude_dissipating_rad(esc.work_above_threshold_J())
            fast += a is not None and a > lo
            if root is None:
                assert got is None
            else:
                assert got == pytest.approx(root, rel=2e-13, abs=2e-14)
                # the fixed point serves every swing below π/2
                assert (a is not None) == (root <= 0.5 * math.pi)
    assert fast >= 20
    # an amplitude-dependent work has no fixed point: brentq alone
    assert DeadbeatEscapement(0.01, 0.1).work_above_threshold_J() is None
    assert GrasshopperEscapement(0.01, 0.05, form="paper").work_above_threshold_J() is None


def test_steady_amplitude_large_amplitude_energy_balance():
    clock, r = _steady(GrasshopperEscapement(0.01, 0.3), q=300.0, dt=1e-4, transient=300)
    # energy balance of the undamped orbit; corrections are O(1/Q) in the orbit shape
    assert r.summary["mean_amplitude_rad"] == pytest.approx(
        clock.predicted_amplitude_rad(), rel=3 / clock.pendulum.quality_factor
    )


def test_energy_balance_in_steady_state_with_noise():
    clock, r = _steady(
        GrasshopperEscapement(0.002, 0.05), periods=200, transient=20, noise=WhiteNoise(std_Nm=1e-3)
    )
    t = r.periods
    diss = t["energy_dissipated_J"]
    # the per-period identity in + noise − dissipated = ΔE holds to the scheme's
    # energy error, bounded by (ω0Δt)²·E per period boundary
    e = (
        0.5
        * clock.pendulum.inertia
        * (clock.pendulum.omega0 * r.summary["mean_amplitude_rad"]) ** 2
    )
    w0dt = clock.pendulum.omega0 * clock.integration.dt_s
    resid = t["energy_in_J"] + t["energy_noise_J"] - diss - t["energy_change_J"]
    assert np.max(np.abs(resid)) < 2 * w0dt**2 * e
    # supplied = dissipated, up to the change of stored energy over the record
    supplied = np.sum(t["energy_in_J"] + t["energy_noise_J"])
    stored = np.sum(t["energy_change_J"])
    assert abs(supplied - np.sum(diss) - stored) < 2 * w0dt**2 * e * len(diss)
    assert abs(supplied / np.sum(diss) - 1) < 1e-3


def test_free_decay_at_the_rate_set_by_q():
    q = 50.0
    clock = free_clock(0.05, 1e-4, q=q)
    r = simulate(clock, periods=30, seed=0)
    amp = r.periods["amplitude_pos_rad"]
    slope = np.polyfit(np.arange(len(amp)), np.log(amp), 1)[0]
    # linear theory: log decrement per period π/Q·(1 + 1/8Q²); nonlinearity ~A²/8
    expected = -math.pi / q
    assert slope == pytest.approx(expected, rel=1e-3)
