"""Parameter grids: ``--grid KEY=start:stop:count`` or ``--grid KEY=v1,v2,...``.

A grid is a sequence of :class:`GridAxis`; several axes form their Cartesian product,
the first axis varying slowest (like :func:`itertools.product`). ``KEY`` is any
configuration key, ``section.key`` as for ``--set``.

* ``start:stop:count`` — ``count`` evenly spaced numbers, both ends included
  (``numpy.linspace``; the last value is ``stop`` exactly). ``count = 1`` needs
  ``start == stop``. If ``start`` and ``stop`` are integers and every value is whole,
  the values are integers (for integer keys such as ``integration.transient_periods``).
* ``v1,v2,...`` — the values in that order, each read like a ``--set`` value (TOML
  numbers, booleans, quoted strings; a bare word is a string, e.g.
  ``escapement.kind=grasshopper,chronometer``).

Parsing checks the syntax only; :func:`validate_axis` checks the values against a base
configuration (the key exists, each value builds a valid clock). The planner
(:func:`horolab.sweep.plan.make_plan`) then builds every point of the product, so any
bad grid fails before work starts, with one line.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import SECTIONS, DottedKey, apply_set, clock_from_config, parse_value
from ..errors import HorolabError

#: At most this many points in one sweep (a typo in a count should not eat the memory).
MAX_POINTS = 100_000

_SET_PREFIX = re.compile(r"""^--set (?:'[^']*'|"[^"]*"): """)


@dataclass(frozen=True)
class GridAxis(DottedKey):
    """One grid dimension: a configuration key and the values it takes.

    Attributes
    ----------
    key : ``section.key`` (e.g. ``escapement.torque_Nm``).
    values : the values, in order (Python ``float``, ``int``, ``bool`` or ``str``).
    spec : the text it was parsed from (for messages), or ``""``.
    """

    key: str
    values: tuple[Any, ...]
    spec: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or "." not in self.key:
            raise HorolabError(f"grid key {self.key!r}: expected section.key")
        if len(self.values) == 0:
            raise HorolabError(f"--grid {self.label}: no values")

    @property
    def label(self) -> str:
        return repr(self.spec) if self.spec else self.key

    def assignment(self, value: Any) -> str:
        """The ``section.key=value`` text that :func:`~horolab.config.apply_set` reads.

        Parameters
        ----------
        value : bool, int, float or str
            One of the axis's values.
        """
        return f"{self.key}={value_text(value)}"


def value_text(value: Any) -> str:
    """``value`` as ``--set`` text that :func:`~horolab.config.parse_value` reads back exactly."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, np.integer)):
        text = str(int(value))
    elif isinstance(value, (float, np.floating)):
        text = repr(float(value))
    elif isinstance(value, str):
        text = json.dumps(value)
    else:
        raise HorolabError(f"grid value {value!r} must be a number, a boolean or a string")
    back = parse_value(text)
    same = back == value and type(back) is type(_plain(value))
    if isinstance(value, float) and math.isnan(value):
        same = isinstance(back, float) and math.isnan(back)
    if not same:  # pragma: no cover - a guard on the text round trip
        raise HorolabError(f"grid value {value!r} cannot be written as a --set value")
    return text


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return v


def _number(text: str, what: str, spec: str) -> int | float:
    v = parse_value(text)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise HorolabError(f"--grid {spec!r}: {what} {text.strip()!r} is not a number")
    if not math.isfinite(v):
        raise HorolabError(f"--grid {spec!r}: {what} {text.strip()!r} must be finite")
    return v


def parse_grid(spec: str) -> GridAxis:
    """Parse one ``--grid`` option (syntax only; see :func:`validate_axis`).

    Parameters
    ----------
    spec : str
        ``KEY=start:stop:count`` (``count`` values evenly spaced, both ends included)
        or ``KEY=v1,v2,...``, with ``KEY`` as ``section.key``.

    Returns
    -------
    GridAxis

    Examples
    --------

    >>> parse_grid("escapement.torque_Nm=0.001:0.003:3").values
    (0.001, 0.002, 0.003)
    >>> parse_grid("pendulum.quality_factor=1000,4000").values
    (1000, 4000)
    """
    if not isinstance(spec, str) or "=" not in spec:
        raise HorolabError(f"--grid {spec!r}: expected KEY=start:stop:count or KEY=v1,v2,...")
    key, text = (s.strip() for s in spec.split("=", 1))
    if key.count(".") != 1 or not all(key.split(".")):
        raise HorolabError(f"--grid {spec!r}: the key must be section.key (e.g. pendulum.mass_kg)")
    section = key.split(".", 1)[0]
    if section not in SECTIONS:
        raise HorolabError(
            f"--grid {spec!r}: unknown section {section!r}; allowed: {', '.join(SECTIONS)}"
        )
    if not text:
        raise HorolabError(f"--grid {spec!r}: no values after '='")
    if ":" in text:
        values = _parse_range(text, spec)
    else:
        items = [s.strip() for s in text.split(",")]
        if any(not s for s in items):
            raise HorolabError(f"--grid {spec!r}: empty value in the comma list")
        values = tuple(parse_value(s) for s in items)
        for v in values:
            if not isinstance(v, (bool, int, float, str)):
                raise HorolabError(
                    f"--grid {spec!r}: value {v!r} must be a number, a boolean or a string"
                )
    return GridAxis(key, values, spec)


def _parse_range(text: str, spec: str) -> tuple[Any, ...]:
    parts = text.split(":")
    if len(parts) != 3 or not all(p.strip() for p in parts):
        raise HorolabError(f"--grid {spec!r}: a range is start:stop:count (e.g. 0.001:0.01:10)")
    start = _number(parts[0], "start", spec)
    stop = _number(parts[1], "stop", spec)
    count = parse_value(parts[2])
    if isinstance(count, bool) or not isinstance(count, int):
        raise HorolabError(f"--grid {spec!r}: count {parts[2].strip()!r} must be a whole number")
    if count < 1:
        raise HorolabError(f"--grid {spec!r}: count {count} gives an empty range; need >= 1")
    if count > MAX_POINTS:
        raise HorolabError(f"--grid {spec!r}: count {count} is more than {MAX_POINTS} points")
    if count == 1 and start != stop:
        raise HorolabError(
            f"--grid {spec!r}: count 1 cannot include both ends {start} and {stop}; "
            "use count >= 2, or start = stop"
        )
    vals = np.linspace(float(start), float(stop), count)
    vals[-1] = float(stop)
    if isinstance(start, int) and isinstance(stop, int) and np.all(vals == np.round(vals)):
        return tuple(int(round(v)) for v in vals)
    return tuple(float(v) for v in vals)


def as_axes(grid: Iterable[str | GridAxis] | Mapping[str, Sequence[Any]] | None) -> list[GridAxis]:
    """Axes from ``--grid`` strings, :class:`GridAxis` objects, or a ``{key: values}`` mapping."""
    if grid is None:
        return []
    if isinstance(grid, str):
        grid = [grid]
    if isinstance(grid, Mapping):
        axes = []
        for key, values in grid.items():
            if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                values = [values]
            axes.append(GridAxis(str(key), tuple(_plain(v) for v in values)))
    else:
        axes = [g if isinstance(g, GridAxis) else parse_grid(g) for g in grid]
    seen: set[str] = set()
    for axis in axes:
        if axis.key in seen:
            raise HorolabError(f"--grid {axis.label}: the key {axis.key} is already in the grid")
        seen.add(axis.key)
    size = 1
    for axis in axes:
        size *= len(axis.values)
    if size > MAX_POINTS:
        raise HorolabError(f"the grid has {size} points; at most {MAX_POINTS} are allowed")
    return axes


def grid_error(axis: GridAxis, value: Any, exc: Exception) -> HorolabError:
    """A one-line error for ``axis = value``, without ``apply_set``'s ``--set`` prefix."""
    msg = _SET_PREFIX.sub("", str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
    return HorolabError(f"--grid {axis.label}: {axis.key}={value_text_safe(value)}: {msg}")


def value_text_safe(value: Any) -> str:
    try:
        return value_text(value)
    except HorolabError:
        return repr(value)


def validate_axis(base_config: dict[str, Any], axis: GridAxis) -> None:
    """Apply every value of ``axis`` alone to ``base_config`` and build the clock.

    Raises :class:`HorolabError` (one line) for an unknown key, a value of the wrong
    type (e.g. a word for a number) or out of range.
    """
    for value in axis.values:
        try:
            cfg = apply_set(base_config, axis.assignment(value))
            clock_from_config(cfg)
        except (HorolabError, TypeError, ValueError) as exc:
            raise grid_error(axis, value, exc) from None
