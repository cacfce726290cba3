"""The plan of a sweep: every point of the grid, its full configuration and its seed.

Points are numbered ``0 .. n_points - 1`` over the Cartesian product of the grid axes,
the first axis varying slowest. Each point runs ``repeats`` times with different seeds.

Seeds
-----
The run ``(point i, repeat r)`` uses ``SeedSequence(seed, spawn_key=(i, r))``, which is
exactly ``SeedSequence(seed).spawn(n_points)[i].spawn(repeats)[r]``. It depends only on
``seed``, ``i`` and ``r`` — not on the number of workers, the order in which runs finish,
the size of the grid or the number of repeats (so adding repeats keeps the earlier ones).
Which configuration point ``i`` is depends on the grid, of course.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._version import __version__
from ..config import apply_set, clock_from_config, clock_to_config
from ..errors import HorolabError
from ..seeds import check_seed, fresh_seed
from ..simulate import MAX_STEPS, check_run_size, expected_steps
from ..validate import size_within
from .grid import GridAxis, as_axes, grid_error, validate_axis


@dataclass(frozen=True)
class Point:
    """One run of a sweep: a grid point and one of its repeats.

    Attributes
    ----------
    index : the grid point's number.
    repeat : which repeat of the point (0 .. repeats - 1).
    values : the grid values of the point, ``(key, value)`` per axis, as the point's
        configuration holds them (e.g. an integer given for a float key is a float).
    config : the point's full configuration (every key, as
        :func:`~horolab.config.clock_to_config` writes it).
    periods : periods to record.
    seed_entropy, seed_spawn_key : the point's ``SeedSequence``.
    """

    index: int
    repeat: int
    values: tuple[tuple[str, Any], ...]
    config: dict[str, Any] = field(compare=False, hash=False)
    periods: int
    seed_entropy: int
    seed_spawn_key: tuple[int, ...]

    def seed_sequence(self) -> np.random.SeedSequence:
        """The ``SeedSequence`` of this run."""
        return np.random.SeedSequence(self.seed_entropy, spawn_key=self.seed_spawn_key)


@dataclass(frozen=True)
class Plan:
    """Every run of a sweep, in order of (point, repeat).

    Attributes
    ----------
    base_config : the configuration the grid is applied to.
    axes : the grid.
    periods, repeats, seed : as given (``seed`` drawn fresh if none was given).
    seed_given : whether the seed was given (a resumed sweep may adopt the journal's).
    points : the runs, ``n_points * repeats`` of them.
    """

    base_config: dict[str, Any] = field(compare=False)
    axes: tuple[GridAxis, ...]
    periods: int
    repeats: int
    seed: int
    seed_given: bool
    points: tuple[Point, ...] = field(repr=False)

    @property
    def n_points(self) -> int:
        return len(self.points) // self.repeats

    @property
    def keys(self) -> list[str]:
        return [a.key for a in self.axes]

    def with_seed(self, seed: int) -> Plan:
        """The same plan with another seed.

        Parameters
        ----------
        seed : int
            The new root seed.
        """
        points = tuple(
            Point(p.index, p.repeat, p.values, p.config, p.periods, int(seed), p.seed_spawn_key)
            for p in self.points
        )
        return Plan(
            self.base_config, self.axes, self.periods, self.repeats, int(seed), True, points
        )

    def identity(self) -> str:
        """SHA-256 of everything that decides the results except the seed.

        The horolab version, periods, repeats, the grid and every point's full
        configuration: two plans with equal identity and seed compute equal tables.
        """
        doc = {
            "horolab_version": __version__,
            "periods": self.periods,
            "repeats": self.repeats,
            "grid": [[a.key, list(a.values)] for a in self.axes],
            "points": [p.config for p in self.points if p.repeat == 0],
        }
        text = json.dumps(doc, sort_keys=True, allow_nan=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description (for the journal header and the sidecar)."""
        return {
            "horolab_version": __version__,
            "base_config": self.base_config,
            "grid": {a.key: list(a.values) for a in self.axes},
            "periods": self.periods,
            "repeats": self.repeats,
            "seed": self.seed,
            "n_points": self.n_points,
            "n_runs": len(self.points),
            "seeds": "SeedSequence(seed, spawn_key=(point, repeat))",
            "identity_sha256": self.identity(),
        }


def _lookup(config: dict[str, Any], key: str) -> Any:
    section, name = key.split(".", 1)
    return config.get(section, {}).get(name, _MISSING)


_MISSING = object()


#: Most runs (points × repeats) one sweep may hold.
MAX_RUNS = 1_000_000


def make_plan(
    base_config: dict[str, Any],
    grid: Iterable[str | GridAxis] | Mapping[str, Sequence[Any]] | None,
    periods: int,
    seed: int | None,
    repeats: int = 1,
) -> Plan:
    """Build and validate every point of the sweep (no simulation).

    Each axis is first validated alone on ``base_config`` (unknown keys and bad
    values name the ``--grid`` option), then every point of the product is built, so
    a combination that is not a clock fails here too. The grid values are applied in
    axis order after ``base_config``, like ``--set`` options.

    Parameters
    ----------
    base_config : dict
        The configuration the grid is applied to.
    grid : iterable of str or GridAxis, or mapping of key to values, or None
        The axes, as for :func:`~horolab.sweep.sweep`; None: the base point alone.
    periods : int
        Periods recorded per run (at least 2).
    seed : int or None
        Root seed; None draws one (recorded).
    repeats : int
        Runs per point (at least 1).

    Returns
    -------
    Plan
    """
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 2:
        raise HorolabError(f"periods = {periods!r} must be an integer >= 2")
    if isinstance(repeats, bool) or not isinstance(repeats, (int, np.integer)) or repeats < 1:
        raise HorolabError(f"repeats = {repeats!r} must be an integer >= 1")
    given = check_seed("seed", seed)
    root = fresh_seed() if given is None else given
    clock_from_config(base_config)
    base = copy.deepcopy(base_config)
    axes = as_axes(grid)
    for axis in axes:
        validate_axis(base, axis)
    n_points = math.prod(len(a.values) for a in axes)
    size_within(
        f"{n_points} grid points × repeats = {repeats}",
        n_points * int(repeats),
        MAX_RUNS,
        "runs",
        "ask for fewer points or repeats",
    )
    points: list[Point] = []
    clocks = []
    combos = itertools.product(*(a.values for a in axes))
    for index, combo in enumerate(combos):
        cfg = base
        for axis, value in zip(axes, combo, strict=True):
            try:
                cfg = apply_set(cfg, axis.assignment(value))
            except HorolabError as exc:
                raise grid_error(axis, value, exc) from None
        try:
            clock = clock_from_config(cfg)
            full = clock_to_config(clock)
        except (HorolabError, TypeError, ValueError) as exc:
            where = ", ".join(f"{a.key}={v!r}" for a, v in zip(axes, combo, strict=True))
            raise HorolabError(f"grid point {index} ({where}): {exc}") from None
        values = []
        for axis, value in zip(axes, combo, strict=True):
            got = _lookup(full, axis.key)
            if got is _MISSING or got != value:
                later = [a.key for a in axes[axes.index(axis) + 1 :] if a.section == axis.section]
                raise HorolabError(
                    f"--grid {axis.label}: {axis.key} is dropped by the later --grid "
                    f"{', '.join(later) or '(another key)'}; give the kind first"
                )
            values.append((axis.key, got))
        clocks.append(clock)
        for r in range(int(repeats)):
            points.append(Point(index, r, tuple(values), full, int(periods), root, (index, r)))
    # the whole sweep's steps against one run's limit (memory is per run, in the workers)
    steps = sum(expected_steps(c, int(periods)) for c in clocks) * int(repeats)
    size_within(
        f"periods = {periods} over {len(points)} runs",
        steps,
        MAX_STEPS,
        "integration steps",
        "ask for fewer periods, points or repeats",
    )
    if clocks:  # the memory of the longest run
        check_run_size(max(clocks, key=lambda c: c.integration.transient_periods), int(periods))
    seed_given = given is not None
    return Plan(base, tuple(axes), int(periods), int(repeats), root, seed_given, tuple(points))
