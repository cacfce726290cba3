"""One family of checks for user-given values: ``check(name, value, ...)`` → the value.

Each function takes the name the user knows the value by (``"--periods"``,
``"noise.particles"``) and the value, returns it converted (a float, an int), and
otherwise raises :class:`~horolab.errors.HorolabError` with one line naming the
value and what is allowed. Every layer uses them: the model's dataclasses, the
analysis functions, the gas, the audio synthesiser and the command line.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any

from .errors import HorolabError

__all__ = [
    "choice",
    "count",
    "fraction",
    "in_range",
    "integer",
    "non_negative",
    "number",
    "positive",
    "size_within",
]


def number(name: str, value: Any) -> float:
    """``value`` as a finite float (bools and strings are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise HorolabError(f"{name} = {value!r} must be a number")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the range of a float
        raise HorolabError(f"{name} = {value!r} must be a finite number") from None
    if not math.isfinite(v):
        raise HorolabError(f"{name} = {value!r} must be finite")
    return v


def positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0."""
    v = number(name, value)
    if not v > 0:
        raise HorolabError(f"{name} = {value!r} must be > 0")
    return v


def non_negative(name: str, value: Any) -> float:
    """``value`` as a finite float >= 0."""
    v = number(name, value)
    if v < 0:
        raise HorolabError(f"{name} = {value!r} must be >= 0")
    return v


def in_range(
    name: str,
    value: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a finite float in [lo, hi] (either end open, or absent)."""
    v = number(name, value)
    below = lo is not None and (v <= lo if lo_open else v < lo)
    above = hi is not None and (v >= hi if hi_open else v > hi)
    if below or above:
        left = "" if lo is None else ("(" if lo_open else "[") + f"{lo:g}"
        right = "" if hi is None else f"{hi:g}" + (")" if hi_open else "]")
        if lo is None:
            allowed = f"{'<' if hi_open else '<='} {hi:g}"
        elif hi is None:
            allowed = f"{'>' if lo_open else '>='} {lo:g}"
        else:
            allowed = f"in {left}, {right}"
        raise HorolabError(f"{name} = {value!r} must be {allowed}{' ' + unit if unit else ''}")
    return v


def fraction(name: str, value: Any) -> float:
    """``value`` as a float in [0, 1]."""
    return in_range(name, value, 0.0, 1.0)


def integer(name: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int in [lo, hi]; a float is accepted only when it is whole
    (TOML and JSON write 3.0 for 3), 10.5 is refused."""
    if isinstance(value, bool):
        raise HorolabError(f"{name} = {value!r} must be an integer")
    if isinstance(value, numbers.Integral):
        v = int(value)
    elif isinstance(value, numbers.Real) and math.isfinite(float(value)):
        if not float(value).is_integer():
            raise HorolabError(f"{name} = {value!r} must be a whole number")
        v = int(value)
    else:
        raise HorolabError(f"{name} = {value!r} must be an integer")
    if lo is not None and v < lo:
        raise HorolabError(f"{name} = {value!r} must be >= {lo}")
    if hi is not None and v > hi:
        raise HorolabError(f"{name} = {value!r} must be <= {hi}")
    return v


def count(name: str, value: Any, lo: int = 1, hi: int | None = None) -> int:
    """A number of things: an integer >= ``lo`` (default 1), at most ``hi``."""
    return integer(name, value, lo, hi)


def choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    """``value`` if it is one of ``allowed``."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise HorolabError(f"{name} = {value!r} is not one of: {', '.join(allowed)}")
    return value


def size_within(what: str, size: float, limit: float, unit: str, hint: str = "") -> None:
    """Refuse a job whose estimated ``size`` exceeds ``limit`` (both in ``unit``), before
    it starts: ``what`` names the value that set the size."""
    if not size <= limit:
        raise HorolabError(
            f"{what} needs about {size:.3g} {unit}, more than the {limit:.3g} {unit} allowed"
            + (f"; {hint}" if hint else "")
        )
