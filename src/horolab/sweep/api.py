"""The sweep itself: plan → executor → journal → table."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import HorolabError
from ..progress import progress_bar
from . import worker as _worker
from .executors import Executor, LocalExecutor, available_cores
from .grid import GridAxis
from .plan import Plan, make_plan
from .store import (
    Journal,
    arrow_table,
    check_outputs,
    columns_of,
    journal_path,
    table_rows,
    write_results,
)


@dataclass(frozen=True)
class SweepResult:
    """The outcome of :func:`sweep`.

    Attributes
    ----------
    columns : the results table as a dict of numpy arrays, one entry per run, in order
        of (point, repeat); see :mod:`horolab.sweep.store` for the columns.
    plan : the sweep's points, grid, seed, periods and repeats.
    path : the Parquet file written, or None.
    computed : runs computed by this call.
    reused : runs taken from the journal of an interrupted sweep.
    metadata : what the sidecar and the Parquet metadata hold.
    """

    columns: dict[str, np.ndarray]
    plan: Plan
    path: Path | None
    computed: int
    reused: int
    metadata: dict[str, Any] = field(repr=False)
    _rows: list[dict[str, Any]] = field(repr=False, default_factory=list)

    @property
    def seed(self) -> int:
        return self.plan.seed

    def __len__(self) -> int:
        return len(self._rows)

    def rows(self) -> list[dict[str, Any]]:
        """The table as a list of row dicts."""
        return [dict(r) for r in self._rows]

    def to_table(self):
        """The table as a ``pyarrow.Table`` (what ``out`` holds)."""
        return arrow_table(self._rows, self.metadata)


#: Most points in one task: a chunk of the lane kernel (spread over the threads, two
#: chunks of 32 lanes on two cores).
MAX_BATCH = 64


def make_batches(points: list, workers: int, batch: int | None = None) -> list[list]:
    """Split the runs into tasks of consecutive points: one per worker (every worker
    busy, ensembles as wide as the sweep allows), at most ``MAX_BATCH`` each (so that a
    batch in flight, lost if the sweep is interrupted, holds few runs). Neighbouring
    points share their configuration but for the grid values, so a batch is usually
    one ensemble."""
    if not points:
        return []
    size = max(1, min(MAX_BATCH, -(-len(points) // max(1, workers))))
    if batch is not None:
        size = batch
    return [points[i : i + size] for i in range(0, len(points), size)]


def _parallelism(executor: Executor) -> int:
    workers = getattr(executor, "workers", None)
    if isinstance(workers, int) and workers > 0:
        return workers
    return available_cores()


def sweep(
    base_config: dict[str, Any],
    grid: Iterable[str | GridAxis] | Mapping[str, Sequence[Any]] | None,
    periods: int,
    seed: int | None,
    repeats: int = 1,
    executor: Executor | None = None,
    out: str | Path | None = None,
    *,
    force: bool = False,
    progress: bool | None = None,
    command: str | None = None,
    batch: int | None = None,
) -> SweepResult:
    """Simulate every point of a parameter grid.

    Parameters
    ----------
    base_config : configuration the grid is applied to (as from
        :func:`~horolab.config.resolve_config`).
    grid : ``--grid`` strings (``"escapement.torque_Nm=0.0005:0.01:40"``,
        ``"pendulum.quality_factor=1000,4000"``), :class:`GridAxis` objects, or a
        ``{key: values}`` mapping; several axes form their Cartesian product.
    periods : periods recorded per run.
    seed : root seed in [0, 2**63); None draws one (recorded). Run (point i, repeat r)
        uses ``SeedSequence(seed, spawn_key=(i, r))`` whatever the executor.
    repeats : runs (seeds) per grid point.
    executor : an object with ``map(fn, items)`` (default: :class:`LocalExecutor`
        on every core); not closed here.
    out : Parquet file to write. A journal ``out + ".journal"`` records each finished
        run; calling again with the same arguments resumes and computes only the runs
        that are missing. Runs go to the executor in batches (:func:`make_batches`),
        each batch one ensemble where its points allow.
    force : overwrite ``out`` and discard a journal of another sweep.
    progress : show a progress bar (None: on a terminal).
    command : the command line, recorded in the metadata.
    batch : most runs per task (default: :func:`make_batches` decides). Results do not
        depend on it.

    Returns
    -------
    SweepResult

    Notes
    -----
    The grid is validated and every point built before any work starts: a bad grid
    raises :class:`~horolab.errors.HorolabError` with one line.
    """
    _check_batch(batch)
    plan = make_plan(base_config, grid, periods, seed, repeats)
    return run_plan(
        plan, executor, out, force=force, progress=progress, command=command, batch=batch
    )


def _check_batch(batch: int | None) -> None:
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise HorolabError(f"batch = {batch!r} must be an integer >= 1")


def run_plan(
    plan: Plan,
    executor: Executor | None = None,
    out: str | Path | None = None,
    *,
    force: bool = False,
    progress: bool | None = None,
    command: str | None = None,
    batch: int | None = None,
) -> SweepResult:
    """Run the points of a plan made by :func:`~horolab.sweep.plan.make_plan`: what
    :func:`sweep` does once it has made its plan (a caller that has made one already,
    to check a grid before starting workers, does not make it twice).

    Parameters
    ----------
    plan : the points, their configurations and seeds.
    executor, out, force, progress, command, batch : as for :func:`sweep`.

    Returns
    -------
    SweepResult
    """
    _check_batch(batch)
    path = check_outputs(out, force) if out is not None else None
    journal = Journal(journal_path(path)) if path is not None else None
    done: dict[tuple[int, int], dict[str, Any]] = {}
    if journal is not None:
        plan, done = journal.open(plan, force)
    reused = len(done)
    todo = [p for p in plan.points if (p.index, p.repeat) not in done]
    own = executor is None
    computed = 0
    try:
        if todo:
            if executor is None:
                executor = LocalExecutor(min(available_cores(), len(todo)))
            total = len(plan.points)
            with progress_bar(total, "sweep", " points", enabled=progress, initial=reused) as bar:
                bar.unit_scale = False  # whole points: "3/80", not "3.00/80.0"
                bar.refresh()
                batches = make_batches(todo, _parallelism(executor), batch)
                for rows in executor.map(_worker.run_points, batches):
                    for row in rows:
                        key = (int(row["point"]), int(row["repeat"]))
                        if key in done:  # an executor that retried a task
                            continue
                        done[key] = row
                        computed += 1
                        if journal is not None:
                            journal.append(row)
                        bar.update(1)
    finally:
        if own and executor is not None:
            executor.close()  # type: ignore[union-attr]
        if journal is not None:
            journal.close()
    missing = [(p.index, p.repeat) for p in plan.points if (p.index, p.repeat) not in done]
    if missing:
        raise HorolabError(f"the executor returned no result for {len(missing)} runs")
    rows = table_rows(plan, done)
    meta = {"command": command, **plan.describe(), "columns": list(rows[0]) if rows else []}
    if path is not None:
        write_results(path, arrow_table(rows, meta), meta, force)
        journal.remove()  # type: ignore[union-attr]
    return SweepResult(columns_of(rows), plan, path, computed, reused, meta, rows)
