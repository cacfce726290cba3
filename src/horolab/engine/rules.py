"""The rules of every kernel: escapement torque, ticks, noise torque — one home for each.

The lane kernel's vector and event passes and its single-clock loop
(:mod:`horolab.engine.lanes`), and the RK4-with-events scheme
(:mod:`horolab.engine.kernel_events`), all call these functions (inlined by numba),
so an escapement or a noise is defined once. The codes are named in the model
(:mod:`horolab.model.escapements`, :mod:`horolab.model.noise`); a code not in
:data:`ESCAPEMENT_CODES` or :data:`NOISE_CODES` is refused before any kernel runs
(:func:`check_codes`), and a kernel that met one anyway would give a NaN torque, never
a silent zero.

Adding an escapement: its model class (with a new code), a branch in
:func:`escapement_torque`, its tick in :func:`verlet_tick` and :func:`event_tick`, the
code in :data:`ESCAPEMENT_CODES`, and the naive reference (:mod:`horolab.engine.reference`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model import escapements as E
from ..model import noise as N
from .kernel import hermite_root
from .vecmath import exp_neg

#: The escapement codes the kernels implement.
ESCAPEMENT_CODES = (
    E.NONE,
    E.RELAY,
    E.MEMORYLESS,
    E.PAPER,
    E.CHRONOMETER,
    E.DEADBEAT,
    E.RECOIL,
)
#: The noise codes the kernels implement, and the raw numbers each draws.
NOISE_CODES = (N.NOISE_NONE, N.NOISE_GAUSSIAN, N.NOISE_MB, N.NOISE_TABLE)
RAW_OF_NOISE = {
    N.NOISE_NONE: N.RAW_NONE,
    N.NOISE_GAUSSIAN: N.RAW_NORMAL,
    N.NOISE_MB: N.RAW_UNIFORM,
    N.NOISE_TABLE: N.RAW_UNIFORM,
}

_INLINE = {"cache": True, "nogil": True, "inline": "always"}


def check_codes(code: int, ncode: int, raw_kind: int | None = None) -> None:
    """Refuse an escapement or noise code the kernels do not implement.

    Parameters
    ----------
    code : int
        Escapement code.
    ncode : int
        Noise code.
    raw_kind : int, optional
        The raw numbers the caller will draw; must be the noise code's.

    Raises
    ------
    ValueError
        For an unknown code, or a raw kind that is not the noise code's.
    """
    if int(code) not in ESCAPEMENT_CODES:
        raise ValueError(f"escapement code {code} is not one of {ESCAPEMENT_CODES}")
    if int(ncode) not in NOISE_CODES:
        raise ValueError(f"noise code {ncode} is not one of {NOISE_CODES}")
    if raw_kind is not None and RAW_OF_NOISE[int(ncode)] != int(raw_kind):
        raise ValueError(
            f"noise code {ncode} draws raw kind {RAW_OF_NOISE[int(ncode)]}, not {raw_kind}"
        )


@njit(**_INLINE)
def sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


# --------------------------------------------------------------------------------------
# escapements


@njit(**_INLINE)
def escapement_torque(code, p0, p1, p2, alpha, omega, relay):
    """Escapement torque M_E, N m (or per unit inertia, if ``p0`` is).

    ``p0, p1, p2``: the escapement's kernel parameters (its ``kernel_params``);
    ``relay``: the grasshopper relay's state s = ±1. NaN for an unknown code.
    """
    if code == E.NONE:
        return 0.0
    if code == E.RELAY:
        return p0 * relay
    if code == E.MEMORYLESS or code == E.PAPER:
        g = sign(alpha - p1 * sign(omega))
        return -p0 * g if code == E.MEMORYLESS else p0 * g
    if code == E.CHRONOMETER:
        if abs(alpha) < p1 and (p2 > 0.5 or omega > 0.0):
            return p0 * sign(omega)
        return 0.0
    if code == E.DEADBEAT:
        # the impulse over the lift; the locking friction (μ = p2) on the dead faces
        if abs(alpha) < p1:
            return p0 * sign(omega)
        return -p2 * p0 * sign(omega)
    if code == E.RECOIL:
        # the impulse over the lift; the wheel pushing the pallet back beyond it
        if abs(alpha) < p1:
            return p0 * sign(omega)
        return -p0 * sign(alpha)
    return np.nan


@njit(**_INLINE)
def relay_after(code, p1, s, a1):
    """The relay state after a drift to α1: s = ±1 flips once s·α1 reaches α_r (code 1;
    at +α_r going out on the + side, at −α_r on the − side). Other codes keep it."""
    if code == E.RELAY:
        return -s if s * a1 >= p1 else s
    return s


@njit(**_INLINE)
def may_switch(code, p1, a1, s0, m0, m1):
    """Whether the escapement may have switched (ticked) in a step: the relay's own
    flip test, or a change of torque between the step's ends (a cheap superset of
    :func:`verlet_tick`'s condition)."""
    if code == E.RELAY:
        return s0 * a1 >= p1
    return m0 != m1


@njit(**_INLINE)
def _released(p1, a0, a1, m0, m1):
    """The pallets released: the pendulum leaves the lift region |α| < p1 outwards with
    the torque switching (the deadbeat and the recoil escapement)."""
    return abs(a0) < p1 and abs(a1) >= p1 and m0 != m1


@njit(**_INLINE)
def verlet_tick(code, p1, a0, a1, w0, w1, wh, s0, s1, m0, m1, dt):
    """The tick of a fixed step (α0, ω0) → (α1, ω1), if any: (θ, side), θ ∈ [0, 1] the
    fraction of the step, or θ = −1 for none. ``wh``: ω½; ``s0, s1``: the relay before
    and after; ``m0, m1``: the torque at the step's ends. The tick's instant is the
    level crossing on the step's cubic Hermite interpolant."""
    th = -1.0
    side = 0.0
    if code == E.RELAY:
        if s1 != s0:
            side = 1.0 if s0 > 0.0 else -1.0
            th = hermite_root(a0, a1, w0, w1, dt, side * p1)
    elif code == E.MEMORYLESS or code == E.PAPER:
        if m0 != 0.0 and m1 != 0.0 and sign(m0) != sign(m1):
            if sign(w0) == sign(w1) and w1 != 0.0:
                th = hermite_root(a0, a1, w0, w1, dt, p1 * sign(w1))
            else:
                th = w0 / (w0 - w1) if w0 != w1 else 0.5
            side = -sign(m1) if code == E.MEMORYLESS else sign(m1)
    elif code == E.CHRONOMETER:
        if m0 == 0.0 and m1 != 0.0:
            side = sign(wh)
            th = hermite_root(a0, a1, w0, w1, dt, -p1 * side)
    elif code == E.DEADBEAT or code == E.RECOIL:
        if _released(p1, a0, a1, m0, m1):
            side = sign(a1)
            th = hermite_root(a0, a1, w0, w1, dt, side * p1)
    return th, side


@njit(**_INLINE)
def event_tick(code, p1, a0, a1, wm, m0, m_after):
    """Whether the switch located inside an RK4 step is a tick, and its side: (emit,
    side). ``a0, a1``: α at the step's start and tentative end; ``wm``: ω at the switch;
    ``m0, m_after``: the torque before and after it (the relay, code 1, is handled by
    the caller: it always ticks)."""
    if code == E.CHRONOMETER:
        return m0 == 0.0 and m_after != 0.0, sign(wm)
    if code == E.MEMORYLESS or code == E.PAPER:
        side = 0.0
        if m_after != 0.0 and m0 != 0.0:
            side = -sign(m_after) if code == E.MEMORYLESS else sign(m_after)
        return m0 != 0.0 and m_after != 0.0 and sign(m0) != sign(m_after), side
    if code == E.DEADBEAT or code == E.RECOIL:
        return _released(p1, a0, a1, m0, m_after), sign(a1)
    return False, 0.0


# --------------------------------------------------------------------------------------
# noise


@njit(**_INLINE)
def noise_torque_scalar(code, p0, p1, p2, p3, p4, table, r):
    """Noise torque M_N from one raw random number r (normal or uniform), N m, with
    branches and ``math.exp`` (the RK4 scheme). ``p0..p4``: the noise's kernel
    parameters (:mod:`horolab.model.noise`). NaN for an unknown code."""
    if code == N.NOISE_NONE:
        return 0.0
    if code == N.NOISE_GAUSSIAN:
        return p0 * r
    if code == N.NOISE_MB:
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
    if code == N.NOISE_TABLE:
        n = table.shape[0]
        i = int(r * n)
        if i >= n:
            i = n - 1
        return p0 * table[i]
    return np.nan


@njit(**_INLINE)
def noise_torque(code, p, table, r):
    """:func:`noise_torque_scalar` with the parameters as an array ``p``."""
    return noise_torque_scalar(code, p[0], p[1], p[2], p[3], p[4], table, r)


@njit(**_INLINE)
def noise_torque_lane(ncode, q0, q1, q2, q3, q4, table, r):
    """:func:`noise_torque_scalar` as selects, with the polynomial ``exp_neg`` (the lane
    kernel: vectorisable; ``table`` has at least one entry). NaN for an unknown code."""
    if ncode == N.NOISE_NONE:
        return 0.0
    if ncode == N.NOISE_GAUSSIAN:
        return q0 * r
    if ncode == N.NOISE_MB:
        rnd = q3 == 1.0
        u2 = 2.0 * r
        neg = rnd & (u2 >= 1.0)
        u = (u2 - 1.0 if neg else u2) if rnd else r
        v = q2 * u
        val = q0 * v * exp_neg(-q1 * v * v)
        return (-val if neg else val) if rnd else (val - q4 if q3 == 2.0 else val)
    if ncode == N.NOISE_TABLE:
        n = table.shape[0]
        i = min(int(r * n), n - 1)
        return q0 * table[i]
    return np.nan
