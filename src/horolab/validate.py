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
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from .errors import HorolabError

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "PERIOD_RANGE_S",
    "choice",
    "count",
    "fraction",
    "in_range",
    "integer",
    "non_negative",
    "number",
    "optional",
    "period_series",
    "positive",
    "finite_series",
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


def integer(
    name: str,
    value: Any,
    lo: int | None = None,
    hi: int | None = None,
    *,
    whole_floats: bool = True,
) -> int:
    """``value`` as an int in [lo, hi]; a float is accepted only when it is whole
    (TOML and JSON write 3.0 for 3), 10.5 is refused, and with ``whole_floats=False``
    (a seed, a count the configuration writes as an integer) no float is."""
    if isinstance(value, bool):
        raise HorolabError(f"{name} = {value!r} must be an integer")
    if isinstance(value, numbers.Integral):
        v = int(value)
    elif whole_floats and isinstance(value, numbers.Real) and math.isfinite(float(value)):
        if not float(value).is_integer():
            raise HorolabError(f"{name} = {value!r} must be an integer (a whole number)")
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


def optional(check: Callable[..., Any], name: str, value: Any, *args: Any) -> Any:
    """``check(name, value, *args)``, with ``None`` passed through unchecked."""
    return None if value is None else check(name, value, *args)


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


def finite_series(name: str, values: Any, min_count: int = 2) -> np.ndarray:
    """``values`` as a finite float64 1-D array with at least ``min_count`` entries."""
    import numpy as np  # here: the model and the command line are checked without numpy

    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise HorolabError(f"{name}: values must be numbers") from None
    if a.ndim != 1:
        raise HorolabError(f"{name}: expected a 1-D series, got an array of shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise HorolabError(
            f"{name}: {int(bad.sum())} value(s) are NaN or infinite (first at index {first}); "
            "every value must be a finite number"
        )
    if a.size < min_count:
        raise HorolabError(f"{name}: needs at least {min_count} values; got {a.size}")
    return a


#: Periods the analysis accepts, s: a nanosecond to about 30 years. Beyond them squares
#: and sums of the statistics leave the range of a float (1e-300 s, 1e200 s).
PERIOD_RANGE_S = (1e-9, 1e9)


def period_series(name: str, values: Any, min_count: int = 2) -> np.ndarray:
    """Periods as a finite, strictly positive float64 array (seconds), each inside
    :data:`PERIOD_RANGE_S`, at least ``min_count`` of them."""
    import numpy as np

    a = finite_series(name, values, min_count=min_count)
    bad = a <= 0
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise HorolabError(
            f"{name}: {int(bad.sum())} period(s) are zero or negative (first at index {first}, "
            f"value {float(a[first])!r}); periods must be > 0 s"
        )
    lo, hi = PERIOD_RANGE_S
    bad = (a < lo) | (a > hi)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise HorolabError(
            f"{name}: {int(bad.sum())} period(s) lie outside [{lo:g}, {hi:g}] s (first at index "
            f"{first}, value {float(a[first])!r}); periods must lie inside that range"
        )
    return a
