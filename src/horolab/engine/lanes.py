"""The ensemble kernel of the fixed-step scheme: many clocks per step, SIMD across clocks.

The clocks ("lanes") of a chunk take the same step at the same time; a chunk takes a
block of up to ``BLOCK`` steps while its rows are in the L1 cache, then the next chunk
takes the same block. One step of a chunk is two passes over its lanes, each made of
straight-line loops that LLVM turns into vector instructions, and a rare third:

1. **noise**: the lane's xoshiro256++ generator (:mod:`horolab.engine.rng`) gives a
   word, which the noise model turns into the torque ξ; a normal is the ziggurat's
   fast path, or NaN where the word needs the slow path (0.12 % of words), which
   then flags the step (the words and the normals are two loops);
2. **dynamics**: the velocity-Verlet step of :mod:`horolab.engine.kernel` (the same
   scheme; :func:`horolab.engine.vecmath.sin_small` for sin α, explicit fused
   multiply-adds, 1/(1 + cΔt/2) as a factor, selects for the escapement), the energy
   accumulators, and an *event flag*: a zero crossing, a turning point or an
   escapement switch may have happened in this step. It is three loops: the
   half-kick and the drift (:func:`kick_drift`); sin α1 and the second half-kick
   (:func:`kick`); the flag and the energy sums. Each holds a short chain of
   dependent operations, so the processor keeps more lanes in flight than in one
   loop over the whole step, whose chain is three times as long (12 % faster,
   measured), and each loop reads what the one before wrote, the same doubles;
3. **events**, only for flagged lanes (a few steps per period): the step is
   recomputed from its start state by the same function — so bit for bit the same —
   and the crossing, tick and turning-point records are written exactly as the
   scalar kernel writes them. A NaN ξ is first replaced by the ziggurat's full
   draw from the lane's generator (its first word is kept in ``RS``).

sin α1 is :func:`horolab.engine.vecmath.sin_lane`. The vector pass's narrow loop uses
its small-angle branch alone (no range reduction) and flags a step that ends outside
|α| ≤ 1, which the event pass then redoes and writes: the same bits, fewer operations
for every clock swinging inside 57°. With the relay (the paper's escapement), a chunk
with a lane beyond WIDE_FROM_RAD = 0.9 rad runs its block in the wide loop instead,
with sin_lane in full (both branches and a select); the other forms redo such steps.
The wide loop sits in a kernel of its own, compiled on its first use: the relay's
first kernel runs such a block in the narrow loop (the same bits, more steps redone)
and stops after it, and the second goes on from there (:meth:`Kernels.advance`), so
a run whose clocks all swing inside 0.9 rad never compiles it (its two dynamics
loops were a third of the kernel's compile time).
Only a possible record decides how a step is booked, so a clock's results do not
depend on which loop its chunk ran. (The dynamics loop is compiled apart, once per
variant, rather than inlined at each of its call sites: compilation is 1.5× faster.)

Torques are carried per unit inertia (the escapement's p0 and ξ divided by I), so
the relay's drive (M_E + ξ)/I is one fused multiply-add.

Energies. The accumulators hold Σ(M0 + M1)Δα, Σ(ω0 + ω1)Δα and ΣξΔα over the steps
(torques per unit inertia), which a crossing record scales by ½I, ½γ and I: no
constant factor per step. The damping and noise sums are double-buffered with the
state, so the vector pass adds unconditionally and the event pass rewrites a flagged
step's from its start. For the relay, whose torque is constant between flagged steps,
the first sum is not formed step by step at all: each flagged step books the run
since the last one as 2M·(α0 − α at the end of the last flagged step) (row
``R_MARK``).

The state is double-buffered: a step reads one set of rows and writes the other
(``SET``), so the start of a flagged step is still in memory for the event pass, and
nothing is copied. The step's parity picks the set; it is a literal at each of the
two calls of the passes, so every row offset in the vector loops stays a constant.

A single clock runs a scalar loop (:func:`_run_one`) over the same functions in the
same order, with its state in registers.

Compilation. Each (escapement code, noise code) has kernels of its own, made on
first use (:func:`kernels`) with both codes as constants, so each loop holds its own
escapement's and noise's rules alone (:mod:`horolab.engine.rules`): the single-clock
loop and the lanes of one thread, which :func:`integrate_groups` runs once per group
of chunks, each on a thread of its own. A command compiles only what
it runs (the first ``horolab simulate`` of the relay with white noise: its
single-clock loop alone), and numba caches each on disk. The dynamics loops are
shared between the noise kinds (compiled once per escapement code, parity and width).

No floating-point contraction or reassociation is allowed (fused multiply-adds are
explicit and correctly rounded everywhere), so a lane computes the same bits in a
vector register, in the scalar remainder or in the single-clock loop: a clock's
result does not depend on which, or how many, other clocks share its group.

Layout. Lanes come in chunks of at most ``WIDTH`` (chunk c holds ``widths[c]``); all
of a chunk's numbers — state, scratch and parameters, one row of ``WIDTH`` per field
— sit in one flat float64 array ``S[(chunk·ROWS + row)·WIDTH + lane]`` (``RS``
likewise holds the generator words). The row offsets are compile-time constants, so
the compiler proves that rows do not overlap and vectorises without runtime alias
checks; the indices are unsigned (no negative-index wraparound), and the trip count
is a run-time value (a constant one would be unrolled into scalar code before the
loop vectoriser saw it). :func:`horolab.engine.vecmath.prefer_wide_vectors` lets
LLVM use 512-bit registers (8 lanes per instruction) on AVX-512 hosts, where its
x86 tuning would otherwise stop at 256. Records go to ``cross[lane, cap, C_COLS]`` and
``ticks[lane, cap_t, 2]`` with counts ``nc``, ``nt`` (lane = chunk·WIDTH + j).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import literally, njit

from ..model import escapements as E
from ..model.noise import NOISE_GAUSSIAN, NOISE_MB, NOISE_NONE, NOISE_TABLE
from . import kernel as K
from . import rules as R
from .rng import next_word, normal, normal_fast, normal_slow, unit
from .threads import on_threads
from .vecmath import SIN_SMALL_MAX, bits_of, fma, prefer_wide_vectors, sin_lane, sin_small

#: lanes per vector instruction at the widest (AVX-512, doubles)
VECTOR = 8
#: lanes per chunk (a multiple of VECTOR): 64 lanes' rows (18 KB) stay in a 32 KB L1
#: cache, and each vector loop runs 16 iterations per call on AVX2 (32 lanes: its fixed
#: cost per call took a quarter of the time of a step)
WIDTH = 64
#: steps a chunk takes before the next chunk's turn (at most; fewer when a record
#: buffer is nearly full)
BLOCK = 256
# rows of S: state, per-step scratch, event flag, parameters
(
    R_ALPHA,
    R_OMEGA,
    R_RELAY,
    R_SIN,
    R_EDISS,
    R_ENOISE,
    _R_ALPHA1,
    _R_OMEGA1,
    _R_RELAY1,
    _R_SIN1,
    _R_EDISS1,
    _R_ENOISE1,
    R_XI,
    _R_XI1,
    R_EIN,
    R_AMAX,
    R_AMIN,
    R_MARK,
    R_FLAG,
    R_WH,
    R_K,
    R_C,
    R_INERTIA,
    R_DAMP,
    R_GAMMA,
    R_DT,
    R_HDT,
    R_E0,
    R_E1,
    R_E2,
    R_N0,
    R_N1,
    R_N2,
    R_N3,
    R_N4,
) = range(35)
ROWS = 35
#: the state (α, ω, relay, sin α and the damping and noise sums) is double-buffered:
#: step n reads the set at ``(n & 1)·SET`` and writes the other, so the start of a
#: flagged step is still there for the event pass; ξ of an even step is in R_XI, of an
#: odd one in R_XI + 1
SET = 6
#: the rows of the state the driver sets, and of the parameters (the last rows), in order
STATE_ROWS = (R_ALPHA, R_OMEGA, R_RELAY, R_SIN, R_EIN, R_EDISS, R_ENOISE, R_AMAX, R_AMIN)
PARAM_ROWS = tuple(range(R_K, ROWS))

_FLAGS = {"cache": True, "nogil": True, "error_model": "numpy"}
_INLINE = dict(_FLAGS, inline="always")


@njit(**_INLINE)
def _drive(code, p0, m, s, xi):
    """(M_E + ξ)/I: one fused multiply-add for the relay, whose torque is p0·s."""
    return fma(s, p0, xi) if code == E.RELAY else m + xi


@njit(**_INLINE)
def kick_drift(code, k, c, dt, hdt, p0, p1, p2, xi, a0, w0, s, sin0):
    """The first half of :func:`step`: the half-kick and the drift, (α1, ω½, relay
    after the drift, M_E at the start)."""
    m0 = R.escapement_torque(code, p0, p1, p2, a0, w0, s)
    wh = fma(hdt, fma(-k, sin0, fma(-c, w0, _drive(code, p0, m0, s, xi))), w0)
    a1 = fma(dt, wh, a0)
    # the relay flips after the drift, so the second half-kick sees the switched torque
    # (s·α is exact: the same rule as two comparisons)
    s = R.relay_after(code, p1, s, a1)
    return a1, wh, s, m0


@njit(**_INLINE)
def kick(code, exact, k, damp, hdt, p0, p1, p2, xi, a1, wh, s):
    """The second half of :func:`step`: the second half-kick, (ω1, sin α1, M_E at the
    end)."""
    m1 = R.escapement_torque(code, p0, p1, p2, a1, wh, s)
    sin1 = sin_lane(a1) if exact else sin_small(a1)
    w1 = fma(hdt, fma(-k, sin1, _drive(code, p0, m1, s, xi)), wh) * damp
    return w1, sin1, m1


@njit(**_INLINE)
def step(code, exact, k, c, damp, dt, hdt, p0, p1, p2, xi, a0, w0, s, sin0):
    """One Verlet step (kernel docstring): (α1, ω1, relay, sin α1, M_E start, M_E end, ω½).

    Torques come per unit inertia: ``p0`` (the escapement's) and ``xi`` are divided by
    I, and so are the returned M_E. ``damp`` = 1/(1 + cΔt/2) (a multiplication
    instead of the division per step), ``hdt`` = Δt/2. sin α1 is
    :func:`~horolab.engine.vecmath.sin_lane`; with ``exact`` false it is
    :func:`~horolab.engine.vecmath.sin_small`, the same where |α1| ≤ 1 (the vector
    pass flags the other steps, and the event pass redoes them exactly).
    """
    a1, wh, s, m0 = kick_drift(code, k, c, dt, hdt, p0, p1, p2, xi, a0, w0, s, sin0)
    w1, sin1, m1 = kick(code, exact, k, damp, hdt, p0, p1, p2, xi, a1, wh, s)
    return a1, w1, s, sin1, m0, m1, wh


#: words of RS per lane: the generator's four, and the step's first word
RS_WORDS = 5
_UW = np.uint64(WIDTH)
_UROWS = np.uint64(ROWS)
_URSW = np.uint64(RS_WORDS)


@njit(**_INLINE)
def _terms(a0, a1, w0, w1, xi, m0, m1):
    """A step's energy terms, (M0 + M1)Δα, (ω0 + ω1)Δα and ξΔα (module docstring:
    energies): the one arithmetic of the vector pass, the event pass, the records and
    the single-clock loop, so their sums agree bit for bit."""
    da = a1 - a0
    return (m0 + m1) * da, (w0 + w1) * da, xi * da


@njit(**_INLINE)
def has_event(code, p1, a0, a1, w0, w1, s0, m0, m1):
    """Whether the step (α0, ω0) → (α1, ω1) may hold a record: an upward zero crossing,
    a turning point, or a switch of the escapement torque (a tick).

    A cheap superset (α or ω reaches or changes sign, in either direction; the relay or
    the torque changes): a flagged step without a record is booked by the event pass
    exactly as the vector pass would have booked it, so only the records decide.
    """
    ev = min(a0 * a1, w0 * w1) <= 0.0
    # (the relay's flip is :func:`step`'s own test: the compiler computes it once)
    return ev | R.may_switch(code, p1, a1, s0, m0, m1)


@njit(**_INLINE)
def ix(c, row, j):
    """Index of (chunk c, row, lane j) in S, unsigned (no negative-index wraparound, so
    the compiler sees affine addresses with constant row distances)."""
    return (np.uint64(c) * _UROWS + np.uint64(row)) * _UW + np.uint64(j)


@njit(**_INLINE)
def wx(c, word, j):
    """Index of (chunk c, generator word, lane j) in RS (unsigned, as :func:`ix`)."""
    return (np.uint64(c) * _URSW + np.uint64(word)) * _UW + np.uint64(j)


@njit(**_INLINE)
def _state(RS, c, j):
    """The four generator words of lane j of chunk c."""
    return RS[wx(c, 0, j)], RS[wx(c, 1, j)], RS[wx(c, 2, j)], RS[wx(c, 3, j)]


@njit(**_INLINE)
def _set_state(RS, c, j, s0, s1, s2, s3):
    RS[wx(c, 0, j)] = s0
    RS[wx(c, 1, j)] = s1
    RS[wx(c, 2, j)] = s2
    RS[wx(c, 3, j)] = s3


@njit(**_INLINE)
def _noise_pass(ncode, raw_kind, odd, c, width, S, RS, table):
    """Pass 1 over chunk c: ξ of every lane for this step, into row R_XI + odd.

    A normal is the ziggurat's fast path; where it needs the slow one, ξ is NaN (the
    step is then flagged) and the word waits in RS row 4 for the event pass. No
    noise: the ξ rows stay 0.
    """
    if raw_kind == 1:
        # two loops: the generator's alone is all vector code (its rotations as shifts);
        # in one loop with the table look-up, whose indices are scalars, the compiler
        # formed each word in scalar code as well (6 % of a step, measured)
        for j in range(width):
            s0, s1, s2, s3 = _state(RS, c, j)
            w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            _set_state(RS, c, j, s0, s1, s2, s3)
            RS[wx(c, 4, j)] = w
        for j in range(width):
            S[ix(c, R_XI + odd, j)] = S[ix(c, R_N0, j)] * normal_fast(RS[wx(c, 4, j)])
    elif raw_kind == 2:
        # the noise code as a literal in each loop: a branch on it inside the loop
        # would keep the loop from vectorising (each code named: an unknown one has
        # no kernels, :func:`kernels`)
        if ncode == NOISE_MB:
            _uniform_pass(NOISE_MB, odd, c, width, S, RS, table)
        elif ncode == NOISE_TABLE:
            _uniform_pass(NOISE_TABLE, odd, c, width, S, RS, table)


@njit(**_INLINE)
def _uniform_pass(ncode, odd, c, width, S, RS, table):
    """The noise pass for noise made from uniforms (Maxwell–Boltzmann, gas table)."""
    for j in range(width):
        s0, s1, s2, s3 = _state(RS, c, j)
        w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
        _set_state(RS, c, j, s0, s1, s2, s3)
        S[ix(c, R_XI + odd, j)] = R.noise_torque_lane(
            ncode,
            S[ix(c, R_N0, j)],
            S[ix(c, R_N1, j)],
            S[ix(c, R_N2, j)],
            S[ix(c, R_N3, j)],
            S[ix(c, R_N4, j)],
            table,
            unit(w),
        )


@njit(**_INLINE)
def _start(c, j, S, odd):
    """Lane j of chunk c at the start of a step in state set ``odd``: (α0, ω0, relay,
    sin α0, ξ)."""
    b0 = odd * SET
    return (
        S[ix(c, R_ALPHA + b0, j)],
        S[ix(c, R_OMEGA + b0, j)],
        S[ix(c, R_RELAY + b0, j)],
        S[ix(c, R_SIN + b0, j)],
        S[ix(c, R_XI + odd, j)],
    )


@njit(**_INLINE)
def _params(c, j, S):
    """The step's parameters of lane j of chunk c: (k, c, 1/(1 + cΔt/2), Δt, Δt/2, p0,
    p1, p2); a loop loads those it uses."""
    return (
        S[ix(c, R_K, j)],
        S[ix(c, R_C, j)],
        S[ix(c, R_DAMP, j)],
        S[ix(c, R_DT, j)],
        S[ix(c, R_HDT, j)],
        S[ix(c, R_E0, j)],
        S[ix(c, R_E1, j)],
        S[ix(c, R_E2, j)],
    )


@njit(**_INLINE)
def _drifted(c, j, S, odd):
    """Lane j of chunk c after the first loop of the step from state set ``odd``: (α1,
    ω½, relay after the drift)."""
    b1 = SET - odd * SET
    return S[ix(c, R_ALPHA + b1, j)], S[ix(c, R_WH, j)], S[ix(c, R_RELAY + b1, j)]


@njit(**_INLINE)
def _lane_step(code, exact, c, j, S, odd):
    """Lane j of chunk c stepped from its start in state set ``odd``: the start
    (α0, ω0, relay, ξ) and :func:`step`'s results (α1, ω1, relay, sin α1, M_E at both
    ends, ω½), for the event pass: the same loads and the same arithmetic, in the same
    order, as the vector pass's loops (which store and reload the doubles between
    the step's halves)."""
    a0, w0, s0, sin0, xi = _start(c, j, S, odd)
    k, cc, damp, dt, hdt, p0, p1, p2 = _params(c, j, S)
    a1, w1, s1, sin1, m0, m1, wh = step(
        code, exact, k, cc, damp, dt, hdt, p0, p1, p2, xi, a0, w0, s0, sin0
    )
    return a0, w0, s0, xi, a1, w1, s1, sin1, m0, m1, wh


@njit(**_FLAGS)
def _dynamics_pass(relay, code, c, width, S, odd, wide):
    """Pass 2 over chunk c: the step of every lane, from state set ``odd`` to the other
    (``odd`` is a literal 0 or 1 at each call, so every row offset is a constant);
    returns whether any lane is flagged. ``wide`` (a literal): sin_lane in full, for a
    chunk with a lane beyond |α| = 1; otherwise its small-angle branch alone."""
    literally(relay)
    literally(code)
    literally(odd)
    literally(wide)
    prefer_wide_vectors()
    # (one call site: the relay passes its code as the literal 1; two calls, one
    # under each branch of a test on ``relay``, would each inline the whole loop.
    # The code a literal: each escapement's loop holds its own rule alone, as a
    # branch on a run-time code among many would keep the loop from vectorising
    # well; the kernels that call it are specialised on the code in turn)
    return _dynamics_loop(code, c, width, S, odd, wide)


@njit(**_INLINE)
def _dynamics_loop(code, c, width, S, odd, wide):
    b0 = odd * SET
    b1 = SET - odd * SET
    limit = np.inf if wide else SIN_SMALL_MAX
    # three loops, each a short chain of dependent operations (module docstring:
    # dynamics): the half-kick and the drift; sin α1 and the second half-kick; the
    # flag and the energy sums
    for j in range(width):
        a0, w0, s0, sin0, xi = _start(c, j, S, odd)
        k, cc, _, dt, hdt, p0, p1, p2 = _params(c, j, S)
        a1, wh, s1, _ = kick_drift(code, k, cc, dt, hdt, p0, p1, p2, xi, a0, w0, s0, sin0)
        S[ix(c, R_ALPHA + b1, j)] = a1
        S[ix(c, R_WH, j)] = wh
        S[ix(c, R_RELAY + b1, j)] = s1
    for j in range(width):
        xi = S[ix(c, R_XI + odd, j)]
        k, _, damp, _, hdt, p0, p1, p2 = _params(c, j, S)
        a1, wh, s1 = _drifted(c, j, S, odd)
        w1, sin1, _ = kick(code, wide, k, damp, hdt, p0, p1, p2, xi, a1, wh, s1)
        S[ix(c, R_OMEGA + b1, j)] = w1
        S[ix(c, R_SIN + b1, j)] = sin1
    for j in range(width):
        a0, w0, s0, _, xi = _start(c, j, S, odd)
        _, _, _, _, _, p0, p1, p2 = _params(c, j, S)
        a1, wh, s1 = _drifted(c, j, S, odd)
        w1 = S[ix(c, R_OMEGA + b1, j)]
        m0 = R.escapement_torque(code, p0, p1, p2, a0, w0, s0)
        m1 = R.escapement_torque(code, p0, p1, p2, a1, wh, s1)
        # flagged: a possible record; a step leaving |α| ≤ 1 in the narrow loop (the
        # event pass redoes it with sin_lane); a NaN ξ, which makes α1 NaN (a normal
        # for the slow path)
        ev = has_event(code, p1, a0, a1, w0, w1, s0, m0, m1) | (not abs(a1) <= limit)
        S[ix(c, R_FLAG, j)] = 1.0 if ev else 0.0
        # the energy sums (module docstring: energies); a flagged step's are written
        # again by the event pass, from the start set (split at a crossing)
        d_in, d_diss, d_noise = _terms(a0, a1, w0, w1, xi, m0, m1)
        S[ix(c, R_EDISS + b1, j)] = S[ix(c, R_EDISS + b0, j)] + d_diss
        S[ix(c, R_ENOISE + b1, j)] = S[ix(c, R_ENOISE + b0, j)] + d_noise
        if code != E.RELAY:
            # adding −0.0 leaves a sum as it is (−0.0 included), as no addition would
            S[ix(c, R_EIN, j)] += -0.0 if ev else d_in
    # a separate integer OR over the flags (inside the loop above, or as an early
    # exit, it would keep the loops from vectorising)
    bits = np.int64(0)
    for j in range(width):
        bits |= bits_of(S[ix(c, R_FLAG, j)])
    return bits != 0


@njit(**_FLAGS)
def _records(code, n, lane, par, start, end, torques, acc, out):
    """The records of step n of ``lane``, from the step's start and end: a tick, the
    swing's extremes, an upward zero crossing.

    Bundles (tuples): ``par`` = (Δt, p1, γ, I); ``start`` = (α0, ω0, relay, ξ) and
    ``end`` = (α1, ω1, relay, ω½) of the step; ``torques`` = (M0, M1) at its ends;
    ``out`` = (cross, ticks, nc, nt), the record buffers and counts. ``acc`` =
    [Σ(M0 + M1)Δα, Σ(ω0 + ω1)Δα, ΣξΔα, α_max, α_min] (torques per unit inertia) is
    updated: the energies split at a crossing, and written as E_in = ½I·acc[0],
    E_diss = ½γ·acc[1], E_noise = I·acc[2]."""
    dt, p1, gamma, inertia = par
    a0, w0, s0, xi = start
    a1, w1, s1, wh = end
    m0, m1 = torques
    cross, ticks, nc, nt = out
    d = _terms(a0, a1, w0, w1, xi, m0, m1)
    th, side = R.verlet_tick(code, p1, a0, a1, w0, w1, wh, s0, s1, m0, m1, dt)
    if th >= 0.0:
        ticks[lane, nt[lane], 0] = (n + th) * dt
        ticks[lane, nt[lane], 1] = side
        nt[lane] += 1
    a_max, a_min = K.turning_point(a0, w0, w1, dt, acc[3], acc[4])
    nc[lane], sums = K.crossing(
        cross,
        lane,
        nc[lane],
        n,
        dt,
        (a0, a1, w0, w1),
        (acc[0], acc[1], acc[2], a_max, a_min),
        d,
        (0.5 * inertia, 0.5 * gamma, inertia),
    )
    acc[0], acc[1], acc[2], acc[3], acc[4] = sums


@njit(**_INLINE)
def _book_run(code, m0, a0, mark, acc_in):
    """E_in of the unflagged steps since the last flagged one, for the relay (code 1):
    its torque M = M0 is constant between flagged steps, so Σ(M + M)Δα telescopes to
    2M·(α0 − α at the end of the last flagged step). Other forms sum it step by step."""
    return acc_in + (m0 + m0) * (a0 - mark) if code == E.RELAY else acc_in


@njit(**_FLAGS)
def _events(code, n, c, j, S, RS, cross, ticks, nc, nt, acc):
    """Pass 3 for lane j of chunk c: the records of step n (the same step recomputed
    from its start, still in the state set of step n, with sin_lane: its end state is
    written again, as the vector pass wrote it unless |α1| > 1)."""
    odd = n & 1
    xi = S[ix(c, R_XI + odd, j)]
    if xi != xi:
        # the ziggurat's slow path, from the word the noise pass drew
        s0, s1, s2, s3 = _state(RS, c, j)
        z, s0, s1, s2, s3 = normal_slow(RS[wx(c, 4, j)], s0, s1, s2, s3)
        _set_state(RS, c, j, s0, s1, s2, s3)
        S[ix(c, R_XI + odd, j)] = S[ix(c, R_N0, j)] * z
    a0, w0, s0, xi, a1, w1, s1, sin1, m0, m1, wh = _lane_step(code, True, c, j, S, odd)
    b0, b1 = odd * SET, SET - odd * SET
    S[ix(c, R_ALPHA + b1, j)] = a1
    S[ix(c, R_OMEGA + b1, j)] = w1
    S[ix(c, R_RELAY + b1, j)] = s1
    S[ix(c, R_SIN + b1, j)] = sin1
    if not has_event(code, S[ix(c, R_E1, j)], a0, a1, w0, w1, s0, m0, m1):
        # only redone (beyond |α| = 1, or a slow-path normal): its sums as an
        # unflagged step's, so the records do not depend on which loop ran it
        d_in, d_diss, d_noise = _terms(a0, a1, w0, w1, xi, m0, m1)
        S[ix(c, R_EDISS + b1, j)] = S[ix(c, R_EDISS + b0, j)] + d_diss
        S[ix(c, R_ENOISE + b1, j)] = S[ix(c, R_ENOISE + b0, j)] + d_noise
        if code != E.RELAY:
            S[ix(c, R_EIN, j)] += d_in
        return
    acc[0] = _book_run(code, m0, a0, S[ix(c, R_MARK, j)], S[ix(c, R_EIN, j)])
    S[ix(c, R_MARK, j)] = a1
    acc[1] = S[ix(c, R_EDISS + b0, j)]
    acc[2] = S[ix(c, R_ENOISE + b0, j)]
    acc[3] = S[ix(c, R_AMAX, j)]
    acc[4] = S[ix(c, R_AMIN, j)]
    par = (S[ix(c, R_DT, j)], S[ix(c, R_E1, j)], S[ix(c, R_GAMMA, j)], S[ix(c, R_INERTIA, j)])
    _records(
        code,
        n,
        c * WIDTH + j,
        par,
        (a0, w0, s0, xi),
        (a1, w1, s1, wh),
        (m0, m1),
        acc,
        (cross, ticks, nc, nt),
    )
    S[ix(c, R_EIN, j)] = acc[0]
    S[ix(c, R_EDISS + b1, j)] = acc[1]
    S[ix(c, R_ENOISE + b1, j)] = acc[2]
    S[ix(c, R_AMAX, j)] = acc[3]
    S[ix(c, R_AMIN, j)] = acc[4]


def event_pass_signature(code: int) -> tuple:
    """The argument types the lane kernels of escapement code ``code`` call
    :func:`_events` with (the code a literal, as in every kernel of the code)."""
    from numba import types

    rows = types.Array(types.float64, 1, "C")
    counts = types.Array(types.int64, 1, "C")
    records = types.Array(types.float64, 3, "C")
    words = types.Array(types.uint64, 1, "C")
    index = (types.int64,) * 3  # step, chunk, lane
    return (types.literal(int(code)), *index, rows, words, records, records, counts, counts, rows)


def compile_event_pass(code: int) -> None:
    """Compile (or load) :func:`_events` for the lanes of escapement code ``code``: the
    last function their kernel compiles (a third of its time), which a first run has
    this process compile while a child compiles the rest (:mod:`horolab.engine.ahead`)."""
    _events.compile(event_pass_signature(code))


@njit(**_INLINE)
def _run_one(code, ncode, raw_kind, step0, n_steps, S, RS, table, cross, ticks, nc, nt):
    """A single lane (chunk 0, lane 0) by a scalar loop with its state in registers:
    the same functions as the vector passes in the same order, so the same bits,
    without their per-step overhead."""
    cap_c, cap_t = cross.shape[1], ticks.shape[1]
    if nc[0] >= cap_c or nt[0] >= cap_t:
        return 0
    acc = np.empty(5)
    k, cc, inertia = S[ix(0, R_K, 0)], S[ix(0, R_C, 0)], S[ix(0, R_INERTIA, 0)]
    damp, gamma, dt = S[ix(0, R_DAMP, 0)], S[ix(0, R_GAMMA, 0)], S[ix(0, R_DT, 0)]
    hdt, mark = S[ix(0, R_HDT, 0)], S[ix(0, R_MARK, 0)]
    p0, p1, p2 = S[ix(0, R_E0, 0)], S[ix(0, R_E1, 0)], S[ix(0, R_E2, 0)]
    q0, q1, q2 = S[ix(0, R_N0, 0)], S[ix(0, R_N1, 0)], S[ix(0, R_N2, 0)]
    q3, q4 = S[ix(0, R_N3, 0)], S[ix(0, R_N4, 0)]
    b = (step0 & 1) * SET
    a, w, s, sn = (
        S[ix(0, R_ALPHA + b, 0)],
        S[ix(0, R_OMEGA + b, 0)],
        S[ix(0, R_RELAY + b, 0)],
        S[ix(0, R_SIN + b, 0)],
    )
    e_in, e_diss, e_noise = S[ix(0, R_EIN, 0)], S[ix(0, R_EDISS + b, 0)], S[ix(0, R_ENOISE + b, 0)]
    r0, r1, r2, r3 = RS[wx(0, 0, 0)], RS[wx(0, 1, 0)], RS[wx(0, 2, 0)], RS[wx(0, 3, 0)]
    done = n_steps
    for i in range(n_steps):
        n = step0 + i
        if raw_kind == 1:
            wd, r0, r1, r2, r3 = next_word(r0, r1, r2, r3)
            z, r0, r1, r2, r3 = normal(wd, r0, r1, r2, r3)
            xi = q0 * z
        elif raw_kind == 2:
            wd, r0, r1, r2, r3 = next_word(r0, r1, r2, r3)
            xi = R.noise_torque_lane(ncode, q0, q1, q2, q3, q4, table, unit(wd))
        else:
            xi = 0.0
        a1, w1, s1, sn1, m0, m1, wh = step(
            code, True, k, cc, damp, dt, hdt, p0, p1, p2, xi, a, w, s, sn
        )
        if has_event(code, p1, a, a1, w, w1, s, m0, m1):
            acc[0], acc[1], acc[2] = _book_run(code, m0, a, mark, e_in), e_diss, e_noise
            mark = a1
            acc[3], acc[4] = S[ix(0, R_AMAX, 0)], S[ix(0, R_AMIN, 0)]
            _records(
                code,
                n,
                0,
                (dt, p1, gamma, inertia),
                (a, w, s, xi),
                (a1, w1, s1, wh),
                (m0, m1),
                acc,
                (cross, ticks, nc, nt),
            )
            e_in, e_diss, e_noise = acc[0], acc[1], acc[2]
            S[ix(0, R_AMAX, 0)], S[ix(0, R_AMIN, 0)] = acc[3], acc[4]
        else:
            d_in, d_diss, d_noise = _terms(a, a1, w, w1, xi, m0, m1)
            if code != E.RELAY:
                e_in += d_in
            e_diss += d_diss
            e_noise += d_noise
        a, w, s, sn = a1, w1, s1, sn1
        if nc[0] >= cap_c or nt[0] >= cap_t:
            done = i + 1
            break
    b = ((step0 + done) & 1) * SET
    S[ix(0, R_ALPHA + b, 0)], S[ix(0, R_OMEGA + b, 0)] = a, w
    S[ix(0, R_RELAY + b, 0)], S[ix(0, R_SIN + b, 0)] = s, sn
    S[ix(0, R_EIN, 0)], S[ix(0, R_EDISS + b, 0)], S[ix(0, R_ENOISE + b, 0)] = e_in, e_diss, e_noise
    S[ix(0, R_MARK, 0)] = mark
    RS[wx(0, 0, 0)], RS[wx(0, 1, 0)], RS[wx(0, 2, 0)], RS[wx(0, 3, 0)] = r0, r1, r2, r3
    return done


#: a chunk runs the wide loop for a block when a lane is beyond this angle, or has been
#: since its last crossing: within a block of 20 µs steps α moves by a few 0.01 rad
WIDE_FROM_RAD = 0.9


@njit(**_INLINE)
def _swings_wide(c, width, S, odd):
    """Whether chunk c should run its next block in the wide loop: a lane at |α| >
    WIDE_FROM_RAD now or at a turning point since its last crossing. Either loop gives
    the same bits; this only saves the narrow loop's redoing steps beyond 1 rad."""
    for j in range(width):
        a = abs(S[ix(c, R_ALPHA + odd * SET, j)])
        if max(a, S[ix(c, R_AMAX, j)], -S[ix(c, R_AMIN, j)]) > WIDE_FROM_RAD:
            return True
    return False


@njit(**_INLINE)
def _run(
    relay,
    code,
    ncode,
    raw_kind,
    widths,
    c_lo,
    c_hi,
    step0,
    n_steps,
    S,
    RS,
    table,
    cross,
    ticks,
    nc,
    nt,
):
    acc = np.empty(5)
    cap_c, cap_t = cross.shape[1], ticks.shape[1]
    done = 0
    while done < n_steps:
        # a step writes at most one crossing and one tick per lane: a block no longer
        # than the room left in every buffer cannot overflow one
        room = BLOCK
        for lane in range(c_lo * WIDTH, c_hi * WIDTH):
            room = min(room, cap_c - nc[lane], cap_t - nt[lane])
        if room <= 0:
            return done
        steps = min(room, n_steps - done)
        to_wide = False
        # chunk by chunk through the block: one chunk's rows stay in the L1 cache for
        # all its steps (the lanes are independent, so the order does not matter)
        for c in range(c_lo, c_hi):
            # the lanes of this chunk: a run-time trip count (a constant WIDTH would be
            # unrolled into scalar code before the loop vectoriser saw it)
            width = widths[c]
            # (the wide loop only in the relay's second kernel, a constant here: the
            # other forms, rarer, redo their steps beyond 1 rad, and compile faster)
            wide = False
            if relay != 0:
                wide = _swings_wide(c, width, S, (step0 + done) & 1)
            for i in range(steps):
                n = step0 + done + i
                # the parity and the loop's width as literals in each branch: constant
                # row offsets, and no select for sin α in the narrow loop
                if (n & 1) == 0:
                    _noise_pass(ncode, raw_kind, 0, c, width, S, RS, table)
                    if relay == 2:
                        if wide:
                            hit = _dynamics_pass(1, 1, c, width, S, 0, True)
                        else:
                            hit = _dynamics_pass(1, 1, c, width, S, 0, False)
                    elif relay == 1:
                        to_wide |= wide
                        hit = _dynamics_pass(1, 1, c, width, S, 0, False)
                    else:
                        hit = _dynamics_pass(0, code, c, width, S, 0, False)
                else:
                    _noise_pass(ncode, raw_kind, 1, c, width, S, RS, table)
                    if relay == 2:
                        if wide:
                            hit = _dynamics_pass(1, 1, c, width, S, 1, True)
                        else:
                            hit = _dynamics_pass(1, 1, c, width, S, 1, False)
                    elif relay == 1:
                        to_wide |= wide
                        hit = _dynamics_pass(1, 1, c, width, S, 1, False)
                    else:
                        hit = _dynamics_pass(0, code, c, width, S, 1, False)
                if hit:
                    for j in range(width):
                        if S[ix(c, R_FLAG, j)] != 0.0:
                            _events(code, n, c, j, S, RS, cross, ticks, nc, nt, acc)
        done += steps
        if to_wide:
            # the relay's kernel without the wide loop ran a block that a chunk would
            # have run in it (the same bits, with more steps redone): -1 - (the steps
            # done), for the caller to go on in the kernel with it (Kernels.advance)
            return -1 - done
    return n_steps


_NOISE_NAMES = {NOISE_NONE: "quiet", NOISE_GAUSSIAN: "white", NOISE_MB: "mb", NOISE_TABLE: "gas"}


@dataclass(frozen=True)
class Kernels:
    """The compiled kernels of one variant (an escapement code and a noise code):
    :func:`integrate_lanes` and :func:`integrate_groups` pick them.

    Each variant is compiled on its first use only (and cached on disk), with its
    escapement and noise codes as constants: a command compiles the variants it runs,
    not all of them. So is the relay's wide loop: ``lanes`` of the relay stops after
    a block that a chunk would have run in it, and :meth:`advance` goes on in ``wide``.
    """

    one: Any  # a single clock: the scalar loop
    lanes: Any  # chunks of lanes, one thread (a group per thread: :func:`integrate_groups`)
    wide: Any = None  # the relay's lanes with the wide loop (None for the other forms)

    def advance(self, code, widths, c_lo, c_hi, step0, n_steps, *arrays) -> int:
        """Chunks ``c_lo:c_hi`` advanced by ``lanes`` and, after the first block a
        chunk of the relay would have run in the wide loop, by ``wide``: the steps
        done (the arguments are :func:`integrate_lanes`'s)."""
        done = self.lanes(code, widths, c_lo, c_hi, step0, n_steps, *arrays)
        if done >= 0:
            return done
        done = -1 - done
        return done + self.wide(code, widths, c_lo, c_hi, step0 + done, n_steps - done, *arrays)


_KERNELS: dict[tuple[int, int], Kernels] = {}


def variants() -> list[tuple[int, int]]:
    """Every (escapement code, noise code) a run may need."""
    return [(code, ncode) for code in R.ESCAPEMENT_CODES for ncode in R.NOISE_CODES]


def kernels(code: int, ncode: int) -> Kernels:
    """The kernels for escapement code ``code`` and noise code ``ncode``, made on first use.

    Raises ValueError for a code the rules do not implement (:func:`rules.check_codes`)."""
    R.check_codes(code, ncode)
    key = (int(code), int(ncode))
    k = _KERNELS.get(key)
    if k is None:
        k = _KERNELS[key] = _make_kernels(*key)
    return k


def _named(f, name: str):
    # a name of its own per variant: numba's cache keeps one index file per name
    f.__name__ = f.__qualname__ = name
    return f


def _make_kernels(fcode: int, ncode: int) -> Kernels:
    raw_kind = R.RAW_OF_NOISE[ncode]
    relay = fcode == E.RELAY
    tag = f"{'relay' if relay else f'esc{fcode}'}_{_NOISE_NAMES[ncode]}"
    # the escapement code, the noise code and its raw kind are constants of each
    # closure (free variables), so numba prunes the branches of the other variants
    # (the ``code`` argument is the same number, for the callers' one signature); so
    # is ``rflag``: 0 for the other forms, 1 for the relay's lanes without the wide
    # loop, 2 for its lanes with it
    rflag = 1 if relay else 0

    def one(code, step0, n_steps, S, RS, table, cross, ticks, nc, nt):
        prefer_wide_vectors()
        return _run_one(fcode, ncode, raw_kind, step0, n_steps, S, RS, table, cross, ticks, nc, nt)

    def lanes_of(rf: int, name: str):
        def lanes(code, widths, c_lo, c_hi, step0, n_steps, S, RS, table, cross, ticks, nc, nt):
            prefer_wide_vectors()
            return _run(
                rf, fcode, ncode, raw_kind, widths, c_lo, c_hi, step0,
                n_steps, S, RS, table, cross, ticks, nc, nt,
            )  # fmt: skip

        return njit(**_FLAGS)(_named(lanes, f"{name}_{tag}"))

    one_k = njit(**_FLAGS)(_named(one, f"one_{tag}"))
    return Kernels(one_k, lanes_of(rflag, "lanes"), lanes_of(2, "wide") if relay else None)


def integrate_lanes(
    code, ncode, raw_kind, widths, c_lo, c_hi, step0, n_steps, S, RS, table, cross, ticks, nc, nt
) -> int:
    """Advance the lanes of chunks ``c_lo:c_hi`` (``widths[c]`` lanes in chunk c) by ``n_steps``
    steps from step ``step0``; return the steps done.

    Stops once some lane's crossing or tick buffer is full (the caller empties the
    buffers, resetting the counts ``nc``/``nt``, and calls again): the lanes go in
    blocks of at most ``BLOCK`` steps, none longer than the room left in any buffer,
    and a full buffer ends the call at the end of its block (one clock alone: at the
    step that fills it).
    ``raw_kind``: 0 none, 1 normals, 2 uniforms (``ncode``, the noise code, says what
    they become; ``table`` has at least one entry). ``step0`` is the lanes' step
    count, the same for all of them (its parity picks the state set).

    Each escapement code has kernels of its own per noise code, the codes constants
    (:func:`kernels`); the relay's (code 1, the paper's escapement) alone has the wide
    loop, in a kernel of its own (:meth:`Kernels.advance`). A single clock (one chunk of
    one lane) runs the scalar loop :func:`_run_one`.
    """
    R.check_codes(code, ncode, raw_kind)
    k = kernels(code, ncode)
    if widths.shape[0] == 1 and widths[0] == 1:
        return k.one(code, step0, n_steps, S, RS, table, cross, ticks, nc, nt)
    return k.advance(code, widths, c_lo, c_hi, step0, n_steps, S, RS, table, cross, ticks, nc, nt)


def integrate_groups(
    bounds,
    active,
    code,
    ncode,
    raw_kind,
    widths,
    steps,
    n_steps,
    S,
    RS,
    table,
    cross,
    ticks,
    nc,
    nt,
) -> None:
    """:func:`integrate_lanes` for each active group of chunks ``bounds[g]:bounds[g+1]``,
    one group per thread (:mod:`horolab.engine.threads`: the kernel releases the GIL);
    ``steps[g]`` (the group's step count) is advanced. Groups write disjoint lanes of
    the shared arrays."""
    R.check_codes(code, ncode, raw_kind)
    advance = kernels(code, ncode).advance

    def one(g: int) -> None:
        steps[g] += advance(
            code, widths, bounds[g], bounds[g + 1], steps[g], n_steps, S, RS, table, cross,
            ticks, nc, nt,
        )  # fmt: skip

    on_threads(one, [g for g in range(len(bounds) - 1) if active[g]])
