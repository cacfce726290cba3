"""The fixed-step scheme, and the record helpers that every kernel shares.

The scheme runs in the lane kernel (:mod:`horolab.engine.lanes`); this module holds
its definition, the escapement and noise torques in their scalar form (the event
scheme uses them), the event location on the step's Hermite interpolant, and the
writing of crossing records.

Scheme (the paper's fixed step Δt, noise ξ_n held over the step; docs/model.md, C5). With
k = m g L / I, c = γ / I and M_E the escapement torque::

    ω½      = ω_n + Δt/2 · (−k sin α_n − c ω_n + (M_E(α_n, ω_n) + ξ_n)/I)
    α_{n+1} = α_n + Δt · ω½
    ω_{n+1} = (ω½ + Δt/2 · (−k sin α_{n+1} + (M_E(α_{n+1}, ω½) + ξ_n)/I)) / (1 + c Δt/2)

i.e. kick–drift–kick velocity Verlet with the damping taken trapezoidally: second
order for smooth forces. The grasshopper relay state is updated after the drift,
so the second half-kick already sees the switched torque.

The kernels emit compact records instead of a trajectory:

* *crossings* (upward zero crossings of α, the period boundaries), each with the
  escapement work, damping loss and noise work accumulated since the previous one,
  the extreme angles reached since then, and ω at the crossing (so the mechanical
  energy ½Iω² there closes the energy balance);
* *ticks*, the moments the escapement torque switches (the pallet the microphone
  hears), with the side (+1: at +α_r / impulse while α' > 0; −1: the other).

Times are located inside the step on the cubic Hermite interpolant through
(α_n, ω_n), (α_{n+1}, ω_{n+1}); turning points by constant-acceleration
interpolation of ω. Time is computed as (n + θ)·Δt, never by summing Δt.

State arrays of the event scheme (carried between calls, so a run can be cut into
any chunks; the lane kernel keeps the same fields in its own layout):

* ``st`` float64[ST_SIZE]: α, ω, relay s, sin α, E_in, E_diss, E_noise, α_max, α_min
* ``ist`` int64[IST_SIZE]: steps done, crossings written, ticks written
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into st
ALPHA, OMEGA, RELAY, SIN, E_IN, E_DISS, E_NOISE, A_MAX, A_MIN = range(9)
ST_SIZE = 9
# indices into ist
STEP, NCROSS, NTICK = range(3)
IST_SIZE = 3
# columns of the crossing buffer
C_TIME, C_EIN, C_EDISS, C_ENOISE, C_AMAX, C_AMIN, C_OMEGA = range(7)
C_COLS = 7


@njit(cache=True, nogil=True, inline="always")
def sign(x: float) -> float:
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def escapement_torque(code, p0, p1, p2, alpha, omega, relay):
    """Escapement torque M_E, N m (codes in :mod:`horolab.model.escapements`)."""
    if code == 1:
        return p0 * relay
    if code == 2 or code == 3:
        g = sign(alpha - p1 * sign(omega))
        return -p0 * g if code == 2 else p0 * g
    if code == 4:
        if abs(alpha) < p1 and (p2 > 0.5 or omega > 0.0):
            return p0 * sign(omega)
        return 0.0
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def noise_torque_scalar(code, p0, p1, p2, p3, p4, table, r):
    """Noise torque M_N from one raw random number r (normal or uniform), N m.

    ``p0..p4`` are the noise's kernel parameters (:mod:`horolab.model.noise`).
    """
    if code == 1:
        return p0 * r
    if code == 2:
        u = r
        sgn = 1.0
        if p3 == 1.0:
            u = 2.0 * r
            if u >= 1.0:
                u -= 1.0
                sgn = -1.0
        v = p2 * u
        val = p0 * v * math.exp(-p1 * v * v)
        if p3 == 1.0:
            return sgn * val
        if p3 == 2.0:
            return val - p4
        return val
    if code == 3:
        n = table.shape[0]
        i = int(r * n)
        if i >= n:
            i = n - 1
        return p0 * table[i]
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def noise_torque(code, p, table, r):
    """:func:`noise_torque_scalar` with the parameters as an array ``p``."""
    return noise_torque_scalar(code, p[0], p[1], p[2], p[3], p[4], table, r)


@njit(cache=True, nogil=True)
def hermite_root(y0, y1, d0, d1, dt, level):
    """θ ∈ [0, 1] where the cubic Hermite interpolant through (y0, d0), (y1, d1) equals level."""
    dy = y1 - y0
    th = (level - y0) / dy if dy != 0.0 else 0.5
    th = min(max(th, 0.0), 1.0)
    for _ in range(6):
        t2 = th * th
        t3 = t2 * th
        p = (
            (2.0 * t3 - 3.0 * t2 + 1.0) * y0
            + (t3 - 2.0 * t2 + th) * dt * d0
            + (-2.0 * t3 + 3.0 * t2) * y1
            + (t3 - t2) * dt * d1
            - level
        )
        dp = (
            (6.0 * t2 - 6.0 * th) * (y0 - y1)
            + (3.0 * t2 - 4.0 * th + 1.0) * dt * d0
            + (3.0 * t2 - 2.0 * th) * dt * d1
        )
        if dp == 0.0:
            break
        step = p / dp
        th = min(max(th - step, 0.0), 1.0)
        if abs(step) < 1e-15:
            break
    return th


@njit(cache=True, nogil=True)
def hermite_slope(y0, y1, d0, d1, dt, th):
    """Time derivative of the cubic Hermite interpolant at θ (e.g. ω at a crossing)."""
    t2 = th * th
    return (
        (6.0 * t2 - 6.0 * th) * (y0 - y1) / dt
        + (3.0 * t2 - 4.0 * th + 1.0) * d0
        + (3.0 * t2 - 2.0 * th) * d1
    )


@njit(cache=True, nogil=True, inline="always")
def turning_point(a0, w0, w1, dt, a_max, a_min):
    """Update the swing's extremes when ω changes sign in the step (constant acceleration)."""
    if (w0 > 0.0 and w1 <= 0.0) or (w0 < 0.0 and w1 >= 0.0):
        a_ext = a0 + w0 * w0 * dt / (2.0 * (w0 - w1))
        if w0 > 0.0:
            a_max = max(a_max, a_ext)
        else:
            a_min = min(a_min, a_ext)
    return a_max, a_min


@njit(cache=True, nogil=True, inline="always")
def crossing(
    cross,
    m,
    nc,
    n,
    dt,
    a0,
    a1,
    w0,
    w1,
    acc_in,
    acc_diss,
    acc_noise,
    d_in,
    d_diss,
    d_noise,
    a_max,
    a_min,
    in_scale,
    diss_scale,
    noise_scale,
):
    """Record an upward zero crossing in ``cross[m, nc]``; returns the updated accumulators.

    The records' energies are the accumulated ones times ``in_scale``, ``diss_scale``
    and ``noise_scale`` (the lane kernel accumulates without the constant factors)."""
    if a0 < 0.0 and a1 >= 0.0:
        th = hermite_root(a0, a1, w0, w1, dt, 0.0)
        cross[m, nc, C_TIME] = (n + th) * dt
        cross[m, nc, C_EIN] = in_scale * (acc_in + th * d_in)
        cross[m, nc, C_EDISS] = diss_scale * (acc_diss + th * d_diss)
        cross[m, nc, C_ENOISE] = noise_scale * (acc_noise + th * d_noise)
        cross[m, nc, C_AMAX] = a_max
        cross[m, nc, C_AMIN] = a_min
        cross[m, nc, C_OMEGA] = hermite_slope(a0, a1, w0, w1, dt, th)
        return (
            nc + 1,
            (1.0 - th) * d_in,
            (1.0 - th) * d_diss,
            (1.0 - th) * d_noise,
            -np.inf,
            np.inf,
        )
    return nc, acc_in + d_in, acc_diss + d_diss, acc_noise + d_noise, a_max, a_min
