"""The fixed-step scheme, and the record helpers that every kernel shares.

The scheme runs in the lane kernel (:mod:`horolab.engine.lanes`); this module holds
its definition, the event location on the step's Hermite interpolant, and the
writing of crossing records. The escapement and noise rules that every kernel calls
are in :mod:`horolab.engine.rules`.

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
def hermite_at(y0, y1, d0, d1, dt, th):
    """The cubic Hermite interpolant through (y0, d0), (y1, d1) over a step dt, at θ."""
    t2 = th * th
    t3 = t2 * th
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + th) * dt * d0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * dt * d1
    )


@njit(cache=True, nogil=True)
def hermite_root(y0, y1, d0, d1, dt, level):
    """θ ∈ [0, 1] where the cubic Hermite interpolant through (y0, d0), (y1, d1) equals level."""
    dy = y1 - y0
    th = (level - y0) / dy if dy != 0.0 else 0.5
    th = min(max(th, 0.0), 1.0)
    for _ in range(6):
        t2 = th * th
        p = hermite_at(y0, y1, d0, d1, dt, th) - level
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
def crossing(cross, m, nc, n, dt, ends, acc, d, scale):
    """Record an upward zero crossing in ``cross[m, nc]``; returns ``nc`` and ``acc`` updated.

    Bundles (tuples): ``ends`` = (α0, α1, ω0, ω1), the step's ends; ``acc`` = (E_in,
    E_diss, E_noise, α_max, α_min), the sums and extremes since the last crossing;
    ``d`` = (ΔE_in, ΔE_diss, ΔE_noise), the step's terms; ``scale``: the factors of the
    three energies in the records (the lane kernel accumulates without them)."""
    a0, a1, w0, w1 = ends
    acc_in, acc_diss, acc_noise, a_max, a_min = acc
    d_in, d_diss, d_noise = d
    if a0 < 0.0 and a1 >= 0.0:
        th = hermite_root(a0, a1, w0, w1, dt, 0.0)
        cross[m, nc, C_TIME] = (n + th) * dt
        cross[m, nc, C_EIN] = scale[0] * (acc_in + th * d_in)
        cross[m, nc, C_EDISS] = scale[1] * (acc_diss + th * d_diss)
        cross[m, nc, C_ENOISE] = scale[2] * (acc_noise + th * d_noise)
        cross[m, nc, C_AMAX] = a_max
        cross[m, nc, C_AMIN] = a_min
        cross[m, nc, C_OMEGA] = hermite_slope(a0, a1, w0, w1, dt, th)
        rest = 1.0 - th
        return nc + 1, (rest * d_in, rest * d_diss, rest * d_noise, -np.inf, np.inf)
    return nc, (acc_in + d_in, acc_diss + d_diss, acc_noise + d_noise, a_max, a_min)
