"""Accuracy of a clock: N = (T̄/σ_T)², the growth of the accumulated error, and its rate.

N is the number of periods after which the spread of the clock's time equals one period
*if the periods were independent* (Erker et al.; docs/model.md, C8). A pendulum remembers past
kicks, so :func:`accumulated_error` measures how the variance of a sum of ``n``
consecutive periods really grows, against ``n σ_T²``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import require
from ..results import Result
from ._validate import optional, period_series, positive

SECONDS_PER_DAY = 86400.0
#: Fewest periods for N and the rate.
MIN_PERIODS = 4
#: Batches for the batch-means standard error of the mean period.
N_BATCHES = 32


@dataclass(frozen=True, eq=False)
class Accuracy(Result):
    """The paper's accuracy ``N = (T̄ / σ_T)²`` with its standard error.

    ``accuracy_N_stderr`` is the delta-method standard error for independent periods,
    including the sample excess kurtosis ``κ``:
    ``(SE/N)² = 2/(n-1) + κ/n + 4 σ²/(n T̄²)``. Correlated periods make it larger.
    """

    accuracy_N: float
    accuracy_N_stderr: float
    mean_period_s: float
    std_period_s: float
    n_periods: int


def accuracy(periods_s: ArrayLike) -> Accuracy:
    """``N = (T̄/σ_T)²`` of the periods (s), with its standard error."""
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    n = p.size
    mu, sd = float(p.mean()), float(p.std(ddof=1))
    require(sd > 0, "accuracy: all periods are equal; N = (mean/std)^2 is infinite")
    d = p - mu
    m2 = float(np.mean(d * d))
    kappa = float(np.mean(d**4) / m2**2 - 3.0)
    big_n = (mu / sd) ** 2
    rel2 = 2.0 / (n - 1) + max(kappa, -2.0) / n + 4.0 * sd**2 / (n * mu**2)
    return Accuracy(
        accuracy_N=big_n,
        accuracy_N_stderr=big_n * float(np.sqrt(max(rel2, 0.0))),
        mean_period_s=mu,
        std_period_s=sd,
        n_periods=n,
    )


@dataclass(frozen=True, eq=False)
class AccumulatedError(Result):
    """Variance of the sum of ``n`` consecutive periods against ``n σ_T²``.

    Attributes
    ----------
    n_periods : ndarray
        Block lengths ``n`` (periods).
    variance_of_sum_s2 : ndarray
        Variance of the sums over all (overlapping) runs of ``n`` periods, s².
    independent_variance_s2 : ndarray
        ``n σ_T²``, the value for independent periods, s².
    ratio : ndarray
        The first over the second (1 for independent periods).
    growth_exponent : float
        Log-log slope of the variance against ``n`` (1 for independent periods,
        ``2H`` for fractional Gaussian noise).
    periods_to_one_period_iid : float
        ``N``: where ``n σ_T²`` reaches ``T̄²``.
    periods_to_one_period_extrapolated : float
        Where the fitted power law reaches ``T̄²`` (an extrapolation, usually far beyond
        the record).
    """

    n_periods: np.ndarray
    variance_of_sum_s2: np.ndarray
    independent_variance_s2: np.ndarray
    ratio: np.ndarray
    growth_exponent: float
    periods_to_one_period_iid: float
    periods_to_one_period_extrapolated: float


def accumulated_error(
    periods_s: ArrayLike, block_sizes: ArrayLike | None = None
) -> AccumulatedError:
    """How the variance of a sum of ``n`` periods grows with ``n``.

    Parameters
    ----------
    periods_s : array_like
        Periods in s (at least 16).
    block_sizes : array_like of int, optional
        Values of ``n``; default octaves 1, 2, 4, ... up to ``len / 8``.
    """
    p = period_series("periods_s", periods_s, min_count=16)
    n = p.size
    mu, sd = float(p.mean()), float(p.std(ddof=1))
    require(sd > 0, "accumulated_error: all periods are equal")
    if block_sizes is None:
        m = 2 ** np.arange(int(np.floor(np.log2(n // 8))) + 1)
    else:
        m = np.unique(np.asarray(block_sizes, dtype=np.int64))
        require(
            m.size > 0 and m.min() >= 1 and m.max() <= n // 2,
            f"block sizes must lie in 1..{n // 2} for {n} periods",
        )
    csum = np.concatenate([[0.0], np.cumsum(p - mu)])
    var = np.array([float(np.var(csum[k:] - csum[:-k], ddof=1)) for k in m])
    iid = m * sd**2
    if m.size >= 2:
        gamma, logc = np.polyfit(np.log(m.astype(np.float64)), np.log(var), 1)
        extrap = float(np.exp((2.0 * np.log(mu) - logc) / gamma)) if gamma > 0 else float("inf")
    else:
        gamma, extrap = float("nan"), float("nan")
    return AccumulatedError(
        n_periods=m,
        variance_of_sum_s2=var,
        independent_variance_s2=iid,
        ratio=var / iid,
        growth_exponent=float(gamma),
        periods_to_one_period_iid=(mu / sd) ** 2,
        periods_to_one_period_extrapolated=extrap,
    )


@dataclass(frozen=True, eq=False)
class Rate(Result):
    """Rate of the clock against the reference period, in seconds gained per day.

    ``rate_s_per_day = 86400 (T_R - T̄) / T̄``: positive when the clock gains (its periods
    are shorter than the reference), per day of true time. ``rate_stderr_s_per_day``
    comes from the batch-means standard error of ``T̄`` (32 contiguous batches), which
    allows for correlated periods; ``rate_stderr_iid_s_per_day`` assumes independent
    periods.
    """

    rate_s_per_day: float
    rate_stderr_s_per_day: float
    rate_stderr_iid_s_per_day: float
    reference_period_s: float
    mean_period_s: float
    n_batches: int


def rate(periods_s: ArrayLike, reference_period_s: float | None = None) -> Rate:
    """Rate in s/day against ``reference_period_s`` (default: the mean period, rate 0)."""
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    t_ref = optional(positive, "reference_period_s", reference_period_s)
    mu = float(p.mean())
    t_ref = mu if t_ref is None else t_ref
    n = p.size
    se_iid = float(p.std(ddof=1)) / np.sqrt(n)
    nb = N_BATCHES if n >= 10 * N_BATCHES else 0
    if nb:
        size = n // nb
        means = p[: nb * size].reshape(nb, size).mean(axis=1)
        se = float(means.std(ddof=1) / np.sqrt(nb))
    else:
        se = se_iid
    scale = SECONDS_PER_DAY * t_ref / mu**2  # |d rate / d T̄|
    return Rate(
        rate_s_per_day=SECONDS_PER_DAY * (t_ref - mu) / mu,
        rate_stderr_s_per_day=scale * se,
        rate_stderr_iid_s_per_day=scale * se_iid,
        reference_period_s=t_ref,
        mean_period_s=mu,
        n_batches=nb,
    )
