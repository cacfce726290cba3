"""Statistics of single periods: moments, histogram with a fitted Gaussian, tails, memory.

The Gaussian is fitted by maximum likelihood (sample mean and standard deviation), not by
least squares on the histogram; the paper's observation that "there are more values on
the sides" is then measured by :func:`tail_excess`. All tests here assume independent
periods: when successive periods are correlated (see :func:`autocorrelation`) the
p-values are too small.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import require
from ..results import Result
from ._validate import period_series

#: Fewest periods for moments (skewness and kurtosis need a few more than 2).
MIN_PERIODS = 4


def _central_moments(p: np.ndarray) -> tuple[float, float, float] | None:
    """``m2, m3, m4``: the biased central moments (scipy.stats' ``_moment``, one pass);
    None where the series is constant to round-off (scipy's test, then NaN results)."""
    d = p - p.mean()
    d2 = d**2
    m2 = float(np.mean(d2))
    if m2 <= (np.finfo(np.float64).eps * float(p.mean())) ** 2:
        return None
    return m2, float(np.mean(d2 * d)), float(np.mean(d2 * d2))


def _skew_kurtosis(p: np.ndarray) -> tuple[float, float]:
    """Adjusted skewness ``G1`` and bias-corrected excess kurtosis ``G2`` (the formulas of
    ``scipy.stats.skew(bias=False)`` and ``kurtosis(bias=False)``); NaN when constant."""
    n = float(p.size)
    moments = _central_moments(p)
    if moments is None:
        return float("nan"), float("nan")
    m2, m3, m4 = moments
    skew = ((n - 1.0) * n) ** 0.5 / (n - 2.0) * m3 / m2**1.5
    kurt = 1.0 / (n - 2) / (n - 3) * ((n**2 - 1.0) * m4 / m2**2.0 - 3 * (n - 1) ** 2.0)
    # scipy forms the Pearson kurtosis and then subtracts 3: the same rounding here
    return float(skew), float((kurt + 3.0) - 3.0)


def _normal_sf(z):
    """Upper tail of the standard normal (``scipy.stats.norm.sf``)."""
    from scipy.special import ndtr

    return ndtr(-np.asarray(z, dtype=np.float64))


def _kurtosis_test(p: np.ndarray) -> tuple[float, float]:
    """Anscombe–Glynn test of the kurtosis, one-sided (heavier tails): ``(z, p)``, the
    formulas of ``scipy.stats.kurtosistest(alternative="greater")``."""
    n = float(p.size)
    moments = _central_moments(p)
    if moments is None:
        return float("nan"), float("nan")
    m2, _, m4 = moments
    b2 = m4 / m2**2.0
    e = 3.0 * (n - 1) / (n + 1)
    varb2 = 24.0 * n * (n - 2) * (n - 3) / ((n + 1) * (n + 1.0) * (n + 3) * (n + 5))
    x = (b2 - e) / varb2**0.5
    sqrtbeta1 = (
        6.0
        * (n * n - 5 * n + 2)
        / ((n + 7) * (n + 9))
        * ((6.0 * (n + 3) * (n + 5)) / (n * (n - 2) * (n - 3))) ** 0.5
    )
    a = 6.0 + 8.0 / sqrtbeta1 * (2.0 / sqrtbeta1 + (1 + 4.0 / (sqrtbeta1**2)) ** 0.5)
    term1 = 1 - 2 / (9.0 * a)
    denom = 1 + x * (2 / (a - 4.0)) ** 0.5
    if denom == 0.0:
        return float("nan"), float("nan")
    term2 = np.sign(denom) * ((1 - 2.0 / a) / abs(denom)) ** (1 / 3)
    z = (term1 - term2) / (2 / (9.0 * a)) ** 0.5
    return float(z), float(_normal_sf(z))


@dataclass(frozen=True, eq=False)
class PeriodStatistics(Result):
    """Moments of the periods.

    Attributes
    ----------
    n_periods : int
    mean_period_s, std_period_s : float
        Sample mean and standard deviation (``ddof=1``), s.
    stderr_mean_s : float
        ``std / sqrt(n)``: the standard error of the mean for independent periods.
    skewness : float
        Adjusted Fisher–Pearson sample skewness ``G1`` (0 for a Gaussian).
    excess_kurtosis : float
        Bias-corrected sample excess kurtosis ``G2`` (0 for a Gaussian, > 0 heavy tails).
    """

    n_periods: int
    mean_period_s: float
    std_period_s: float
    stderr_mean_s: float
    min_period_s: float
    median_period_s: float
    max_period_s: float
    skewness: float
    excess_kurtosis: float


def period_statistics(periods_s: ArrayLike) -> PeriodStatistics:
    """Mean, standard deviation, skewness and excess kurtosis of the periods (s)."""
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    sd = float(p.std(ddof=1))
    if sd > 0:
        skew, kurt = _skew_kurtosis(p)
    else:
        skew = kurt = float("nan")
    return PeriodStatistics(
        n_periods=int(p.size),
        mean_period_s=float(p.mean()),
        std_period_s=sd,
        stderr_mean_s=sd / np.sqrt(p.size),
        min_period_s=float(p.min()),
        median_period_s=float(np.median(p)),
        max_period_s=float(p.max()),
        skewness=skew,
        excess_kurtosis=kurt,
    )


@dataclass(frozen=True, eq=False)
class PeriodHistogram(Result):
    """Histogram of the periods beside the fitted Gaussian.

    Attributes
    ----------
    bin_edges_s : ndarray
        ``n_bins + 1`` edges, s.
    counts : ndarray
        Periods in each bin.
    gaussian_counts : ndarray
        Expected counts in each bin under the fitted Gaussian.
    gaussian_mean_s, gaussian_std_s : float
        The fitted Gaussian (maximum likelihood: sample mean, sample std).
    chi2, chi2_dof, chi2_p_value : float
        Pearson's chi-squared of counts against the Gaussian, over bins pooled to expect
        at least 5 each (dof = bins - 3).
    """

    bin_edges_s: np.ndarray
    counts: np.ndarray
    gaussian_counts: np.ndarray
    gaussian_mean_s: float
    gaussian_std_s: float
    chi2: float
    chi2_dof: int
    chi2_p_value: float


def _pooled_chi2(obs: np.ndarray, exp: np.ndarray) -> tuple[float, int, float]:
    o_bins, e_bins, o_acc, e_acc = [], [], 0.0, 0.0
    for o, e in zip(obs, exp, strict=True):
        o_acc += o
        e_acc += e
        if e_acc >= 5:
            o_bins.append(o_acc)
            e_bins.append(e_acc)
            o_acc = e_acc = 0.0
    if e_bins:
        o_bins[-1] += o_acc
        e_bins[-1] += e_acc
    dof = len(e_bins) - 3
    if dof < 1:
        return float("nan"), max(dof, 0), float("nan")
    o, e = np.array(o_bins), np.array(e_bins)
    chi2 = float(np.sum((o - e) ** 2 / e))
    from scipy.special import chdtrc  # scipy.stats.chi2.sf

    return chi2, dof, float(chdtrc(dof, chi2))


def period_histogram(periods_s: ArrayLike, bins: int | None = None) -> PeriodHistogram:
    """Histogram of the periods and the fitted Gaussian's expected counts.

    Parameters
    ----------
    periods_s : array_like
        Periods in s.
    bins : int, optional
        Number of bins; default Freedman–Diaconis, kept within 10..200.
    """
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    mu, sd = float(p.mean()), float(p.std(ddof=1))
    if bins is None:
        edges = np.histogram_bin_edges(p, bins="fd")
        nb = int(np.clip(edges.size - 1, 10, 200))
    else:
        require(int(bins) >= 1, f"bins must be >= 1; got {bins}")
        nb = int(bins)
    counts, edges = np.histogram(p, bins=nb)
    if sd > 0:
        from scipy.special import ndtr  # scipy.stats.norm.cdf

        cdf = ndtr((edges - mu) / sd)
        gauss = p.size * np.diff(cdf)
        chi2, dof, pv = _pooled_chi2(counts.astype(np.float64), gauss)
    else:
        gauss = np.zeros(nb)
        chi2, dof, pv = float("nan"), 0, float("nan")
    return PeriodHistogram(
        bin_edges_s=edges,
        counts=counts,
        gaussian_counts=gauss,
        gaussian_mean_s=mu,
        gaussian_std_s=sd,
        chi2=chi2,
        chi2_dof=dof,
        chi2_p_value=pv,
    )


@dataclass(frozen=True, eq=False)
class TailCount(Result):
    """Periods further than ``threshold_sigma`` fitted standard deviations from the mean.

    ``p_value`` is the one-sided binomial probability of at least ``observed`` such
    periods if the periods were independent draws from the fitted Gaussian.
    """

    threshold_sigma: float
    observed: int
    expected: float
    ratio: float
    p_value: float


@dataclass(frozen=True, eq=False)
class TailExcess(Result):
    """How much heavier the tails are than the fitted Gaussian ("more values on the sides").

    Attributes
    ----------
    tails : tuple of TailCount
        Counts beyond 2 and 3 sigma against the Gaussian expectation.
    kurtosis_z, kurtosis_p_value : float
        Anscombe–Glynn test of the excess kurtosis, one-sided (alternative: heavier tails
        than a Gaussian). Needs at least 20 periods; NaN below.
    """

    tails: tuple[TailCount, ...]
    kurtosis_z: float
    kurtosis_p_value: float
    note: str = "p-values assume independent periods; correlated periods make them too small"


def tail_excess(
    periods_s: ArrayLike, thresholds_sigma: tuple[float, ...] = (2.0, 3.0)
) -> TailExcess:
    """Excess of the tails of the period distribution over the fitted Gaussian.

    Parameters
    ----------
    periods_s : array_like
        Periods in s.
    thresholds_sigma : tuple of float
        Distances from the mean, in fitted standard deviations.
    """
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    mu, sd = float(p.mean()), float(p.std(ddof=1))
    z = np.abs(p - mu) / sd if sd > 0 else np.zeros_like(p)
    # P(X >= k) of a binomial, scipy.stats.binom.sf(k - 1, n, p), is I_p(k, n - k + 1)
    from scipy.special import betainc

    tails = []
    for thr in thresholds_sigma:
        prob = float(2.0 * _normal_sf(thr))
        obs = int(np.count_nonzero(z > thr))
        exp = p.size * prob
        tails.append(
            TailCount(
                threshold_sigma=float(thr),
                observed=obs,
                expected=exp,
                ratio=obs / exp,
                p_value=float(betainc(obs, p.size - obs + 1, prob)) if obs > 0 else 1.0,
            )
        )
    if p.size >= 20 and sd > 0:
        kz, kp = _kurtosis_test(p)
    else:
        kz = kp = float("nan")
    return TailExcess(tails=tuple(tails), kurtosis_z=kz, kurtosis_p_value=kp)


@dataclass(frozen=True, eq=False)
class Autocorrelation(Result):
    """Autocorrelation of successive periods.

    Attributes
    ----------
    lags : ndarray
        0, 1, ..., max_lag (in periods).
    acf : ndarray
        Sample autocorrelation (the usual biased estimator, ``acf[0] = 1``).
    lag1 : float
        ``acf[1]``: correlation of each period with the next.
    white_noise_band : float
        ``1.96 / sqrt(n)``: 95 % band of ``acf`` for independent periods.
    lag1_z, lag1_p_value : float
        ``lag1 * sqrt(n)`` and its two-sided p-value for independence.
    """

    lags: np.ndarray
    acf: np.ndarray
    lag1: float
    white_noise_band: float
    lag1_z: float
    lag1_p_value: float


def autocorrelation(periods_s: ArrayLike, max_lag: int | None = None) -> Autocorrelation:
    """Autocorrelation of the periods up to ``max_lag`` (default ``min(50, n // 4)``)."""
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    n = p.size
    lag = min(50, n // 4) if max_lag is None else int(max_lag)
    require(1 <= lag < n, f"max_lag must be in 1..{n - 1}; got {max_lag}")
    d = p - p.mean()
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(d, nfft)
    acov = np.fft.irfft(f * np.conj(f), nfft)[: lag + 1]
    require(acov[0] > 0, "autocorrelation: all periods are equal")
    acf = acov / acov[0]
    z = float(acf[1] * np.sqrt(n))
    return Autocorrelation(
        lags=np.arange(lag + 1),
        acf=acf,
        lag1=float(acf[1]),
        white_noise_band=1.96 / np.sqrt(n),
        lag1_z=z,
        lag1_p_value=float(2.0 * _normal_sf(abs(z))),
    )
