"""The one function every executor runs: a batch of sweep points → their rows.

:func:`run_points` is the only place where a sweep calls the simulator. Points of a
batch that ask for the same number of periods run as one ensemble
(:func:`horolab.simulate.simulate_ensemble`, which groups them into kernel calls); each
row is exactly what :func:`run_point` — a single :func:`horolab.simulate` — gives for
that point (a clock's result does not depend on the clocks it ran with). Both are pure,
module-level functions (picklable by reference), used unchanged in-process, in a
process pool and on Dask workers.
"""

from __future__ import annotations

from typing import Any

from ..config import clock_from_config
from ..simulate import simulate, simulate_ensemble
from .plan import Point


def _row(point: Point, result) -> dict[str, Any]:
    return {
        "point": point.index,
        "repeat": point.repeat,
        "seed_entropy": int(result.seed["entropy"]),
        "seed_spawn_key": [int(k) for k in result.seed["spawn_key"]],
        "summary": dict(result.summary),
    }


def run_points(points: list[Point]) -> list[dict[str, Any]]:
    """Simulate a batch of sweep points; one row per point, in the batch's order.

    Points that ask for the same number of periods run as one ensemble
    (:func:`horolab.simulate_ensemble` groups them into kernel calls).

    Parameters
    ----------
    points : list of Point
        The batch.

    Returns
    -------
    list of dict
        One row per point, as :func:`run_point` returns it.
    """
    clocks = [clock_from_config(p.config) for p in points]
    groups: dict[int, list[int]] = {}
    for i, p in enumerate(points):
        groups.setdefault(p.periods, []).append(i)
    rows: list[dict[str, Any] | None] = [None] * len(points)
    for idx in groups.values():
        results = simulate_ensemble(
            [clocks[i] for i in idx],
            periods=points[idx[0]].periods,
            seeds=[points[i].seed_sequence() for i in idx],
            progress=False,
        )
        for i, result in zip(idx, results, strict=True):
            rows[i] = _row(points[i], result)
    return rows  # type: ignore[return-value]


def run_point(point: Point) -> dict[str, Any]:
    """Simulate one sweep point.

    Parameters
    ----------
    point : Point
        The point: its configuration, periods and seed.

    Returns
    -------
    dict with ``point``, ``repeat``, ``seed_entropy``, ``seed_spawn_key`` (list of int)
    and ``summary`` (the :func:`horolab.simulate` summary, SI units).
    """
    clock = clock_from_config(point.config)
    result = simulate(clock, periods=point.periods, seed=point.seed_sequence(), progress=False)
    return _row(point, result)


def warm_up(delay_s: float = 0.0) -> int:
    """Import horolab and load the compiled kernels in this process (a tiny run).

    Returns the process id. ``delay_s`` keeps the worker busy a little so that, when
    one warm-up task is sent per worker, each worker gets one.
    """
    import os
    import time

    from ..config import load_preset

    cfg = load_preset("fig5")
    cfg["integration"] = dict(cfg["integration"], dt_s=2e-4, transient_periods=1)
    simulate(clock_from_config(cfg), periods=2, seed=0, progress=False)
    if delay_s:
        time.sleep(delay_s)
    return os.getpid()
