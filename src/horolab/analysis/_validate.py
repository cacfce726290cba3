"""Checks shared by the analysis functions: every bad input becomes one clear HorolabError."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import HorolabError


def as_series(values: ArrayLike, name: str, min_count: int = 2) -> np.ndarray:
    """``values`` as a finite float64 1-D array with at least ``min_count`` entries."""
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


def as_periods(periods_s: ArrayLike, min_count: int = 2, name: str = "periods_s") -> np.ndarray:
    """Periods as a finite, strictly positive float64 array (seconds), each inside
    :data:`PERIOD_RANGE_S`."""
    a = as_series(periods_s, name, min_count=min_count)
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


def need(n: int, required: int, what: str, unit: str = "periods") -> None:
    """Raise unless ``n >= required``, saying what needs how much data."""
    if n < required:
        raise HorolabError(f"{what} needs at least {required} {unit}; got {n}")


def positive(value: float | None, name: str) -> float | None:
    """``value`` as a float that is finite and > 0 (``None`` passes through)."""
    if value is None:
        return None
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise HorolabError(f"{name} must be a finite number > 0; got {value!r}")
    return v


def log_spaced_ints(lo: int, hi: int, count: int) -> np.ndarray:
    """About ``count`` distinct integers spaced evenly in log between ``lo`` and ``hi``."""
    if hi <= lo:
        return np.array([lo], dtype=np.int64)
    vals = np.unique(np.round(np.geomspace(lo, hi, count)).astype(np.int64))
    return vals[(vals >= lo) & (vals <= hi)]
