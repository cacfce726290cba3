"""Many clocks per call: the ensemble drivers.

The fixed-step scheme runs in the lane kernel (:mod:`horolab.engine.lanes`): every
clock is a lane with its own state, its own xoshiro256++ stream (seeded from the
clock's numpy ``Generator``, :mod:`horolab.engine.rng`) and its own event buffers;
the lanes are split into one group of chunks per core (a thread each) and vectorised
inside a chunk. The event scheme runs in its own lane kernel
(:mod:`horolab.engine.lanes_events`), on raw numbers drawn in blocks from the same
per-clock streams; a clock alone runs its single-clock loop
(:mod:`horolab.engine.kernel_events`).

A clock computes the same bits whichever lane, chunk or group it runs in, so an
ensemble of one equals :func:`horolab.simulate`, and a clock's result does not
depend on which other clocks it ran with — both tested bit for bit.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
from numba import njit

from ..model import Clock
from . import ahead as A
from . import kernel as K
from . import lanes as L
from . import lanes_events as LE
from .driver import (
    DEFAULT_BLOCK_STEPS,
    KernelArgs,
    RawRun,
    draw_raw,
    expected_duration_s,
    initial_state,
    kernel_args,
    searches_limit_cycle,
    start_amplitudes_rad,
)
from .kernel_events import integrate_chunk_events
from .rng import seed_state
from .threads import on_threads

#: Most raw noise values held at once by an ensemble (16 MB of float64).
MAX_BLOCK_VALUES = 1 << 21
#: the fields of a clock's ``st`` that both lane kernels' state rows hold, in their order
_STATE_FIELDS = [K.ALPHA, K.OMEGA, K.RELAY, K.SIN, K.E_IN, K.E_DISS, K.E_NOISE, K.A_MAX, K.A_MIN]


@njit(cache=True, nogil=True)
def _events_each(active, offset, n_raw, raw, state, pars, noise, out):
    """The event scheme for every active clock in turn (it has no interleaved form).

    Bundles (tuples of per-clock arrays): ``state`` = (st, ist); ``pars`` = (k, c,
    inv_i, γ, Δt, esc) (:func:`driver.kernel_args`); ``noise`` = (code, params, table),
    the code and table shared; ``out`` = (cross, ticks). Clock m takes the raw numbers
    ``raw[m, offset[m]:n_raw[m]]``; ``offset`` is advanced."""
    st, ist = state
    k, c, inv_i, gamma, dt, esc = pars
    ncode, npar, table = noise
    cross, ticks = out
    for m in range(st.shape[0]):
        if active[m] and offset[m] < n_raw[m]:
            offset[m] += integrate_chunk_events(
                st[m],
                ist[m],
                raw[m, offset[m] : n_raw[m]],
                k[m],
                c[m],
                inv_i[m],
                gamma[m],
                dt[m],
                esc[m],
                ncode,
                npar[m],
                table,
                cross[m],
                ticks[m],
            )


def event_pars(args: list[KernelArgs]) -> tuple:
    """The ``pars`` bundle of :func:`_events_each` for clocks with these kernel arguments."""
    esc = np.stack([a.esc for a in args]) if args else np.zeros((0, 4))
    columns = (np.array([getattr(a, f) for a in args]) for f in ("k", "c", "inv_i", "gamma", "dt"))
    return (*columns, esc)


def run_ensemble(
    clocks: list[Clock],
    crossings: int | list[int],
    rngs: list[np.random.Generator],
    block_steps: int = DEFAULT_BLOCK_STEPS,
    progress=None,
) -> list[RawRun]:
    """Integrate every clock until it has ``crossings`` upward zero crossings (each or per clock).

    The clocks may differ in everything — scheme, noise, escapement, pendulum, Δt,
    seeds: they run in one kernel call per group of :func:`ensemble_groups`. Each
    clock's stream is seeded from its ``rngs`` entry; a clock's result does not depend
    on the clocks it runs with.
    """
    m = len(clocks)
    if m == 0:
        return []
    need = np.broadcast_to(np.asarray(crossings, dtype=np.int64), (m,))
    streams = [seed_state(r) for r in rngs]
    runs: list[RawRun | None] = [None] * m
    for idx in ensemble_groups(clocks):
        group = [clocks[i] for i in idx]
        run = _run_lanes
        if group[0].integration.scheme == "rk4-events":
            run = _run_event_lanes if len(group) > 1 else _run_events
        part = run(group, need[idx], [streams[i] for i in idx], block_steps, progress)
        for i, r in zip(idx, part, strict=True):
            runs[i] = r
    return runs  # type: ignore[return-value]


def ensemble_key(clock: Clock) -> tuple:
    """What the clocks of one kernel call share: the integration scheme, the noise code,
    its raw numbers and its table, and the escapement code (a constant of both lane
    kernels)."""
    scheme = clock.integration.scheme
    kn = clock.noise.kernel_noise(clock.integration.dt_s)
    code = int(clock.escapement.kernel_params()[0])
    return (scheme, kn.code, kn.raw, kn.table.tobytes(), code)


def ensemble_groups(clocks: list[Clock]) -> list[list[int]]:
    """The clocks' indices grouped by :func:`ensemble_key`, each group in order.

    Parameters
    ----------
    clocks : list of Clock
        The clocks of an ensemble.

    Returns
    -------
    list of list of int
        One list of indices per kernel call, in the order of their first clock.
    """
    groups: dict[tuple, list[int]] = {}
    for i, clock in enumerate(clocks):
        groups.setdefault(ensemble_key(clock), []).append(i)
    return list(groups.values())


def _limits(clocks: list[Clock], need: np.ndarray) -> tuple[list[float], np.ndarray]:
    """Start amplitudes and the most steps each clock may take."""
    a0 = start_amplitudes_rad(clocks)
    max_steps = np.array(
        [
            int(
                math.ceil(
                    (
                        cl.integration.max_time_factor * expected_duration_s(cl, need[i], a0[i])
                        + 10.0 * cl.pendulum.small_amplitude_period_s
                    )
                    / cl.integration.dt_s
                )
            )
            for i, cl in enumerate(clocks)
        ]
    )
    return a0, max_steps


def _period_steps(clocks: list[Clock], a0: list[float]) -> np.ndarray:
    """Each clock's free period at its start amplitude, in steps (an estimate)."""
    return np.array(
        [
            cl.pendulum.free_period_s(min(max(a, 1e-6), 3.0)) / cl.integration.dt_s
            for cl, a in zip(clocks, a0, strict=True)
        ]
    )


def _steps_left(crossings_left: np.ndarray, period_steps: np.ndarray) -> np.ndarray:
    """About the steps that many crossings still take, and a margin (at least 1024, even):
    the last call of a run asks for no more, so no steps are taken for nothing."""
    left = np.maximum(crossings_left * period_steps * 1.02 + 256, 1024).astype(np.int64)
    return left + left % 2


def _buffer_rows(clocks: list[Clock], block_steps: int) -> int:
    """Crossing-buffer rows for a block: 4× the periods it can hold, and a margin."""
    dt = max(cl.integration.dt_s for cl in clocks)
    t0 = min(cl.pendulum.small_amplitude_period_s for cl in clocks)
    return max(64, int(4 * block_steps * dt / t0) + 16)


def _groups(n: int) -> int:
    return max(1, min(n, numba.get_num_threads()))


def lane_layout(n_clocks: int, groups: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Chunk widths and each clock's lane: the clocks spread over enough chunks for
    ``groups`` threads (at most WIDTH lanes each), in whole vectors of VECTOR lanes as
    evenly as they go; the last chunk takes the ``n_clocks % VECTOR`` left over.

    A lane outside a whole vector runs as scalar code, at the cost of about ten vector
    lanes: the driver pads its ensembles to whole vectors (:func:`_run_lanes`).
    """
    vectors, rest = divmod(n_clocks, L.VECTOR)
    n_chunks = max(-(-n_clocks // L.WIDTH), min(groups, max(vectors, 1)))
    widths = np.array(
        [L.VECTOR * (vectors // n_chunks + (c < vectors % n_chunks)) for c in range(n_chunks)],
        dtype=np.int64,
    )
    widths[-1] += rest
    lanes = np.concatenate([c * L.WIDTH + np.arange(wc) for c, wc in enumerate(widths)])
    return widths, lanes.astype(np.int64)


def _lane_groups(m: int, pad: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The layout of m clocks and ``pad`` copies in lanes, one group of chunks per
    thread: chunk widths, each lane (the copies' last), the groups' chunk bounds and the
    group of each of the m clocks."""
    groups = _groups(m + pad)
    widths, lane = lane_layout(m + pad, groups)
    n_chunks = len(widths)
    groups = min(groups, n_chunks)
    bounds = np.array([g * n_chunks // groups for g in range(groups + 1)], dtype=np.int64)
    group_of = np.searchsorted(bounds, lane[:m] // L.WIDTH, side="right") - 1
    return widths, lane, bounds, group_of


def _aligned_zeros(n: int, dtype, align: int = 64) -> np.ndarray:
    """n zeros starting on an ``align``-byte boundary (a cache line).

    Chunks are whole cache lines long, so with the array aligned no line holds the
    numbers of two chunks: threads that step neighbouring chunks never write to one
    line (false sharing, which costs a third of the speed of two threads here).
    """
    size = np.dtype(dtype).itemsize
    buf = np.zeros(n + align // size, dtype=dtype)
    skip = (-buf.ctypes.data % align) // size
    return buf[skip : skip + n]


def pack_lanes(
    clocks: list[Clock],
    amplitudes_rad: list[float],
    streams: list[np.ndarray],
    lanes: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The lane kernel's arrays (S, RS, table) for clocks at rest at their amplitudes;
    clock i in lane ``lanes[i]`` (default: one after the other)."""
    w = L.WIDTH
    if lanes is None:
        lanes = np.arange(len(clocks))
    n_chunks = int(lanes.max()) // w + 1
    S = _aligned_zeros(n_chunks * L.ROWS * w, np.float64)
    RS = _aligned_zeros(n_chunks * L.RS_WORDS * w, np.uint64)
    V = S.reshape(n_chunks, L.ROWS, w)
    VR = RS.reshape(n_chunks, L.RS_WORDS, w)
    table = np.zeros(1)
    for i, cl in enumerate(clocks):
        k, c, inv_i, gamma, dt, esc, kn = kernel_args(cl)
        st, _ = initial_state(cl, amplitudes_rad[i])
        ch, j = divmod(int(lanes[i]), w)
        V[ch, list(L.STATE_ROWS), j] = st[_STATE_FIELDS]
        V[ch, L.R_MARK, j] = st[K.ALPHA]
        damp = 1.0 / (1.0 + c * 0.5 * dt)
        # torques per unit inertia: the escapement's p0, and the noise's scale and mean
        q = kn.params[:5] * np.array([inv_i, 1.0, 1.0, 1.0, inv_i])
        inertia = cl.pendulum.inertia
        params = (k, c, inertia, damp, gamma, dt, 0.5 * dt, esc[1] * inv_i, esc[2], esc[3], *q)
        V[ch, list(L.PARAM_ROWS), j] = params
        VR[ch, :4, j] = streams[i]
        if kn.code == 3:
            table = kn.table
    return S, RS, table


class _Records:
    """The records of ``m`` clocks gathered block by block, as both schemes gather
    them: each clock's crossings up to its need (counted in ``n_cross`` and reported
    to ``progress``), and its ticks."""

    def __init__(self, m: int, progress) -> None:
        self.cross: list[list[np.ndarray]] = [[] for _ in range(m)]
        self.ticks: list[list[np.ndarray]] = [[] for _ in range(m)]
        self.n_cross = np.zeros(m, dtype=np.int64)
        self.progress = progress

    def add(self, i: int, need, cross: np.ndarray, ticks: np.ndarray) -> None:
        """Clock i's new crossing rows (the first it still needs of them) and tick rows."""
        rows = cross[: int(need - self.n_cross[i])]
        if len(rows):
            self.cross[i].append(rows.copy())
            self.n_cross[i] += len(rows)
            if self.progress is not None:
                self.progress.update(len(rows))
        if len(ticks):
            self.ticks[i].append(ticks.copy())

    def take_lanes(self, idx, lane, need, limit_s, cross, ticks, nc, nt) -> None:
        """The new records of clocks ``idx`` from their lanes' buffers (crossings before
        each clock's time limit), and every buffer emptied (``nc``, ``nt`` reset)."""
        for i in idx:
            q = lane[i]
            rows = cross[q, : nc[q]]
            self.add(i, need[i], rows[rows[:, K.C_TIME] < limit_s[i]], ticks[q, : nt[q]])
        nc[:] = 0
        nt[:] = 0


def _run_lanes(
    clocks: list[Clock],
    need: np.ndarray,
    streams: list[np.ndarray],
    block_steps: int,
    progress,
) -> list[RawRun]:
    """The fixed-step scheme for clocks of one :func:`ensemble_key`, in the lane kernel."""
    m = len(clocks)
    w = L.WIDTH
    code = int(clocks[0].escapement.kernel_params()[0])
    kn0 = clocks[0].noise.kernel_noise(clocks[0].integration.dt_s)
    early = _compile_ahead(clocks, code, kn0.code)
    a0, max_steps = _limits(clocks, need)
    if early is not None:
        early.wait()
    # pad to whole vectors with copies of the last clock (a lane in scalar code costs
    # as much as ten in a vector); the copies' records are never read
    pad = (-m) % L.VECTOR if m > 1 else 0
    widths, lane, bounds, group_of = _lane_groups(m, pad)
    n_chunks, groups = len(widths), len(bounds) - 1
    S, RS, table = pack_lanes(
        clocks + clocks[-1:] * pad,
        a0 + a0[-1:] * pad,
        streams + [streams[-1].copy() for _ in range(pad)],
        lane,
    )
    lane = lane[:m]
    steps = np.zeros(groups, dtype=np.int64)
    cap = _buffer_rows(clocks, block_steps)
    lanes = n_chunks * w
    cross = np.empty((lanes, cap, K.C_COLS))
    ticks = np.empty((lanes, 4 * cap, 2))
    nc = np.zeros(lanes, dtype=np.int64)
    nt = np.zeros(lanes, dtype=np.int64)
    dts = np.array([cl.integration.dt_s for cl in clocks])
    limit_s = max_steps * dts
    rec = _Records(m, progress)
    active = np.ones(m, dtype=np.bool_)
    period_steps = _period_steps(clocks, a0)
    while active.any():
        g_active = np.zeros(groups, dtype=np.bool_)
        g_active[group_of[active]] = True
        # near the end, ask for about the steps the slowest clock still needs (the lanes
        # of a group all step together: steps past a clock's last crossing are wasted)
        left = _steps_left(need - rec.n_cross, period_steps)[active]
        n_steps = int(min(block_steps, left.max()))
        args = (code, kn0.code, kn0.raw, widths)
        tail = (S, RS, table, cross, ticks, nc, nt)
        if groups == 1:
            steps[0] += L.integrate_lanes(*args, 0, n_chunks, steps[0], n_steps, *tail)
        else:
            L.integrate_groups(bounds, g_active, *args, steps, n_steps, *tail)
        rec.take_lanes(np.flatnonzero(active), lane, need, limit_s, cross, ticks, nc, nt)
        active &= (rec.n_cross < need) & (steps[group_of] < max_steps)
    return [
        _raw_run(rec.cross[i], rec.ticks[i], need[i], rec.n_cross[i], max_steps[i], dts[i], a0[i])
        for i in range(m)
    ]


def _compile_ahead(clocks: list[Clock], code: int, ncode: int) -> A.Ahead | None:
    """On a first run, the fixed-scheme kernel of these clocks (escapement code ``code``,
    noise code ``ncode``) compiled in a second process while the limit-cycle search
    compiles the event scheme here, and for the lanes their event pass before it
    (:mod:`horolab.engine.ahead`); None where nothing was started."""
    if not any(searches_limit_cycle(c) for c in clocks):
        return None
    k = L.kernels(code, ncode)
    n = 2 if len(clocks) > 1 else 1
    early = A.start(k.lanes if n > 1 else k.one, _events_each, compile_fixed, clocks[0], n)
    if early is not None and n > 1:
        # the lanes' event pass here, before the search: the child's kernel, which
        # compiles it last, then loads it (the single-clock loop compiles as fast as
        # the search: nothing to share)
        L.compile_event_pass(code)
    return early


def compile_fixed(clock: Clock, n: int) -> None:
    """A tiny run of ``n`` copies of ``clock`` in the fixed scheme from its predicted
    steady amplitude (no limit-cycle search): it compiles, or loads, the kernel that a
    run of ``n`` such clocks calls (the single-clock loop, or the lanes)."""
    integ = dataclasses.replace(clock.integration, start="steady", transient_periods=0)
    probe = dataclasses.replace(clock, integration=integ)
    run_ensemble([probe] * n, 1, [np.random.default_rng(i) for i in range(n)])


def _joined(cross_parts, tick_parts) -> tuple[np.ndarray, np.ndarray]:
    """A clock's crossing and tick records, joined; no tick after the last crossing."""
    cr = np.concatenate(cross_parts) if cross_parts else np.empty((0, K.C_COLS))
    tk = np.concatenate(tick_parts) if tick_parts else np.empty((0, 2))
    if len(cr):
        tk = tk[tk[:, 0] <= cr[-1, 0]]
    return cr, tk


def _raw_run(cross_parts, tick_parts, need, n_cross, max_steps, dt, a0) -> RawRun:
    """A clock's records; ``steps``: the steps up to its last needed crossing (or the limit)."""
    cr, tk = _joined(cross_parts, tick_parts)
    completed = bool(n_cross >= need)
    steps = int(cr[-1, K.C_TIME] / dt) + 1 if completed and len(cr) else int(max_steps)
    return RawRun(cr, tk, steps, completed, a0)


def _run_events(
    clocks: list[Clock],
    need: np.ndarray,
    streams: list[np.ndarray],
    block_steps: int,
    progress,
) -> list[RawRun]:
    """The event scheme by its single-clock loop: the clocks in turn, on one thread, on
    noise drawn in blocks (a clock alone; an ensemble runs :func:`_run_event_lanes`)."""
    m = len(clocks)
    args = [kernel_args(c) for c in clocks]
    kns = [a.kn for a in args]
    pars = event_pars(args)
    noise = (kns[0].code, np.stack([kn.params for kn in kns]), kns[0].table)
    # keep the noise block of the whole ensemble near 16 MB (results do not depend on
    # it)
    block_steps = int(min(block_steps, max(4096, MAX_BLOCK_VALUES // m)))
    a0, max_steps = _limits(clocks, need)
    st = np.empty((m, K.ST_SIZE))
    ist = np.empty((m, K.IST_SIZE), dtype=np.int64)
    for i, cl in enumerate(clocks):
        st[i], ist[i] = initial_state(cl, a0[i])
    cap = _buffer_rows(clocks, block_steps)
    cross = np.empty((m, cap, K.C_COLS))
    ticks = np.empty((m, 4 * cap, 2))
    raw = np.zeros((m, block_steps))
    rec = _Records(m, progress)
    active = np.ones(m, dtype=np.bool_)
    period_steps = _period_steps(clocks, a0)
    while active.any():
        n_raw = np.zeros(m, dtype=np.int64)
        left = _steps_left(need - rec.n_cross, period_steps)
        for i in np.flatnonzero(active):
            # about the steps still needed: noise drawn and steps integrated past the
            # last needed crossing are wasted (results do not depend on block sizes)
            n_raw[i] = min(block_steps, int(left[i]), int(max_steps[i] - ist[i, K.STEP]))
            draw_raw(streams[i], kns[i], int(n_raw[i]), out=raw[i])
        offset = np.zeros(m, dtype=np.int64)
        while True:
            busy = active & (offset < n_raw)
            if not busy.any():
                break
            _events_each(busy, offset, n_raw, raw, (st, ist), pars, noise, (cross, ticks))
            for i in np.flatnonzero(busy):
                nc, nt = int(ist[i, K.NCROSS]), int(ist[i, K.NTICK])
                rec.add(i, need[i], cross[i, :nc], ticks[i, :nt])
                ist[i, K.NCROSS] = 0
                ist[i, K.NTICK] = 0
                if rec.n_cross[i] >= need[i]:
                    active[i] = False
        active &= ist[:, K.STEP] < max_steps
    runs = []
    for i in range(m):
        cr, tk = _joined(rec.cross[i], rec.ticks[i])
        runs.append(RawRun(cr, tk, int(ist[i, K.STEP]), bool(rec.n_cross[i] >= need[i]), a0[i]))
    return runs


def pack_event_lanes(
    clocks: list[Clock], amplitudes_rad: list[float], lanes: np.ndarray
) -> np.ndarray:
    """The event lane kernel's state array S for clocks at rest at their amplitudes;
    clock i in lane ``lanes[i]``."""
    w = LE.WIDTH
    n_chunks = int(lanes.max()) // w + 1
    S = _aligned_zeros(n_chunks * LE.ROWS * w, np.float64)
    V = S.reshape(n_chunks, LE.ROWS, w)
    for i, cl in enumerate(clocks):
        k, c, inv_i, gamma, dt, esc, kn = kernel_args(cl)
        st, _ = initial_state(cl, amplitudes_rad[i])
        ch, j = divmod(int(lanes[i]), w)
        V[ch, list(LE.STATE_ROWS), j] = st[_STATE_FIELDS]
        V[ch, list(LE.PARAM_ROWS), j] = (k, c, inv_i, gamma, dt, *esc[1:4], *kn.params[:5])
    return S


def _run_event_lanes(
    clocks: list[Clock],
    need: np.ndarray,
    streams: list[np.ndarray],
    block_steps: int,
    progress,
) -> list[RawRun]:
    """The event scheme for clocks of one :func:`ensemble_key`, in its lane kernel.

    Each clock draws its raw numbers from its own stream, block by block, as alone;
    the lanes of a group all take the same steps (a clock past its last needed
    crossing goes on stepping, its records unread)."""
    m = len(clocks)
    w = LE.WIDTH
    a0, max_steps = _limits(clocks, need)
    # pad to whole vectors with copies of the last clock (their records are never read)
    pad = (-m) % L.VECTOR
    widths, lane, bounds, group_of = _lane_groups(m, pad)
    n_chunks, groups = len(widths), len(bounds) - 1
    S = pack_event_lanes(clocks + clocks[-1:] * pad, a0 + a0[-1:] * pad, lane)
    lane = lane[:m]
    args = [kernel_args(c) for c in clocks]
    code, kn0 = int(args[0].esc[0]), args[0].kn
    steps = np.zeros(groups, dtype=np.int64)
    lanes = n_chunks * w
    # keep the noise block of the whole ensemble near 16 MB (results do not depend on it)
    block = int(min(block_steps, max(4096, MAX_BLOCK_VALUES // lanes)))
    cap = _buffer_rows(clocks, block)
    cross = np.empty((lanes, cap, K.C_COLS))
    ticks = np.empty((lanes, 4 * cap, 2))
    nc = np.zeros(lanes, dtype=np.int64)
    nt = np.zeros(lanes, dtype=np.int64)
    raw = np.zeros((lanes, block))
    dts = np.array([cl.integration.dt_s for cl in clocks])
    limit_s = max_steps * dts
    rec = _Records(m, progress)
    active = np.ones(m, dtype=np.bool_)
    period_steps = _period_steps(clocks, a0)
    members = [np.flatnonzero(group_of == g) for g in range(groups)]

    def draw(g: int) -> None:
        # each group's clocks draw their raw numbers on the group's thread
        for i in members[g][active[members[g]]]:
            draw_raw(streams[i], args[i].kn, n_raw, out=raw[lane[i]])

    while active.any():
        # about the steps the slowest clock still needs (steps past a clock's last
        # crossing are wasted)
        n_raw = int(min(block, _steps_left(need - rec.n_cross, period_steps)[active].max()))
        on_threads(draw, list(range(groups)))
        busy = np.zeros(groups, dtype=np.bool_)
        busy[group_of[active]] = True
        cols = np.zeros(groups, dtype=np.int64)
        while busy.any():
            LE.integrate_groups(
                bounds, busy, code, widths, steps, cols, n_raw, S, raw, kn0.code, kn0.table,
                cross, ticks, nc, nt,
            )  # fmt: skip
            rec.take_lanes(np.flatnonzero(active), lane, need, limit_s, cross, ticks, nc, nt)
            busy &= cols < n_raw
        active &= (rec.n_cross < need) & (steps[group_of] < max_steps)
    return [
        _raw_run(rec.cross[i], rec.ticks[i], need[i], rec.n_cross[i], max_steps[i], dts[i], a0[i])
        for i in range(m)
    ]
