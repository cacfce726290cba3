"""Sweeps: 1 vs 2 local workers, Dask against local processes, and the Fig. 5 sweep.

Every executor runs the same :func:`horolab.sweep.run_points`. Workers are started and
their compiled kernels loaded (``warm_up``) before timing; that start-up is reported
apart. Timed sweeps alternate between the executors compared and each time is the
best of ``REPEATS`` runs, so that load from other processes on the machine hurts the
comparison as little as it can (the load average is recorded in the notes).

The Fig. 5 sweep (2 Q × 40 torques × 2,000 periods at 20 µs) is run in full.

The 1-worker baseline runs in-process with numba held to one thread (a sweep's
batches are parallel ensembles, which would otherwise use every core).
"""

from __future__ import annotations

import os
import time

from horolab import load_preset
from horolab.sweep import DaskExecutor, LocalExecutor, available_cores, sweep
from horolab.sweep.worker import warm_up

#: 64 points in region 2 of Fig. 5 (the clock runs), Q = 4000, at the paper's 20 µs step;
#: 200 periods each, so that a run lasts seconds and not the set-up and scheduling alone
SCALING_GRID = ["escapement.torque_Nm=0.002:0.006:64"]
SCALING_PERIODS = 200
REPEATS = 5
FIG5_GRID = ["pendulum.quality_factor=1000,4000", "escapement.torque_Nm=0.0005:0.01:40"]
FIG5_PERIODS = 2000


class OneThread(LocalExecutor):
    """In-process, one worker, numba held to one thread: the 1-core baseline."""

    def __init__(self) -> None:
        super().__init__(1)

    def map(self, fn, items):
        import numba

        before = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            yield from super().map(fn, items)
        finally:
            numba.set_num_threads(before)


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _run(cfg, grid, periods, executor):
    return _timed(lambda: sweep(cfg, grid, periods, seed=1, executor=executor))


def _best(cfg, grid, periods, executors):
    """Best-of-REPEATS wall time per executor, the runs alternating; and one result each."""
    times: list[list[float]] = [[] for _ in executors]
    results = [None] * len(executors)
    for _ in range(REPEATS):
        for j, ex in enumerate(executors):
            t, results[j] = _run(cfg, grid, periods, ex)
            times[j].append(t)
    return [min(t) for t in times], results


def _steps(result, periods=None) -> float:
    """Integration steps of a sweep's recorded + transient periods (at each run's period)."""
    c = result.columns
    recorded = c["periods"] if periods is None else periods
    crossings = recorded + c["transient_periods"] + 1
    return float((crossings * c["mean_period_s"] / c["dt_s"]).sum())


def _load() -> str:
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except OSError:  # pragma: no cover
        return "n/a"


def run() -> list[dict]:
    cfg = load_preset("fig5")
    cores = available_cores()
    load_start = _load()
    sections = []

    # --- JIT / start-up, apart -------------------------------------------------------
    t_jit, _ = _timed(warm_up)
    serial = OneThread()
    pool = LocalExecutor(2)
    t_pool_start, _ = _timed(pool.warm_up)

    # --- 1 vs 2 workers --------------------------------------------------------------
    (t1, t2), (r1, r2) = _best(cfg, SCALING_GRID, SCALING_PERIODS, [serial, pool])
    assert r1.to_table().equals(r2.to_table()), "1 and 2 workers differ"
    steps = _steps(r1)
    n = len(r1)
    rows = [
        {
            "executor": "in-process, 1 worker, 1 thread (baseline)",
            "points": n,
            "wall s": t1,
            "ns/step": t1 / steps * 1e9,
            "speed-up": 1.0,
        },
        {
            "executor": "local processes, 2 workers",
            "points": n,
            "wall s": t2,
            "ns/step": t2 / steps * 1e9,
            "speed-up": t1 / t2,
        },
    ]
    sections.append(
        {
            "title": "1 vs 2 workers (target: 2 workers ≥ 1.8× faster)",
            "rows": rows,
            "notes": (
                f"fig5 preset (Q = 4000, white noise 0.1 Ncm, Δt = 20 µs), grid "
                f"`{SCALING_GRID[0]}`, {SCALING_PERIODS} periods + 20 transient per point, "
                f"≈ {steps:.3g} steps in all; ns/step is wall time over all steps. Best of "
                f"{REPEATS} alternating runs each; identical tables from both (checked). "
                f"{cores} cores available. Start-up, not in the times: first in-process run "
                f"(numba compile or cache load) {t_jit:.2f} s; starting 2 spawned workers and "
                f"loading their kernels {t_pool_start:.2f} s."
            ),
        }
    )

    # --- Dask against local processes ------------------------------------------------
    from distributed import LocalCluster

    with (
        LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        DaskExecutor(cluster.scheduler_address) as dask,
    ):
        t_dask_start, _ = _timed(dask.warm_up)
        (tl, td), (_, rd) = _best(cfg, SCALING_GRID, SCALING_PERIODS, [pool, dask])
    assert rd.to_table().equals(r1.to_table()), "Dask and local differ"
    sections.append(
        {
            "title": "Dask against local processes (target: within 10 %)",
            "rows": [
                {
                    "executor": "local processes, 2 workers (baseline)",
                    "points": n,
                    "wall s": tl,
                    "ratio": 1.0,
                },
                {
                    "executor": "Dask LocalCluster, 2 worker processes × 1 thread",
                    "points": n,
                    "wall s": td,
                    "ratio": td / tl,
                },
            ],
            "notes": (
                f"Same sweep as above, same `run_points`; best of {REPEATS} alternating runs "
                "each; identical tables (checked). Connecting and loading the kernels on the "
                f"Dask workers: {t_dask_start:.2f} s, not in the times."
            ),
        }
    )

    # --- Fig. 5 sweep, end to end ----------------------------------------------------
    t_f, r_f = _run(cfg, FIG5_GRID, FIG5_PERIODS, pool)
    pool.close()
    stopped = int((~r_f.columns["counts_time"].astype(bool)).sum())
    steps_f = _steps(r_f)
    fig_rows = [
        {
            "run": f"2 Q × 40 torques × {FIG5_PERIODS} periods",
            "points": len(r_f),
            "steps": steps_f,
            "wall s": t_f,
            "ns/step": t_f / steps_f * 1e9,
        },
    ]
    verdict = "meets" if t_f < 120 else "misses"
    sections.append(
        {
            "title": "Fig. 5 sweep end to end, 2 local workers (target: < 2 min)",
            "rows": fig_rows,
            "notes": (
                f"Grid `{FIG5_GRID[0]}` × `{FIG5_GRID[1]}` on the fig5 preset (Δt = 20 µs, "
                f"20 transient periods), 2 warm local workers, each running its batches of "
                f"points as lane-kernel ensembles; measured in full: {t_f:.0f} s = "
                f"{t_f / 60:.1f} min ({verdict} the 2-minute target). {stopped} of the 80 "
                "clocks do not count time (region 1). Load average (1 min): "
                f"{load_start} at the start, {_load()} at the end of this benchmark — other "
                "work on the machine slows it."
            ),
        }
    )
    return sections
