"""The analysis's checks: :mod:`horolab.validate` (name, value → value), and what only
the analysis needs (enough data for an estimator, log-spaced scales)."""

from __future__ import annotations

import numpy as np

from ..errors import HorolabError
from ..validate import PERIOD_RANGE_S, finite_series, optional, period_series, positive

__all__ = [
    "PERIOD_RANGE_S",
    "finite_series",
    "log_spaced_ints",
    "need",
    "optional",
    "period_series",
    "positive",
]


def need(n: int, required: int, what: str, unit: str = "periods") -> None:
    """Raise unless ``n >= required``, saying what needs how much data."""
    if n < required:
        raise HorolabError(f"{what} needs at least {required} {unit}; got {n}")


def log_spaced_ints(lo: int, hi: int, count: int) -> np.ndarray:
    """About ``count`` distinct integers spaced evenly in log between ``lo`` and ``hi``."""
    if hi <= lo:
        return np.array([lo], dtype=np.int64)
    vals = np.unique(np.round(np.geomspace(lo, hi, count)).astype(np.int64))
    return vals[(vals >= lo) & (vals <= hi)]
