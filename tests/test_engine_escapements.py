"""Oracles for the deadbeat and the recoil escapement: energy per cycle, energy balance,
and the escapement error against the drive torque compared with Airy's theorem.

Tolerances come from the errors of the methods:

* energy per period: the fixed step resolves each switch of the torque to within a
  step, so a switch of size |ΔM| books its work to within |ΔM|·ω·Δt (Verlet's other
  errors are O(Δt²) and far smaller here);
* steady amplitude: the energy balance W(A) = D(A) is taken on the free, undamped
  orbit; the escapement and the damping deform the orbit by ε = M/(I ω0² A) (the
  escapement's torque against gravity's at the amplitude) and by O(1/Q);
* Airy's theorem is first order in the torque and evaluated on the harmonic orbit:
  its remainder is O(ε) of δT from the second order in M, and O(A²) of δT from the
  orbit's anharmonicity (the orbit's frequency alone enters as ω(A)³ = ω0³(1 −
  3A²/16), so A²/4 bounds that part). The deadbeat's first order vanishes, so what
  is left is the second order: of order ε² of the period.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from horolab import Clock, Integration, NoNoise, Pendulum, simulate
from horolab.config import clock_from_config, clock_to_config
from horolab.model.escapements import DeadbeatEscapement, RecoilEscapement

Q = 4000.0
DT = 2e-5


def _steady(esc, q=Q, dt=DT, periods=6, transient=2, **integ):
    clock = Clock(
        Pendulum(quality_factor=q),
        esc,
        NoNoise(),
        Integration(dt_s=dt, transient_periods=transient, **integ),
    )
    return clock, simulate(clock, periods=periods, seed=0)


def _epsilon(clock: Clock, amplitude: float) -> float:
    p = clock.pendulum
    return clock.escapement.torque_Nm / (p.inertia * p.omega0**2 * amplitude)


def test_config_keys_and_literature_defaults():
    d = clock_from_config({"escapement": {"kind": "deadbeat", "torque_Nm": 2e-4}}).escapement
    assert isinstance(d, DeadbeatEscapement)
    assert d.lift_angle_rad == pytest.approx(math.radians(2.0))
    assert 0.1 <= d.friction_coefficient <= 0.15
    r = clock_from_config(
        {"escapement": {"kind": "recoil", "torque_Nm": 3e-4, "lift_angle_rad": 0.06}}
    ).escapement
    assert isinstance(r, RecoilEscapement) and r.half_lift_rad == pytest.approx(0.03)
    assert clock_from_config(clock_to_config(Clock(escapement=d))).escapement == d
    assert d.kernel_params() == (5, 2e-4, d.half_lift_rad, d.friction_coefficient)
    assert r.kernel_params() == (6, 3e-4, 0.03, 0.0)


@pytest.mark.parametrize("torque", [1e-4, 4e-4])
def test_deadbeat_energy_per_cycle(torque):
    esc = DeadbeatEscapement(torque, math.radians(2.0), 0.1)
    clock, r = _steady(esc)
    amp = r.periods["amplitude_rad"]
    assert np.all(amp > esc.half_lift_rad)
    mu = esc.friction_coefficient
    w_max = clock.pendulum.omega0 * amp.max() * 1.1
    # four switches per period (in and out of the lift on both sides), each of (1 + μ)M
    tol = 4 * (1 + mu) * torque * w_max * DT
    want = np.array([esc.energy_per_cycle_J(a) for a in amp])
    np.testing.assert_allclose(r.periods["energy_in_J"], want, rtol=0, atol=tol)
    # the locking friction is there, and far above the tolerance
    friction = 4 * mu * torque * (amp - esc.half_lift_rad)
    assert np.all(friction > 20 * tol)
    assert np.all(r.periods["ticks"] == 2)


@pytest.mark.parametrize("torque", [2e-4, 8e-4])
def test_recoil_energy_per_cycle(torque):
    esc = RecoilEscapement(torque, math.radians(3.0))
    clock, r = _steady(esc)
    amp = r.periods["amplitude_rad"]
    w_max = clock.pendulum.omega0 * amp.max() * 1.1
    # two switches per period (out of the lift on either side), each of 2M
    tol = 2 * 2 * torque * w_max * DT
    # the push back beyond the lift returns what it takes: only the lift's 4Mλ/2
    np.testing.assert_allclose(
        r.periods["energy_in_J"], 4 * torque * esc.half_lift_rad, rtol=0, atol=tol
    )
    assert 4 * torque * (amp.min() - esc.half_lift_rad) > 20 * tol
    assert np.all(r.periods["ticks"] == 2)
    # the wheel ticks where the pallets are released, at ±λ/2 alternately
    assert np.all(np.abs(np.diff(r.ticks["side"])) == 2)


@pytest.mark.parametrize(
    "esc",
    [DeadbeatEscapement(5e-3, math.radians(2.0), 0.1), RecoilEscapement(5e-3, math.radians(3.0))],
    ids=["deadbeat", "recoil"],
)
def test_steady_amplitude_is_the_energy_balance(esc):
    """Started 20 % above the predicted amplitude, relaxed over 400 periods at Q = 300
    (a deviation decays by 2π/Q per period: to 10⁻⁴ of itself)."""
    q = 300.0
    predicted = Clock(Pendulum(quality_factor=q), esc).predicted_amplitude_rad()
    clock, r = _steady(
        esc,
        q=q,
        dt=1e-4,
        periods=5,
        transient=400,
        start="amplitude",
        initial_amplitude_rad=1.2 * predicted,
    )
    amp = float(np.mean(r.periods["amplitude_rad"]))
    tol = 2 / q + _epsilon(clock, amp)
    assert amp == pytest.approx(predicted, rel=tol)


TORQUES = {"deadbeat": (5e-5, 1e-4, 2e-4, 4e-4), "recoil": (1e-4, 2e-4, 4e-4, 8e-4, 1.6e-3)}


def _errors(make, torques):
    """Per drive torque: (amplitude, escapement error T − T_free(A), Airy's δT, ε, T0)."""
    out = []
    for m in torques:
        clock, r = _steady(make(m))
        a = float(np.mean(r.periods["amplitude_rad"]))
        p = clock.pendulum
        err = float(np.mean(r.periods["period_s"])) - p.free_period_s(a)
        airy = clock.escapement.escapement_error_s(p, a)
        out.append((a, err, airy, _epsilon(clock, a), p.small_amplitude_period_s))
    return out


def test_deadbeat_keeps_the_free_pendulums_period_to_second_order():
    """Airy: a torque odd in the velocity has no first-order error; what is left is of
    order ε² of the period. The circular error (the AGM period at the amplitude) is
    far larger, and grows with the drive."""
    rows = _errors(lambda m: DeadbeatEscapement(m, math.radians(2.0), 0.1), TORQUES["deadbeat"])
    circular = []
    for a, err, airy, eps, t0 in rows:
        assert airy == 0.0
        assert abs(err) < eps**2 * t0, (a, err, eps**2 * t0)
        circular.append(Pendulum(quality_factor=Q).free_period_s(a) - t0)
        assert circular[-1] > 100 * eps**2 * t0
    assert np.all(np.diff(circular) > 0)


def test_recoil_gains_with_the_drive_as_airy_says():
    """The push toward the centre is an added stiffness: the clock runs fast of its free
    pendulum, more with more drive, as Airy's first order within its remainder
    (A²/4 + ε)·|δT|; the remainder is far below the effect, and below the deadbeat's
    bound only for the deadbeat."""
    rows = _errors(lambda m: RecoilEscapement(m, math.radians(3.0)), TORQUES["recoil"])
    errs = []
    for a, err, airy, eps, t0 in rows:
        assert airy < 0 and err < 0
        assert abs(err - airy) < (a**2 / 4 + eps) * abs(airy), (a, err, airy)
        # an effect of first order: far outside the second-order band of the deadbeat
        assert abs(err) > 100 * eps**2 * t0
        errs.append(err)
    assert np.all(np.diff(errs) < 0)  # gains more with more drive
