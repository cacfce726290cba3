"""Period statistics, histogram, tails and autocorrelation; accuracy, rate, total error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from horolab.analysis import (
    accumulated_error,
    accuracy,
    autocorrelation,
    fractional_gaussian_noise,
    period_histogram,
    period_statistics,
    rate,
    tail_excess,
    total_error,
)
from horolab.errors import HorolabError


def test_moments_match_scipy():
    rng = np.random.default_rng(0)
    p = 1.8 + 0.009 * rng.standard_t(5, 5000)
    s = period_statistics(p)
    assert s.n_periods == 5000
    assert s.mean_period_s == pytest.approx(p.mean())
    assert s.std_period_s == pytest.approx(p.std(ddof=1))
    assert s.skewness == pytest.approx(stats.skew(p, bias=False))
    assert s.excess_kurtosis == pytest.approx(stats.kurtosis(p, bias=False))
    assert s.excess_kurtosis > 1  # t(5) has excess kurtosis 6


def test_histogram_and_gaussian():
    rng = np.random.default_rng(1)
    p = 2.0 + 0.01 * rng.standard_normal(20000)
    h = period_histogram(p)
    assert h.counts.sum() == p.size
    assert 10 <= h.counts.size <= 200 and h.bin_edges_s.size == h.counts.size + 1
    # all the data lie within the edges, so the Gaussian's expected counts sum to n
    # minus its mass outside [min, max] (< 1e-3 here)
    assert h.gaussian_counts.sum() == pytest.approx(p.size, rel=1e-3)
    assert h.chi2_p_value > 1e-4  # Gaussian data: p is uniform, P(p < 1e-4) = 1e-4
    assert period_histogram(p, bins=7).counts.size == 7


def test_tail_excess_sees_heavy_tails_and_not_gaussian_ones():
    rng = np.random.default_rng(2)
    gauss = tail_excess(1.0 + 0.01 * rng.standard_normal(20000))
    assert gauss.kurtosis_p_value > 1e-4 and gauss.tails[0].p_value > 1e-4
    assert gauss.tails[0].ratio == pytest.approx(1.0, abs=4 * math.sqrt(1 / 910))
    laplace = tail_excess(1.0 + 0.01 * rng.laplace(size=20000))
    # Laplace: P(|z| > 2) = exp(-2 sqrt 2) = 5.9 % against 4.55 % Gaussian; P(|z| > 3)
    # = 1.44 % against 0.27 %
    assert laplace.tails[0].ratio == pytest.approx(0.059 / 0.0455, rel=0.1)
    assert laplace.tails[1].ratio > 3
    assert laplace.tails[1].p_value < 1e-10 and laplace.kurtosis_p_value < 1e-10


def test_autocorrelation_of_ar1():
    rng = np.random.default_rng(3)
    n, phi = 20000, 0.6
    e = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = e[0]
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    a = autocorrelation(2.0 + 1e-3 * x)
    # the lag-1 estimate of an AR(1) has standard error sqrt((1 - phi^2)/n)
    assert a.lag1 == pytest.approx(phi, abs=4 * math.sqrt((1 - phi**2) / n))
    assert a.acf[0] == 1.0 and a.acf[2] == pytest.approx(phi**2, abs=0.03)
    assert a.lag1_p_value < 1e-10
    white = autocorrelation(2.0 + 1e-3 * rng.standard_normal(n))
    assert abs(white.lag1) < 4 / math.sqrt(n)


def test_accuracy_and_its_standard_error():
    rng = np.random.default_rng(4)
    p = 2.0 + 1e-3 * rng.standard_normal(20000)
    a = accuracy(p)
    assert a.accuracy_N == pytest.approx((p.mean() / p.std(ddof=1)) ** 2)
    # offline: over 50 realisations N had spread 42000 and the formula gave 39900 on
    # average (true N = 4e6): the standard error is right to its own sampling error
    assert a.accuracy_N_stderr == pytest.approx(4e6 * math.sqrt(2 / 20000), rel=0.05)
    assert a.accuracy_N == pytest.approx(4e6, abs=4 * a.accuracy_N_stderr)


def test_accumulated_error_grows_like_n_for_independent_periods():
    rng = np.random.default_rng(5)
    p = 2.0 + 1e-3 * rng.standard_normal(20000)
    ae = accumulated_error(p)
    assert ae.n_periods[0] == 1 and ae.n_periods[-1] <= 20000 // 8
    assert ae.ratio[0] == pytest.approx(1.0, rel=1e-3)  # n = 1: the variance itself
    # offline spread of the growth exponent: 0.038 (iid), 0.052 (fGn, H = 0.7), means
    # 0.988 and 1.365 (2H = 1.4, less the effect of removing the sample mean)
    assert ae.growth_exponent == pytest.approx(0.988, abs=4 * 0.038)
    assert ae.periods_to_one_period_iid == pytest.approx(accuracy(p).accuracy_N)
    pf = 2.0 + 1e-3 * fractional_gaussian_noise(20000, 0.7, rng)
    assert accumulated_error(pf).growth_exponent == pytest.approx(1.365, abs=4 * 0.052)


def test_rate_sign_and_size():
    p = np.full(100, 1.0) + 1e-4 * np.sin(np.arange(100))
    mean = p.mean()
    r = rate(p, reference_period_s=1.001)
    # periods shorter than the reference: the clock gains, 86400 * (T_R - T)/T s/day
    assert r.rate_s_per_day == pytest.approx(86400 * (1.001 - mean) / mean)
    assert r.rate_s_per_day > 0
    assert rate(p).rate_s_per_day == 0.0
    slow = rate(np.full(50, 2.0 * 1.0001), reference_period_s=2.0)
    assert slow.rate_s_per_day == pytest.approx(-86400 * 1e-4 / 1.0001)
    rng = np.random.default_rng(6)
    r2 = rate(1.0 + 1e-3 * rng.standard_normal(32000))
    # batch means and the iid formula agree for independent periods (within the 32-batch
    # standard error of a standard deviation, 1/sqrt(62) = 13 %, times 4)
    assert r2.rate_stderr_s_per_day == pytest.approx(r2.rate_stderr_iid_s_per_day, rel=0.5)
    assert r2.rate_stderr_iid_s_per_day == pytest.approx(86400 * 1e-3 / math.sqrt(32000), rel=0.05)


def test_total_error():
    p = np.array([1.0, 1.1, 0.9, 1.2])
    te = total_error(p, reference_period_s=1.0)
    assert te.error_s == pytest.approx([0.0, 0.0, 0.1, 0.0, 0.2])
    assert te.time_s == pytest.approx([0.0, 1.0, 2.1, 3.0, 4.2])
    assert te.final_error_s == pytest.approx(0.2) and te.max_abs_error_s == pytest.approx(0.2)
    gap = total_error(p, 1.0, start_s=[10.0, 11.0, 20.0, 20.9])
    assert gap.time_s == pytest.approx([10.0, 11.0, 12.1, 20.9, 22.1])
    assert total_error(p).final_error_s == pytest.approx(0.0, abs=1e-12)
    assert "time_s" not in te.to_dict()


def test_bad_periods_are_rejected():
    with pytest.raises(HorolabError, match="NaN"):
        period_statistics([1.0, np.nan, 1.0, 1.0])
    with pytest.raises(HorolabError, match="zero or negative"):
        accuracy([1.0, 0.0, 1.0, 1.0])
    with pytest.raises(HorolabError, match="at least 4"):
        period_statistics([1.0, 1.0])
    with pytest.raises(HorolabError, match="reference_period_s"):
        rate([1.0] * 5, reference_period_s=-1)
    with pytest.raises(HorolabError, match="all periods are equal"):
        accuracy([1.0] * 10)


def test_tests_and_p_values_match_scipy_stats():
    # the module computes these with scipy.special (scipy.stats takes a second to
    # import): the same formulas, so they agree to round-off
    rng = np.random.default_rng(21)
    for p in (
        1.8 + 0.009 * rng.standard_t(5, 3000),
        2.0 + 1e-5 * rng.standard_normal(20000),
        1.0 + 0.01 * rng.laplace(size=500),
    ):
        mu, sd = p.mean(), p.std(ddof=1)
        t = tail_excess(p)
        ref = stats.kurtosistest(p, alternative="greater")
        assert t.kurtosis_z == pytest.approx(ref.statistic, rel=1e-12, abs=1e-12)
        assert t.kurtosis_p_value == pytest.approx(ref.pvalue, rel=1e-10, abs=1e-300)
        z = np.abs(p - mu) / sd
        for tc in t.tails:
            prob = 2.0 * stats.norm.sf(tc.threshold_sigma)
            assert tc.expected == pytest.approx(p.size * prob, rel=1e-14)
            obs = int(np.count_nonzero(z > tc.threshold_sigma))
            assert tc.p_value == pytest.approx(
                stats.binom.sf(obs - 1, p.size, prob), rel=1e-10, abs=1e-300
            )
        h = period_histogram(p)
        cdf = stats.norm.cdf(h.bin_edges_s, loc=mu, scale=sd)
        np.testing.assert_allclose(h.gaussian_counts, p.size * np.diff(cdf), rtol=1e-12)
        assert h.chi2_p_value == pytest.approx(stats.chi2.sf(h.chi2, h.chi2_dof), rel=1e-10)
        a = autocorrelation(p)
        assert a.lag1_p_value == pytest.approx(2.0 * stats.norm.sf(abs(a.lag1_z)), rel=1e-12)
    # no period beyond the threshold: P(X >= 0) = 1
    assert tail_excess(np.array([1.0, 1.1] * 20), (5.0,)).tails[0].p_value == 1.0
