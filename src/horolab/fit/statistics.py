"""The summaries of a period series that a fit reports and checks, measured and twin."""

from __future__ import annotations

import numpy as np
from scipy import stats

#: Averaging factors (in periods) of the Allan deviations reported, where the record allows.
ADEV_FACTORS = (1, 4, 16, 64, 256)
#: An Allan deviation at m periods needs at least this many m-blocks of the record.
ADEV_MIN_BLOCKS = 8


def adev_factors(n_periods: int) -> tuple[int, ...]:
    """The averaging factors a record of ``n_periods`` supports (at least three)."""
    usable = tuple(m for m in ADEV_FACTORS if m * ADEV_MIN_BLOCKS <= n_periods)
    return usable if len(usable) >= 3 else ADEV_FACTORS[:3]


def overlapping_adev(periods_s: np.ndarray, factors: tuple[int, ...]) -> list[float]:
    """Overlapping Allan deviations of the clock's rate at τ = m periods (dimensionless).

    The phase is the accumulated time error x_k = Σ (T_j − T̄), one sample per period,
    τ0 = T̄ (allantools' ``oadev``, as :mod:`horolab.analysis` computes it).
    """
    from ..analysis._allan import oadev

    p = np.asarray(periods_s, dtype=float)
    t0 = float(p.mean())
    x = np.concatenate([[0.0], np.cumsum(p - t0)])
    got, dev, _ = oadev(x, np.asarray(factors, dtype=float), 1.0 / t0)
    by_m = {int(round(t / t0)): float(v) for t, v in zip(got, dev, strict=True)}
    return [by_m.get(m, float("nan")) for m in factors]


def period_statistics(periods_s: np.ndarray, factors: tuple[int, ...]) -> dict[str, float]:
    """The fit's summaries of ``periods_s``.

    Returns
    -------
    dict with ``mean_period_s``, ``std_period_s``, ``excess_kurtosis``,
    ``lag1_autocorrelation`` and ``adev_m{m}`` for each factor.
    """
    p = np.asarray(periods_s, dtype=float)
    d = p - p.mean()
    out = {
        "mean_period_s": float(p.mean()),
        "std_period_s": float(p.std(ddof=1)),
        "excess_kurtosis": float(stats.kurtosis(p, fisher=True, bias=False)),
        "lag1_autocorrelation": float(np.dot(d[:-1], d[1:]) / np.dot(d, d)),
    }
    for m, v in zip(factors, overlapping_adev(p, factors), strict=True):
        out[f"adev_m{m}"] = v
    return out
