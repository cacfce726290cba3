"""The Δt-invariant integrator: RK4 with event location, in numba.

For steps far larger than the paper's 20 µs (milliseconds), with the noise given as
an intensity q (σ = √(q/Δt) per step, so its effect does not depend on Δt):

* each step is classical fourth-order Runge–Kutta for (α, ω) with the escapement
  torque and the noise torque held constant over it;
* when the escapement torque would change inside a step (the grasshopper relay
  reaching ±α_r, an impulse starting or ending at the edge of a lift, a memoryless
  form or the deadbeat's friction reversing at a turning point), the instant is
  located on the cubic Hermite interpolant of the tentative step and the step is split there, so the
  discontinuity falls on a sub-step boundary and costs no accuracy;
* energies are exact per segment for the piecewise-constant torques (M·Δα) and
  Simpson's rule on the Hermite interpolant of ω for the damping loss.

Order: 4 for the deterministic dynamics, escapement included (tested). The noise is
piecewise constant over Δt: the pendulum feels its spectrum near ω0, which differs
from white by a factor sinc²(ω0Δt/2) ≈ 1 − (ω0Δt)²/12, so period statistics carry
an O((ω0Δt)²) error — 3·10⁻⁶ at Δt = 2 ms for a 2 s pendulum.

Sines are :func:`horolab.engine.vecmath.sin_lane` (within 1.5 ulp of the C
library's), so the lane form of the scheme (:mod:`horolab.engine.lanes_events`)
computes the same bits in vector registers; a step is :func:`step_events`, which
both take.

It emits exactly the records of :mod:`horolab.engine.kernel` (same state layout),
so the driver and everything downstream are shared. One event per step is
resolved; a second one inside the remainder of the same step is taken at the
step's end (this needs ω·Δt comparable to the escapement's widths).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model import escapements as E
from .kernel import (
    A_MAX,
    A_MIN,
    ALPHA,
    C_AMAX,
    C_AMIN,
    C_EDISS,
    C_EIN,
    C_ENOISE,
    C_OMEGA,
    C_TIME,
    E_DISS,
    E_IN,
    E_NOISE,
    NCROSS,
    NTICK,
    OMEGA,
    RELAY,
    SIN,
    STEP,
    hermite_at,
    hermite_root,
    hermite_slope,
)
from .rules import escapement_torque, event_tick, noise_torque
from .vecmath import sin_lane, sin_small


@njit(cache=True, nogil=True, inline="always")
def rk4_stages(a, w, sin_a, h, k, c, f, exact):
    """One RK4 step of α' = ω, ω' = −k sin α − c ω + f (f held), length h, with
    ``sin_a`` = sin α at its start given (the previous step's end has it).

    Returns (α1, ω1, the largest |α| of the three inner stages). The sines are
    :func:`~horolab.engine.vecmath.sin_lane` (``exact`` true) or its small-angle
    branch :func:`~horolab.engine.vecmath.sin_small` alone, the same bits wherever
    the stages stay within |α| ≤ 1 (the lane kernel's vector pass,
    :mod:`horolab.engine.lanes_events`, checks that and redoes the other steps)."""
    k1a = w
    k1w = -k * sin_a - c * w + f
    a2 = a + 0.5 * h * k1a
    w2 = w + 0.5 * h * k1w
    k2a = w2
    k2w = -k * (sin_lane(a2) if exact else sin_small(a2)) - c * w2 + f
    a3 = a + 0.5 * h * k2a
    w3 = w + 0.5 * h * k2w
    k3a = w3
    k3w = -k * (sin_lane(a3) if exact else sin_small(a3)) - c * w3 + f
    a4 = a + h * k3a
    w4 = w + h * k3w
    k4a = w4
    k4w = -k * (sin_lane(a4) if exact else sin_small(a4)) - c * w4 + f
    a1 = a + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
    w1 = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
    return a1, w1, max(abs(a2), abs(a3), abs(a4))


@njit(cache=True, nogil=True)
def rk4_sin(a, w, sin_a, h, k, c, f):
    """:func:`rk4_stages` with the full sine: (α1, ω1)."""
    a1, w1, _ = rk4_stages(a, w, sin_a, h, k, c, f, True)
    return a1, w1


@njit(cache=True, nogil=True)
def omega_root(w0, w1, g0, g1, h):
    """θ where the Hermite interpolant of ω vanishes (a turning point)."""
    return hermite_root(w0, w1, g0, g1, h, 0.0)


@njit(cache=True, nogil=True)
def dissipation(gamma, w0, w1, g0, g1, h, th):
    """γ ∫ω² dt over [0, θh] of the segment, Simpson on the Hermite interpolant of ω."""
    wm = hermite_at(w0, w1, g0, g1, h, 0.5 * th)
    we = hermite_at(w0, w1, g0, g1, h, th)
    return gamma * th * h / 6.0 * (w0 * w0 + 4.0 * wm * wm + we * we)


@njit(cache=True, nogil=True)
def segment(acc, t0, a0, w0, sin_a0, h, k, c, gamma, inv_i, m, xi, cross, nc):
    """Integrate one segment with torques held; record crossings.

    Returns (a1, w1, sin α1, nc). ``acc`` = [E_in, E_diss, E_noise, α_max, α_min];
    ``t0`` = time at the segment start; ``sin_a0`` = sin α0.
    """
    f = (m + xi) * inv_i
    a1, w1 = rk4_sin(a0, w0, sin_a0, h, k, c, f)
    sin_a1 = sin_lane(a1)
    g0 = -k * sin_a0 - c * w0 + f
    g1 = -k * sin_a1 - c * w1 + f
    nc = record(acc, t0, a0, w0, a1, w1, g0, g1, h, gamma, m, xi, cross, nc)
    return a1, w1, sin_a1, nc


@njit(cache=True, nogil=True)
def record(acc, t0, a0, w0, a1, w1, g0, g1, h, gamma, m, xi, cross, nc):
    """The bookkeeping of a segment integrated from (α0, ω0) to (α1, ω1) with slopes
    g0, g1 of ω: extremes, energies, crossings (recorded in ``cross``). Returns nc."""
    # turning points
    if (w0 > 0.0 and w1 <= 0.0) or (w0 < 0.0 and w1 >= 0.0):
        th = omega_root(w0, w1, g0, g1, h)
        a_ext = hermite_at(a0, a1, w0, w1, h, th)
        if w0 > 0.0:
            acc[3] = max(acc[3], a_ext)
        else:
            acc[4] = min(acc[4], a_ext)
    d_total = dissipation(gamma, w0, w1, g0, g1, h, 1.0)
    da = a1 - a0
    if a0 < 0.0 and a1 >= 0.0 and nc < cross.shape[0]:
        th = hermite_root(a0, a1, w0, w1, h, 0.0)
        d_part = dissipation(gamma, w0, w1, g0, g1, h, th)
        cross[nc, C_TIME] = t0 + th * h
        cross[nc, C_EIN] = acc[0] + m * (0.0 - a0)
        cross[nc, C_EDISS] = acc[1] + d_part
        cross[nc, C_ENOISE] = acc[2] + xi * (0.0 - a0)
        cross[nc, C_AMAX] = acc[3]
        cross[nc, C_AMIN] = acc[4]
        cross[nc, C_OMEGA] = hermite_slope(a0, a1, w0, w1, h, th)
        nc += 1
        acc[0] = m * a1
        acc[1] = d_total - d_part
        acc[2] = xi * a1
        acc[3] = -np.inf
        acc[4] = np.inf
    else:
        acc[0] += m * da
        acc[1] += d_total
        acc[2] += xi * da
    return nc


@njit(cache=True, nogil=True)
def event_fraction(code, p1, s, a0, a1, w0, w1, g0, g1, h):
    """θ of the first instant in the step where the escapement torque changes; −1 if none."""
    best = 2.0
    if code == E.RELAY:
        level = p1 if s > 0.0 else -p1
        if (s > 0.0 and a1 >= level) or (s < 0.0 and a1 <= level):
            return hermite_root(a0, a1, w0, w1, h, level)
        return -1.0
    for level in (p1, -p1):
        if (a0 - level) * (a1 - level) <= 0.0 and a0 != a1:
            best = min(best, hermite_root(a0, a1, w0, w1, h, level))
    if w0 * w1 <= 0.0 and w0 != w1:
        best = min(best, omega_root(w0, w1, g0, g1, h))
    return best if best <= 1.0 else -1.0


@njit(cache=True, nogil=True, inline="always")
def step_events(code, esc, pend, t0, a0, w0, s, sin_a0, xi, acc, cross, nc, ticks, nt):
    """One step of the scheme from (α0, ω0, relay s, sin α0) with noise torque ξ, its
    records written: returns (α1, ω1, s, sin α1, nc, nt).

    ``esc`` = (p0, p1, p2), the escapement's parameters (``code`` its code); ``pend`` =
    (k, c, 1/I, γ, Δt); ``t0`` the step's start time; ``acc`` = [E_in, E_diss, E_noise,
    α_max, α_min] since the last crossing, updated. Crossings go to ``cross[nc]`` (at
    most two per step) and a tick to ``ticks[nt]``. The single clock's loop
    (:func:`integrate_chunk_events`) and the lane kernel's event pass
    (:mod:`horolab.engine.lanes_events`) both take their steps here."""
    p0, p1, p2 = esc
    k, c, inv_i, gamma, dt = pend
    m0 = escapement_torque(code, p0, p1, p2, a0, w0, s)
    f = (m0 + xi) * inv_i
    # the tentative step; where no event falls inside it, it is the step
    a1, w1 = rk4_sin(a0, w0, sin_a0, dt, k, c, f)
    sin_a1 = sin_lane(a1)
    g0 = -k * sin_a0 - c * w0 + f
    g1 = -k * sin_a1 - c * w1 + f
    th = -1.0
    if code != E.NONE:
        m_end = escapement_torque(code, p0, p1, p2, a1, w1, s)
        if code == E.RELAY or m_end != m0:
            th = event_fraction(code, p1, s, a0, a1, w0, w1, g0, g1, dt)
    if th < 0.0:
        nc = record(acc, t0, a0, w0, a1, w1, g0, g1, dt, gamma, m0, xi, cross, nc)
        return a1, w1, s, sin_a1, nc, nt
    am, wm, sin_am, nc = segment(
        acc, t0, a0, w0, sin_a0, th * dt, k, c, gamma, inv_i, m0, xi, cross, nc
    )
    if code == E.RELAY:
        # the relay always ticks where it flips
        emit, side = True, (1.0 if s > 0.0 else -1.0)
        s = -s
        m_after = p0 * s
    else:
        m_after = escapement_torque(code, p0, p1, p2, a1, w1, s)
        emit, side = event_tick(code, p1, a0, a1, wm, m0, m_after)
    if emit:
        ticks[nt, 0] = t0 + th * dt
        ticks[nt, 1] = side
        nt += 1
    a1, w1, sin_a1, nc = segment(
        acc, t0 + th * dt, am, wm, sin_am, (1.0 - th) * dt, k, c, gamma, inv_i, m_after, xi,
        cross, nc,
    )  # fmt: skip
    return a1, w1, s, sin_a1, nc, nt


@njit(cache=True, nogil=True)
def integrate_chunk_events(
    st, ist, raw, k, c, inv_i, gamma, dt, esc, ncode, npar, table, cross, ticks
):
    """Advance one clock by one step per entry of ``raw`` (its raw noise numbers), RK4
    with events; returns the steps done.

    ``st``, ``ist``: the clock's state (:mod:`horolab.engine.kernel`), advanced in
    place; ``k, c, inv_i, gamma, dt``: the pendulum and step (:func:`driver.kernel_args`);
    ``esc``: the escapement's (code, p0, p1, p2); ``ncode``, ``npar``, ``table``: the
    noise's. Records go to ``cross`` and ``ticks`` with counts in ``ist``; the call
    stops early when a buffer is (nearly) full."""
    code = int(esc[0])
    pars = (esc[1], esc[2], esc[3])
    pend = (k, c, inv_i, gamma, dt)
    a0 = st[ALPHA]
    w0 = st[OMEGA]
    s = st[RELAY]
    acc = np.empty(5)
    acc[0] = st[E_IN]
    acc[1] = st[E_DISS]
    acc[2] = st[E_NOISE]
    acc[3] = st[A_MAX]
    acc[4] = st[A_MIN]
    n = ist[STEP]
    nc = ist[NCROSS]
    nt = ist[NTICK]
    cap_c = cross.shape[0]
    cap_t = ticks.shape[0]
    done = 0
    sin_a0 = sin_lane(a0)
    for i in range(raw.shape[0]):
        if nc >= cap_c - 1 or nt >= cap_t:
            break
        xi = noise_torque(ncode, npar, table, raw[i])
        a0, w0, s, sin_a0, nc, nt = step_events(
            code, pars, pend, n * dt, a0, w0, s, sin_a0, xi, acc, cross, nc, ticks, nt
        )
        n += 1
        done += 1
    st[ALPHA] = a0
    st[OMEGA] = w0
    st[RELAY] = s
    st[SIN] = sin_a0
    st[E_IN] = acc[0]
    st[E_DISS] = acc[1]
    st[E_NOISE] = acc[2]
    st[A_MAX] = acc[3]
    st[A_MIN] = acc[4]
    ist[STEP] = n
    ist[NCROSS] = nc
    ist[NTICK] = nt
    return done
