"""Hurst exponent by DFA and rescaled range on fractional Gaussian noise with known H."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fbm import FBM

from horolab.analysis import fractional_gaussian_noise, hurst_dfa, hurst_rs, surrogate_spread
from horolab.analysis.hurst import expected_rs_white
from horolab.analysis.synthetic import fgn_autocovariance
from horolab.errors import HorolabError

N = 4096
REPS = 16


def _fgn_fbm_package(hurst: float, seed: int) -> list[np.ndarray]:
    np.random.seed(seed)  # noqa: NPY002 - the fbm package draws from numpy's global RNG
    return [FBM(N, hurst, length=N).fgn() for _ in range(REPS)]


@pytest.mark.parametrize("hurst", [0.3, 0.5, 0.7, 0.9])
def test_dfa_recovers_h_on_fgn(hurst):
    # Offline, 400 realisations at N = 4096 gave mean - H of +0.002, +0.002, -0.004,
    # -0.005 and a spread of one estimate of 0.020, 0.027, 0.033, 0.038 for H = 0.3..0.9.
    # The mean of 16 realisations therefore lies within |bias| + 4 * 0.038 / 4 < 0.045
    # of H: the issue's +-0.05 is a 4-sigma test here.
    series = _fgn_fbm_package(hurst, 2000 + int(10 * hurst))
    est = [hurst_dfa(x) for x in series]
    h = np.array([e.hurst for e in est])
    assert h.mean() == pytest.approx(hurst, abs=0.05)
    # and no single estimate is further than 4 sigma (0.16) from H
    assert np.all(np.abs(h - hurst) < 4 * 0.04)
    assert est[0].scale_min == 10 and est[0].scale_max == N // 4
    assert est[0].method == "dfa1"


@pytest.mark.parametrize("hurst", [0.3, 0.5, 0.7, 0.9])
def test_rescaled_range_is_biased_toward_one_half(hurst):
    # Offline means (400 realisations, N = 4096): 0.377, 0.545, 0.705, 0.847, spread
    # 0.019-0.029: the well-known bias toward 0.5 of R/S on short windows, strongest at
    # the ends (H = 0.3 reads high, H = 0.9 reads low; white noise reads 0.545, the
    # Anis-Lloyd small-sample value, so near H = 0.7 the estimate happens to be right).
    expected = {0.3: 0.377, 0.5: 0.545, 0.7: 0.705, 0.9: 0.847}[hurst]
    series = _fgn_fbm_package(hurst, 3000 + int(10 * hurst))
    h = np.mean([hurst_rs(x).hurst for x in series])
    assert h == pytest.approx(expected, abs=4 * 0.029 / math.sqrt(REPS))
    if hurst in (0.3, 0.9):  # near 0.7 the two small-window biases cancel
        assert abs(h - 0.5) < abs(hurst - 0.5)


def test_rescaled_range_of_white_noise_follows_anis_lloyd():
    # for independent samples the mean R/S is the Anis-Lloyd expectation, so the fitted
    # slope equals the slope of log E[R/S] over the same windows (0.543 here, not 0.5),
    # and the corrected estimate is 0.5
    rng = np.random.default_rng(7)
    est = [hurst_rs(rng.standard_normal(N)) for _ in range(REPS)]
    theory = np.polyfit(np.log(est[0].scales), np.log(expected_rs_white(est[0].scales)), 1)[0]
    assert np.mean([e.hurst for e in est]) == pytest.approx(theory, abs=4 * 0.025 / 4)
    corrected = [
        hurst_rs(rng.standard_normal(N), correction="anis-lloyd").hurst for _ in range(REPS)
    ]
    assert np.mean(corrected) == pytest.approx(0.5, abs=4 * 0.025 / 4)


def test_expected_rs_white_matches_monte_carlo():
    rng = np.random.default_rng(8)
    x = rng.standard_normal((20000, 16))
    d = x - x.mean(axis=1, keepdims=True)
    z = np.cumsum(d, axis=1)
    rs = (np.maximum(z.max(axis=1), 0) - np.minimum(z.min(axis=1), 0)) / d.std(axis=1)
    se = rs.std() / math.sqrt(rs.size)
    assert rs.mean() == pytest.approx(expected_rs_white([16])[0], abs=4 * se)


def test_own_generator_has_the_fgn_covariance():
    rng = np.random.default_rng(9)
    x = np.array([fractional_gaussian_noise(32, 0.8, rng) for _ in range(4000)])
    emp = np.mean(x[:, :1] * x[:, :5], axis=0)
    # the sample mean of x0 * xk over 4000 draws has a standard error below 1.5/sqrt(4000)
    assert emp == pytest.approx(
        fgn_autocovariance(np.arange(5), 0.8), abs=4 * 1.5 / math.sqrt(4000)
    )


def test_surrogate_spread_matches_the_monte_carlo_spread():
    rng = np.random.default_rng(10)
    est = hurst_dfa(fractional_gaussian_noise(N, 0.7, rng))
    spread = surrogate_spread(est, n_surrogates=32, seed=1)
    # measured spread at H = 0.7, N = 4096 is 0.033; a standard deviation from 32 samples
    # has a relative standard error of 1/sqrt(62) = 13 %, so 4 sigma is about +-50 %
    assert 0.5 * 0.033 < spread < 1.5 * 0.033
    assert est.stderr < spread  # the least-squares error understates the scatter


def test_short_or_constant_series_are_rejected():
    with pytest.raises(HorolabError, match="needs at least 64"):
        hurst_dfa(np.ones(10))
    with pytest.raises(HorolabError, match="needs at least 128"):
        hurst_rs(np.ones(10))
    with pytest.raises(HorolabError, match="constant"):
        hurst_dfa(np.ones(100))
    with pytest.raises(HorolabError, match="scale range"):
        hurst_dfa(np.random.default_rng(0).standard_normal(100), scale_min=50, scale_max=20)


@pytest.mark.parametrize(("n", "hurst"), [(100, 0.5), (4096, 0.3), (4096, 0.9), (2**18, 0.7)])
def test_compiled_fluctuations_equal_the_numpy_ones(n, hurst):
    # the compiled passes add in another order than numpy's pairwise sums: sums of up to
    # w = n/4 terms, whose round-off is bounded by w * eps relative; R/S's running sum
    # of deviations from a window mean (known to eps * |mean|) drifts by w * eps * |mean|
    # against a range of order sigma, so its bound has the factor 1 + |mean| / sigma
    from horolab.analysis import hurst as hmod

    rng = np.random.default_rng(n)
    x = 1.8 + 0.009 * fractional_gaussian_noise(n, hurst, rng)
    rtol = (n // 4) * np.finfo(np.float64).eps
    rtol_rs = rtol * (1.0 + abs(x.mean()) / x.std())
    profile = np.cumsum(x - x.mean())
    for order in (1, 2):
        for s in hmod._scales(n, None, None, 10, n // 4, 20):
            assert hmod._dfa_fluctuation(profile, int(s), order) == pytest.approx(
                hmod._dfa_fluctuation_numpy(profile, int(s), order), rel=rtol
            )
    for w in hmod._scales(n, None, None, 16, n // 4, 20):
        assert hmod._mean_rescaled_range(x, int(w)) == pytest.approx(
            hmod._mean_rescaled_range_numpy(x, int(w)), rel=rtol_rs
        )
