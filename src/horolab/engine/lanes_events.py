"""The ensemble kernel of the Δt-invariant scheme (RK4 with events): SIMD across clocks.

The scheme is :mod:`horolab.engine.kernel_events`; this module runs many of its
clocks ("lanes") in step, as :mod:`horolab.engine.lanes` runs the fixed scheme. A
chunk of up to ``WIDTH`` lanes takes a block of up to ``BLOCK`` steps, then the next
chunk takes the same block. Per block and chunk:

1. **noise** (scalar): each lane's noise torques for the block, from the raw numbers
   the driver drew from its own stream, by the single clock's rule
   (:func:`horolab.engine.rules.noise_torque_scalar`), into a scratch block laid out
   step by step, lane by lane;
2. per step, **plain steps** (one loop over the lanes, straight-line code that LLVM
   turns into vector instructions): the tentative RK4 step of every lane
   (:func:`~horolab.engine.kernel_events.rk4_stages` with the small-angle sine), its
   energy sums, and a *flag*: the step may hold an event (an escapement switch), a
   turning point or an upward zero crossing, or an angle left |α| ≤ 1. A flagged
   lane keeps its start state (a select, not a branch);
3. **events**, only for flagged lanes (a few steps per period): the step is taken
   from its start by :func:`~horolab.engine.kernel_events.step_events`, the single
   clock's own step, which splits it at the event and writes the records.

An unflagged step is booked as the single clock's loop books a step without an
event: the same functions and operations in the same order, no floating-point
contraction (the sines are :func:`~horolab.engine.vecmath.sin_small` where every
stage is within |α| ≤ 1, where :func:`~horolab.engine.vecmath.sin_lane` is the same
function). So a clock computes the same bits here as alone
(:func:`~horolab.engine.kernel_events.integrate_chunk_events`), in any lane and any
company — tested.

Compilation: one kernel per escapement code (a constant of its loops, so each holds
its own rule alone), made on first use and cached on disk (10–15 s each here); the noise kind is a
run-time argument of the scalar noise pass. Layout: one flat float64 array
``S[(chunk·ROWS + row)·WIDTH + lane]`` with constant row offsets (so the loop
vectorises without run-time alias checks), as in :mod:`horolab.engine.lanes`; the
raw numbers ``raw[lane, step]``; records ``cross[lane, cap, C_COLS]`` and
``ticks[lane, cap_t, 2]`` with counts ``nc``, ``nt``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from ..model import escapements as E
from . import rules as R
from .kernel_events import dissipation, rk4_stages, step_events
from .lanes import WIDTH
from .threads import on_threads
from .vecmath import SIN_SMALL_MAX, bits_of, prefer_wide_vectors, sin_lane, sin_small

#: steps a chunk takes before the next chunk's turn (at most; fewer when a record
#: buffer is nearly full). At a few ms per step a block is about a period.
BLOCK = 256
# rows of S: state, flag, parameters (the pendulum's, the escapement's, the noise's)
(
    R_ALPHA,
    R_OMEGA,
    R_RELAY,
    R_SIN,
    R_EIN,
    R_EDISS,
    R_ENOISE,
    R_AMAX,
    R_AMIN,
    R_FLAG,
    R_K,
    R_C,
    R_INV_I,
    R_GAMMA,
    R_DT,
    R_P0,
    R_P1,
    R_P2,
    R_N0,
    R_N1,
    R_N2,
    R_N3,
    R_N4,
) = range(23)
ROWS = 23
#: the rows of the state, as the fields (α, ω, relay, sin α, E_in, E_diss, E_noise,
#: α_max, α_min) of :mod:`horolab.engine.kernel`'s ``st``, in order
STATE_ROWS = (R_ALPHA, R_OMEGA, R_RELAY, R_SIN, R_EIN, R_EDISS, R_ENOISE, R_AMAX, R_AMIN)
#: the rows of the parameters: k, c, 1/I, γ, Δt, the escapement's p0..p2, the noise's
#: p0..p4 (:func:`horolab.engine.driver.kernel_args`)
PARAM_ROWS = tuple(range(R_K, ROWS))

_FLAGS = {"cache": True, "nogil": True, "error_model": "numpy"}
_INLINE = dict(_FLAGS, inline="always")
_UW = np.uint64(WIDTH)
_UROWS = np.uint64(ROWS)


@njit(**_INLINE)
def ix(c, row, j):
    """Index of (chunk c, row, lane j) in S, unsigned (affine addresses with constant
    row distances, as :func:`horolab.engine.lanes.ix`)."""
    return (np.uint64(c) * _UROWS + np.uint64(row)) * _UW + np.uint64(j)


@njit(**_INLINE)
def _xi_at(i, j):
    """Index of (step i of the block, lane j) in the noise scratch block."""
    return np.uint64(i) * _UW + np.uint64(j)


@njit(**_INLINE)
def _noise_pass(ncode, c, width, S, raw, col, steps, table, X):
    """The noise torques of chunk c's lanes for ``steps`` steps from raw column ``col``."""
    for j in range(width):
        lane = c * WIDTH + j
        q0, q1, q2 = S[ix(c, R_N0, j)], S[ix(c, R_N1, j)], S[ix(c, R_N2, j)]
        q3, q4 = S[ix(c, R_N3, j)], S[ix(c, R_N4, j)]
        for i in range(steps):
            X[_xi_at(i, j)] = R.noise_torque_scalar(
                ncode, q0, q1, q2, q3, q4, table, raw[lane, col + i]
            )


@njit(**_INLINE)
def _may_hold_event(code, p0, p1, p2, a0, a1, w0, w1, s, m0, reach):
    """Whether a tentative step (α0, ω0) → (α1, ω1) may need the event pass: a turning
    point, an upward zero crossing, an escapement switch (the relay reaching its level
    on its side; another form's torque changing between the ends, as
    :func:`~horolab.engine.kernel_events.step_events` tests), or a stage beyond
    |α| = 1 (``reach``). Bitwise operators on the tests: no branches in the vector loop."""
    ev = (max(reach, abs(a1)) > SIN_SMALL_MAX) | ((w0 > 0.0) & (w1 <= 0.0))
    ev = ev | ((w0 < 0.0) & (w1 >= 0.0)) | ((a0 < 0.0) & (a1 >= 0.0))
    if code == E.RELAY:
        ev = ev | ((s > 0.0) & (a1 >= p1)) | ((s < 0.0) & (a1 <= -p1))
    elif code != E.NONE:
        ev = ev | (R.escapement_torque(code, p0, p1, p2, a1, w1, s) != m0)
    return ev


@njit(**_INLINE)
def _plain_pass(code, c, width, S, X, i):
    """Step i of the block for every lane of chunk c; returns whether any is flagged.

    An unflagged lane's step is booked as the single clock's loop books it; a flagged
    lane keeps its start (the event pass takes its step)."""
    for j in range(width):
        a0 = S[ix(c, R_ALPHA, j)]
        w0 = S[ix(c, R_OMEGA, j)]
        s = S[ix(c, R_RELAY, j)]
        sin0 = S[ix(c, R_SIN, j)]
        k, cc, inv_i = S[ix(c, R_K, j)], S[ix(c, R_C, j)], S[ix(c, R_INV_I, j)]
        gamma, dt = S[ix(c, R_GAMMA, j)], S[ix(c, R_DT, j)]
        p0, p1, p2 = S[ix(c, R_P0, j)], S[ix(c, R_P1, j)], S[ix(c, R_P2, j)]
        xi = X[_xi_at(i, j)]
        m0 = R.escapement_torque(code, p0, p1, p2, a0, w0, s)
        f = (m0 + xi) * inv_i
        a1, w1, reach = rk4_stages(a0, w0, sin0, dt, k, cc, f, False)
        sin1 = sin_small(a1)
        g0 = -k * sin0 - cc * w0 + f
        g1 = -k * sin1 - cc * w1 + f
        ev = _may_hold_event(code, p0, p1, p2, a0, a1, w0, w1, s, m0, reach)
        da = a1 - a0
        d_diss = dissipation(gamma, w0, w1, g0, g1, dt, 1.0)
        e_in = S[ix(c, R_EIN, j)]
        e_diss = S[ix(c, R_EDISS, j)]
        e_noise = S[ix(c, R_ENOISE, j)]
        S[ix(c, R_ALPHA, j)] = a0 if ev else a1
        S[ix(c, R_OMEGA, j)] = w0 if ev else w1
        S[ix(c, R_SIN, j)] = sin0 if ev else sin1
        S[ix(c, R_EIN, j)] = e_in if ev else e_in + m0 * da
        S[ix(c, R_EDISS, j)] = e_diss if ev else e_diss + d_diss
        S[ix(c, R_ENOISE, j)] = e_noise if ev else e_noise + xi * da
        S[ix(c, R_FLAG, j)] = 1.0 if ev else 0.0
    # a separate integer OR over the flags (inside the loop above it would keep the
    # loop from vectorising)
    bits = np.int64(0)
    for j in range(width):
        bits |= bits_of(S[ix(c, R_FLAG, j)])
    return bits != 0


@njit(**_FLAGS)
def _event_lane(code, n, c, j, S, xi, cross, ticks, nc, nt, acc):
    """Step n of lane j of chunk c from its start, by the single clock's step (its
    records written)."""
    lane = c * WIDTH + j
    for q in range(5):
        acc[q] = S[ix(c, R_EIN + q, j)]
    dt = S[ix(c, R_DT, j)]
    esc = (S[ix(c, R_P0, j)], S[ix(c, R_P1, j)], S[ix(c, R_P2, j)])
    pend = (S[ix(c, R_K, j)], S[ix(c, R_C, j)], S[ix(c, R_INV_I, j)], S[ix(c, R_GAMMA, j)], dt)
    a1, w1, s1, sin1, n_c, n_t = step_events(
        code,
        esc,
        pend,
        n * dt,
        S[ix(c, R_ALPHA, j)],
        S[ix(c, R_OMEGA, j)],
        S[ix(c, R_RELAY, j)],
        S[ix(c, R_SIN, j)],
        xi,
        acc,
        cross[lane],
        nc[lane],
        ticks[lane],
        nt[lane],
    )
    nc[lane] = n_c
    nt[lane] = n_t
    S[ix(c, R_ALPHA, j)] = a1
    S[ix(c, R_OMEGA, j)] = w1
    S[ix(c, R_RELAY, j)] = s1
    S[ix(c, R_SIN, j)] = sin1
    for q in range(5):
        S[ix(c, R_EIN + q, j)] = acc[q]


@njit(**_INLINE)
def _run(code, widths, c_lo, c_hi, step0, col0, n_raw, S, raw, ncode, table, cross, ticks, nc, nt):
    """Chunks ``c_lo:c_hi`` from step ``step0`` on raw columns ``col0:n_raw``; returns
    the steps done (fewer once a record buffer is nearly full)."""
    X = np.empty(BLOCK * WIDTH)
    acc = np.empty(5)
    cap_c, cap_t = cross.shape[1], ticks.shape[1]
    # sin α at the start, as the single clock's loop computes it at each call
    for c in range(c_lo, c_hi):
        for j in range(widths[c]):
            S[ix(c, R_SIN, j)] = sin_lane(S[ix(c, R_ALPHA, j)])
    n_steps = n_raw - col0
    done = 0
    while done < n_steps:
        # a step writes at most two crossings and one tick per lane: a block no longer
        # than the room left in every buffer cannot overflow one
        room = BLOCK
        for lane in range(c_lo * WIDTH, c_hi * WIDTH):
            room = min(room, (cap_c - nc[lane]) // 2, cap_t - nt[lane])
        if room <= 0:
            return done
        steps = min(room, n_steps - done)
        for c in range(c_lo, c_hi):
            width = widths[c]
            _noise_pass(ncode, c, width, S, raw, col0 + done, steps, table, X)
            for i in range(steps):
                if _plain_pass(code, c, width, S, X, i):
                    n = step0 + done + i
                    for j in range(width):
                        if S[ix(c, R_FLAG, j)] != 0.0:
                            xi = X[_xi_at(i, j)]
                            _event_lane(code, n, c, j, S, xi, cross, ticks, nc, nt, acc)
        done += steps
    return done


_KERNELS: dict[int, Callable] = {}


def _kernel(code: int) -> Callable:
    """The kernel of escapement code ``code`` (:func:`_run` with the code a constant, so
    numba prunes the other forms' branches and the plain pass holds one rule alone),
    made on first use."""
    k = _KERNELS.get(code)
    if k is None:

        def run(widths, c_lo, c_hi, step0, col0, n_raw, S, raw, ncode, table, cross, ticks, nc, nt):
            prefer_wide_vectors()
            return _run(
                code, widths, c_lo, c_hi, step0, col0, n_raw, S, raw, ncode, table, cross,
                ticks, nc, nt,
            )  # fmt: skip

        tag = "relay" if code == E.RELAY else f"esc{code}"
        # a name of its own per code: numba's cache keeps one index file per name
        run.__name__ = run.__qualname__ = f"event_lanes_{tag}"
        k = _KERNELS[code] = njit(**_FLAGS)(run)
    return k


def integrate_groups(
    bounds, active, code, widths, steps, cols, n_raw, S, raw, ncode, table, cross, ticks, nc, nt
) -> None:
    """Advance each active group of chunks ``bounds[g]:bounds[g+1]`` (one per thread) on
    raw columns ``cols[g]:n_raw``; ``steps[g]`` (the group's step count, the same for
    all its lanes) and ``cols[g]`` advance by the steps done.

    ``widths[c]``: the lanes of chunk c; ``raw[lane, col]``: each lane's raw noise
    numbers (normals or uniforms, as the noise code ``ncode`` takes them; ``table``
    for the gas). A group stops early once some lane's record buffer is nearly full
    (the caller empties the buffers, resetting ``nc``/``nt``, and calls again).

    The groups run on threads (:mod:`horolab.engine.threads`), each in the compiled
    kernel without the GIL; they write disjoint lanes of the shared arrays.
    """
    R.check_codes(code, ncode)
    kernel = _kernel(int(code))

    def one(g: int) -> None:
        d = kernel(
            widths, bounds[g], bounds[g + 1], steps[g], cols[g], n_raw,
            S, raw, ncode, table, cross, ticks, nc, nt,
        )  # fmt: skip
        steps[g] += d
        cols[g] += d

    on_threads(one, [g for g in range(len(bounds) - 1) if active[g]])
