"""The noiseless limit cycle: the amplitude a clock settles to, found without waiting.

Starting at rest at +A, one noiseless period later the pendulum is at rest again at
P(A). The limit cycle is the fixed point P(A*) = A*; the return map contracts only
by ≈ 2π/Q per period, so waiting for it takes thousands of periods at Q = 4000,
while the secant method on P(A) − A needs a handful of one-period runs. They use the
Δt-invariant scheme (RK4 with events), so A* is the continuous model's to ~1e-10.

The one-period runs call the event kernel directly (no :func:`horolab.simulate` per
secant step), and an ensemble's clocks search together: each secant step is one
kernel call per thread for the clocks still searching (split evenly over the threads),
the secant update one array operation. Each clock's iterates are the ones it would have
alone (the kernel runs the clocks one by one, and the update is the same IEEE
arithmetic per clock).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from ..model import Clock, NoNoise
from . import kernel as K
from .driver import expected_duration_s, initial_state, kernel_args
from .threads import on_threads

#: step of the one-period runs, s
RETURN_MAP_DT_S = 1e-3
#: secant iterations before a search gives up
MAX_ITERATIONS = 30
#: steps per kernel call of the one-period runs
_BLOCK = 4096
#: crossings the one-period runs are allowed the time of (as the runs of two periods
#: after none of transient that they replace)
_LIMIT_CROSSINGS = 3


def _probe(clock: Clock, dt_s: float) -> Clock:
    return dataclasses.replace(
        clock,
        noise=NoNoise(),
        integration=dataclasses.replace(clock.integration, dt_s=dt_s, scheme="rk4-events"),
    )


def return_maps(
    clocks: Sequence[Clock], amplitudes_rad: Sequence[float], dt_s: float = RETURN_MAP_DT_S
) -> np.ndarray:
    """P(A) of each clock: its next positive turning point, starting at rest at +A
    (noiseless, RK4 with events at step ``dt_s``); NaN where the clock does not
    complete the period in time.

    Parameters
    ----------
    clocks : the clocks (their noise and integration settings are not used).
    amplitudes_rad : the start amplitude A of each clock, rad.
    dt_s : step of the event scheme, s.

    Returns
    -------
    float64[len(clocks)], rad.
    """
    from .ensemble import _groups, event_pars

    m = len(clocks)
    probes = [_probe(c, dt_s) for c in clocks]
    args = [kernel_args(p) for p in probes]
    pars = event_pars(args)
    dt = pars[4]
    noise = (0, np.zeros((m, 8)), np.zeros(0))
    st = np.empty((m, K.ST_SIZE))
    ist = np.empty((m, K.IST_SIZE), dtype=np.int64)
    max_steps = np.empty(m, dtype=np.int64)
    for i, p in enumerate(probes):
        a = float(amplitudes_rad[i])
        st[i], ist[i] = initial_state(p, a)
        duration = p.integration.max_time_factor * expected_duration_s(p, _LIMIT_CROSSINGS, a)
        max_steps[i] = math.ceil((duration + 10.0 * p.pendulum.small_amplitude_period_s) / dt_s)
    # two crossing rows: the kernel stops once the second is written (row 1 holds the
    # extremes of the period that ends there)
    cross = np.empty((m, 3, K.C_COLS))
    ticks = np.empty((m, 64, 2))
    raw = np.zeros((m, _BLOCK))
    active = np.ones(m, dtype=np.bool_)
    parts = np.array_split(np.arange(m), _groups(m))
    while active.any():
        n_raw = np.where(active, np.minimum(_BLOCK, max_steps - ist[:, K.STEP]), 0)
        offset = np.zeros(m, dtype=np.int64)
        _on_threads(parts, active, offset, n_raw, raw, (st, ist), pars, noise, (cross, ticks))
        ist[:, K.NTICK] = 0  # the ticks are not needed
        active &= (ist[:, K.NCROSS] < 2) & (ist[:, K.STEP] < max_steps)
    out = np.full(m, np.nan)
    done = ist[:, K.NCROSS] >= 2
    ok = done & (cross[:, 1, K.C_TIME] < max_steps * dt)
    out[ok] = cross[ok, 1, K.C_AMAX]
    return out


def _on_threads(parts, active, *args) -> None:
    """:func:`~horolab.engine.ensemble._events_each` for the active clocks of each part
    (index arrays), each part on a thread of its own: the kernel releases the GIL, and
    the parts write disjoint rows; a clock's run does not depend on its part."""
    from .ensemble import _events_each

    masks = []
    for part in parts:
        mine = np.zeros_like(active)
        mine[part] = active[part]
        if mine.any():
            masks.append(mine)
    on_threads(lambda g: _events_each(masks[g], *args), list(range(len(masks))))


def return_map(clock: Clock, amplitude_rad: float, dt_s: float = RETURN_MAP_DT_S) -> float:
    """P(A): the next positive turning point, starting at rest at +A (noiseless)."""
    return float(return_maps([clock], [amplitude_rad], dt_s)[0])


def limit_cycle_amplitudes(
    clocks: Sequence[Clock], guesses_rad: Sequence[float], tol: float = 1e-11
) -> list[float | None]:
    """A* with P(A*) = A* for each clock, by the secant method from its guess; None
    where the search fails (a non-finite or flat step, or an iterate outside
    (threshold, π)).

    Repeats of one (clock, guess) search once (cached, as :func:`limit_cycle_amplitude`).
    """
    out: list[float | None] = [None] * len(clocks)
    todo: dict[tuple[Clock, float, float], list[int]] = {}
    for i, (cl, g) in enumerate(zip(clocks, guesses_rad, strict=True)):
        key = (cl, float(g), float(tol))
        if key in _FOUND:
            out[i] = _FOUND[key]
        else:
            todo.setdefault(key, []).append(i)
    if todo:
        keys = list(todo)
        found = _secant([k[0] for k in keys], np.array([k[1] for k in keys]), tol)
        for key, a in zip(keys, found, strict=True):
            _remember(key, a)
            for i in todo[key]:
                out[i] = a
    return out


def limit_cycle_amplitude(clock: Clock, guess_rad: float, tol: float = 1e-11) -> float | None:
    """A* with P(A*) = A*, by the secant method from ``guess_rad``; None if it fails.

    Cached per (clock, guess): repeats of one configuration (seeds of a sweep point, a
    figure re-run) search once.
    """
    return limit_cycle_amplitudes([clock], [guess_rad], tol)[0]


#: found amplitudes by (clock, guess, tol), at most _CACHE_SIZE (oldest dropped first)
_FOUND: dict[tuple[Clock, float, float], float | None] = {}
_CACHE_SIZE = 1024


def _remember(key: tuple[Clock, float, float], a: float | None) -> None:
    if len(_FOUND) >= _CACHE_SIZE:
        del _FOUND[next(iter(_FOUND))]
    _FOUND[key] = a


def _secant(clocks: list[Clock], guess: np.ndarray, tol: float) -> list[float | None]:
    """The secant search of every clock at once (one kernel call per step for all the
    clocks still searching)."""
    m = len(clocks)
    threshold = np.array([c.escapement.threshold_amplitude_rad() for c in clocks])
    result: list[float | None] = [None] * m
    # start amplitudes a run could not start from (at or below the threshold, beyond π)
    # fail at once
    a0 = guess.copy()
    a1 = guess * (1 + 1e-3)
    live = np.flatnonzero((np.maximum(threshold, 0.0) < a0) & (a1 < math.pi))
    a0, a1 = a0[live], a1[live]
    probes = [clocks[i] for i in live]
    f0 = return_maps(probes, a0) - a0
    f1 = return_maps(probes, a1) - a1
    for _ in range(MAX_ITERATIONS):
        bad = ~(np.isfinite(f0) & np.isfinite(f1)) | (f1 == f0)
        with np.errstate(divide="ignore", invalid="ignore"):
            a2 = a1 - f1 * (a1 - a0) / (f1 - f0)
        bad |= ~((threshold[live] < a2) & (a2 < math.pi))
        keep = ~bad
        live, a0, f0, a1 = live[keep], a1[keep], f1[keep], a2[keep]
        if not len(live):
            break
        f1 = return_maps([clocks[i] for i in live], a1) - a1
        conv = np.abs(f1) < tol * a1
        for i, a in zip(live[conv], a1[conv], strict=True):
            result[int(i)] = float(a)
        keep = ~conv
        live, a0, f0, a1, f1 = live[keep], a0[keep], f0[keep], a1[keep], f1[keep]
        if not len(live):
            break
    return result
