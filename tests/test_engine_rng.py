"""The in-kernel random streams and the vectorisable elementary functions.

Oracles: numpy's libm for the functions (tolerances a few ulp), a plain-Python
xoshiro256++ written from the published algorithm and its first output worked by
hand, and the standard errors of moment, tail and correlation estimators for the
distributions (fixed seeds; every bound is four standard errors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy import stats

from horolab.engine.rng import fill_raw, next_word, normal_pair, seed_state
from horolab.engine.vecmath import (
    exp_neg,
    log_pos,
    prefer_wide_vectors,
    sin_lane,
    sin_poly,
    sin_small,
    sincos_quarter,
)

MASK = (1 << 64) - 1


@njit(cache=True)
def _apply(kind, x, out):
    for i in range(x.shape[0]):
        if kind == 0:
            out[i] = log_pos(x[i])
        elif kind == 1:
            out[i] = exp_neg(x[i])
        elif kind == 2:
            out[i] = sin_poly(x[i])
        elif kind == 4:
            out[i] = sin_small(x[i])
        elif kind == 5:
            out[i] = sin_lane(x[i])
        else:
            out[i] = sincos_quarter(x[i])[0] + 2.0 * sincos_quarter(x[i])[1]


def _f(kind: int, x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    _apply(kind, np.ascontiguousarray(x, dtype=float), out)
    return out


RNG = np.random.default_rng(2026)
EPS = np.finfo(float).eps  # 2.2e-16


def test_log_matches_libm_to_two_ulp():
    x = np.concatenate(
        [
            RNG.random(200_000) + 2.0**-53,
            np.exp(RNG.uniform(-690, 690, 200_000)),
            [2.0**-53, 0.5, 1.0 - 2.0**-53, 1.0, 2.0, np.sqrt(2.0), np.nextafter(np.sqrt(2.0), 3)],
        ]
    )
    got, want = _f(0, x), np.log(x)
    err = np.abs(got - want)
    assert np.all(err <= 2 * EPS * np.maximum(np.abs(want), 1.0))
    assert _f(0, np.array([1.0]))[0] == 0.0


def test_exp_matches_libm_to_five_ulp_and_underflows_to_zero():
    x = np.concatenate([RNG.uniform(-708, 0, 400_000), [0.0, -1e-300, -0.5 * math.log(2), -708.0]])
    got, want = _f(1, x), np.exp(x)
    assert np.all(np.abs(got - want) <= 5 * EPS * want)
    assert _f(1, np.array([0.0]))[0] == 1.0
    assert np.all(_f(1, np.array([-708.5, -800.0, -1e10])) == 0.0)


def test_sin_matches_libm_to_two_ulp_of_one():
    x = np.concatenate(
        [RNG.uniform(-10, 10, 400_000), np.linspace(-4, 4, 100_001), np.geomspace(1e-300, 1, 500)]
    )
    got, want = _f(2, x), np.sin(x)
    assert np.all(np.abs(got - want) <= 1.5 * EPS)
    small = x[-500:]
    # near zero the error is relative (sin x ≈ x is kept exact to the last bit)
    assert np.all(np.abs(_f(2, small) - np.sin(small)) <= EPS * np.abs(np.sin(small)))


def test_small_angle_sin_matches_libm_and_the_lane_sin_joins_the_two():
    x = np.concatenate(
        [RNG.uniform(-1, 1, 400_000), np.linspace(-1, 1, 100_001), np.geomspace(1e-300, 1, 500)]
    )
    got, want = _f(4, x), np.sin(x)
    assert np.all(np.abs(got - want) <= 1.5 * EPS)
    small = x[-500:]
    assert np.all(np.abs(_f(4, small) - np.sin(small)) <= EPS * np.abs(np.sin(small)))
    # the lane sin is sin_small inside |x| ≤ 1 and sin_poly outside, bit for bit
    y = np.concatenate([x, RNG.uniform(-10, 10, 100_000), [1.0, -1.0, np.nextafter(1.0, 2)]])
    inside = np.abs(y) <= 1.0
    lane = _f(5, y)
    assert np.array_equal(lane[inside], _f(4, y[inside]))
    assert np.array_equal(lane[~inside], _f(2, y[~inside]))
    assert np.all(np.abs(lane - np.sin(y)) <= 1.5 * EPS)


def test_sincos_on_the_quarter_circle():
    x = np.linspace(-np.pi / 4, np.pi / 4, 200_001)
    got = _f(3, x)
    assert np.all(np.abs(got - (np.sin(x) + 2 * np.cos(x))) <= 4 * EPS)


def _xoshiro_python(s: list[int], n: int) -> list[int]:
    """xoshiro256++ exactly as published (Blackman & Vigna), in plain Python integers."""

    def rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & MASK

    out = []
    s = list(s)
    for _ in range(n):
        out.append((rotl((s[0] + s[3]) & MASK, 23) + s[0]) & MASK)
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
    return out


@njit(cache=True)
def _words(state, n):
    out = np.empty(n, dtype=np.uint64)
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    for i in range(n):
        out[i], s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
    return out


def test_xoshiro_matches_the_published_algorithm():
    # by hand: state (1, 2, 3, 4) gives rotl(1 + 4, 23) + 1 = 5·2^23 + 1 first
    first = _words(np.array([1, 2, 3, 4], dtype=np.uint64), 1)[0]
    assert int(first) == 5 * 2**23 + 1 == 41943041
    state = seed_state(np.random.default_rng(7))
    got = [int(w) for w in _words(state, 2000)]
    assert got == _xoshiro_python([int(x) for x in state], 2000)


def test_seed_state_is_reproducible_and_distinct():
    a = seed_state(np.random.default_rng(5))
    b = seed_state(np.random.default_rng(5))
    c = seed_state(np.random.default_rng(6))
    assert a.dtype == np.uint64 and a.shape == (4,) and a.any()
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def _stream(kind: int, n: int, seed: int) -> np.ndarray:
    out = np.empty(n)
    fill_raw(seed_state(np.random.default_rng(seed)), kind, out)
    return out


N = 1 << 22


def test_normals_have_gaussian_moments_tails_and_shape():
    z = _stream(1, N, 11)
    se = 4.0 / math.sqrt(N)
    assert abs(z.mean()) < se
    assert abs(z.var() - 1.0) < se * math.sqrt(2.0)
    assert abs(stats.skew(z)) < se * math.sqrt(6.0)
    assert abs(stats.kurtosis(z)) < se * math.sqrt(24.0)
    for k in (2.0, 3.0, 4.0):
        p = 2 * stats.norm.sf(k)
        count = np.count_nonzero(np.abs(z) > k)
        assert abs(count - N * p) < 4 * math.sqrt(N * p * (1 - p)), k
    assert stats.kstest(z[: 1 << 20], "norm").pvalue > 1e-3
    # the largest |z| Box–Muller can give from 53-bit uniforms
    assert np.abs(z).max() <= math.sqrt(-2 * math.log(2.0**-53)) + 1e-12


def test_normals_are_uncorrelated_within_and_across_pairs():
    z = _stream(1, N, 12)
    half = N // 2
    bound = 4.0 / math.sqrt(half)
    assert abs(np.corrcoef(z[0::2], z[1::2])[0, 1]) < bound  # the two of a pair
    assert abs(np.corrcoef(z[1:-1:2], z[2::2])[0, 1]) < bound  # neighbouring pairs
    # the pair's radius and angle are independent: z0² + z1² is exponential with mean 2
    r2 = z[0::2] ** 2 + z[1::2] ** 2
    assert abs(r2.mean() - 2.0) < 4 * 2.0 / math.sqrt(half)
    # the angle is uniform over the four quadrants
    quadrant = (z[0::2] > 0).astype(int) + 2 * (z[1::2] > 0)
    counts = np.bincount(quadrant, minlength=4)
    assert stats.chisquare(counts).pvalue > 1e-3


def test_uniforms_are_uniform_on_the_unit_interval():
    u = _stream(2, N, 13)
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 4 * math.sqrt(1 / 12 / N)
    assert stats.kstest(u[: 1 << 20], "uniform").pvalue > 1e-3
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 4 / math.sqrt(N)


@njit(cache=True)
def _pair(a, b):
    return normal_pair(a, b)


def test_box_muller_quadrant_rotation():
    """The angle's two low bits turn (cos φ, sin φ) by quarter turns."""
    w_r = np.uint64(1 << 62)
    u = ((int(w_r) >> 11) + 1) * 2.0**-53  # ≈ 1/4
    base = np.uint64(123456789 << 11)
    z = [np.array(_pair(w_r, np.uint64(int(base) | q))) for q in range(4)]
    for q in range(1, 4):
        turned = np.array([[0, -1], [1, 0]]) @ z[q - 1]
        np.testing.assert_allclose(z[q], turned, rtol=0, atol=1e-15)
    assert np.hypot(*z[0]) == pytest.approx(math.sqrt(-2 * math.log(u)), rel=1e-15)


def test_stream_in_blocks_equals_one_draw():
    kind, n = 1, 10_000
    whole = _stream(kind, n, 21)
    state = seed_state(np.random.default_rng(21))
    parts = []
    for size in (2, 998, 4000, 5000):
        out = np.empty(size)
        fill_raw(state, kind, out)
        parts.append(out)
    np.testing.assert_array_equal(np.concatenate(parts), whole)


def _scaled(wide):
    """A loop over lanes, with or without the wide-vector attribute (not cached)."""

    @njit(error_model="numpy")
    def scale(x, y):
        if wide:
            prefer_wide_vectors()
        for i in range(x.shape[0]):
            y[i] = 3.0 * x[i] + 1.0

    x = np.arange(64.0)
    y = np.empty_like(x)
    scale(x, y)
    np.testing.assert_array_equal(y, 3.0 * x + 1.0)
    (ir,) = scale.inspect_llvm().values()
    (asm,) = scale.inspect_asm().values()
    return ir, asm


def test_wide_vectors_only_where_the_host_has_avx512():
    """The attribute reaches the function, and it is what puts the loop in 512-bit
    registers: without it LLVM's x86 tuning stops at 256 bits."""
    from llvmlite import binding

    avx512 = bool(binding.get_host_cpu_features().get("avx512f", False))
    ir, asm = _scaled(True)
    assert ('"prefer-vector-width"="512"' in ir) == avx512
    assert ("zmm" in asm) == avx512
    ir, asm = _scaled(False)
    assert "prefer-vector-width" not in ir
    assert "zmm" not in asm
