"""Per-clock random streams that the kernels draw in place: xoshiro256++ and a ziggurat.

Each clock owns a xoshiro256++ generator (Blackman & Vigna 2018; 256-bit state,
period 2²⁵⁶ − 1) whose four state words are drawn from the clock's numpy
``Generator`` — so the seed a run records still determines everything. The lane
kernel (:mod:`horolab.engine.lanes`) advances every clock's generator in the same
vectorised loop as its dynamics; :func:`fill_raw` produces the very same stream into
an array, for the event scheme, the naive reference and the tests.

The stream of one clock, word by word (``w_0, w_1, …`` = successive outputs):

* **uniforms** (Maxwell–Boltzmann, gas table): ``u_i = (w_i >> 11)·2⁻⁵³`` ∈ [0, 1);
* **normals**, by the ziggurat method (Marsaglia & Tsang 2000, in the form of Doornik
  2005) with ``ZIG_LAYERS`` = 2048 layers of equal area under e^(−x²/2): a word gives
  the layer ``i = w & 2047`` and, from its top 53 bits read as a signed integer,
  ``u = (w >> 11)·2⁻⁵²`` ∈ [−1, 1); ``x = u·X[i]`` is the normal whenever
  ``|x| < X[i+1]`` (99.77 % of words: a table look-up and a multiplication, no
  transcendental function). Otherwise
  (:func:`normal_slow`) the point is tested against the curve with a further word
  (the wedge), or, in the base layer, a value is drawn from the tail beyond
  ``r = X[1]`` ≈ 4.22 by Marsaglia's exponential method; a rejected point starts
  again with the next word. The method is exact: its only approximation is the
  double-precision table, whose layers have equal area to ~10⁻¹⁴ (tested).

The lane kernel does the first test in its vector loop and marks a rejected word
with a NaN; the event pass finishes that draw with :func:`normal_slow` from the
lane's own generator, as the scalar paths do, so every path gives the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.special import erfc

#: words of generator state per clock
STATE_WORDS = 4
TWO_M53 = 2.0**-53

_U11 = np.uint64(11)
_U17 = np.uint64(17)
_U23 = np.uint64(23)
_U41 = np.uint64(41)
_U45 = np.uint64(45)
_U19 = np.uint64(19)

_FLAGS = {"cache": True, "nogil": True, "inline": "always", "error_model": "numpy"}


def seed_state(rng: np.random.Generator) -> np.ndarray:
    """Four xoshiro256++ state words drawn from ``rng`` (never all zero)."""
    while True:
        s = rng.integers(0, 2**64, size=STATE_WORDS, dtype=np.uint64, endpoint=False)
        if s.any():
            return s


@njit(**_FLAGS)
def next_word(s0, s1, s2, s3):
    """One xoshiro256++ step: (output, new state words)."""
    x = s0 + s3
    out = ((x << _U23) | (x >> _U41)) + s0
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return out, s0, s1, s2, s3


@njit(**_FLAGS)
def unit(w):
    """The uniform in [0, 1) of a word: its top 53 bits × 2⁻⁵³."""
    return float(np.int64(w >> _U11)) * TWO_M53


def _tail_area(r: float) -> float:
    """∫_r^∞ e^(−x²/2) dx."""
    return math.sqrt(0.5 * math.pi) * float(erfc(r / math.sqrt(2.0)))


def _layers(n: int, r: float) -> tuple[np.ndarray, float]:
    """Layer edges X[0..n] for a base edge r, and how far the top misses 1: the layer
    above edge x has area v = r·f(r) + tail(r), so it ends where f = f(x) + v/x
    (log1p/expm1 near the top, where f → 1)."""
    v = r * math.exp(-0.5 * r * r) + _tail_area(r)
    x = np.zeros(n + 1)
    x[0] = v / math.exp(-0.5 * r * r)  # the base layer, rectangle and tail, as one box
    x[1] = r
    for i in range(1, n - 1):
        y = math.expm1(-0.5 * x[i] * x[i]) + v / x[i]  # f(x_{i+1}) − 1
        if y >= 0.0:
            return x, math.inf
        x[i + 1] = math.sqrt(-2.0 * math.log1p(y))
    return x, math.expm1(-0.5 * x[n - 1] ** 2) + v / x[n - 1]  # 0 for the exact r


def ziggurat_base(n: int) -> float:
    """The base edge r for n layers: the r whose layers close at the top, f = 1
    (bisection; of the two doubles around the root, the one that misses by less)."""
    lo, hi = 2.0, 8.0
    while np.nextafter(lo, hi) < hi:
        mid = 0.5 * (lo + hi)
        if _layers(n, mid)[1] > 0.0:  # the layers reach the top too soon: r too small
            lo = mid
        else:
            hi = mid
    return min(lo, hi, key=lambda r: abs(_layers(n, r)[1]))


def ziggurat_tables(n: int, r: float) -> tuple[np.ndarray, np.ndarray]:
    """(X, F): the edges X[0..n] of n layers of equal area under f(x) = e^(−x²/2), x ≥ 0
    (X[1] = r, the base layer's edge; X[0] = v/f(r), its width as a box; X[n] = 0),
    and F = f(X) (F[0] = 0, the foot of the base layer)."""
    x, _ = _layers(n, r)
    x[n] = 0.0
    f = np.exp(-0.5 * x * x)
    f[0] = 0.0
    return x, f


#: layers of the ziggurat (a power of two: the low bits of a word pick one)
ZIG_LAYERS = 2048
#: their base edge, ``ziggurat_base(ZIG_LAYERS)`` (tested; a constant, so that import
#: does not run the bisection)
ZIG_R = 4.216370409511898
ZIG_X, ZIG_F = ziggurat_tables(ZIG_LAYERS, ZIG_R)
#: X·2⁻⁵²: u·X[i] as (the word's integer)·XS[i], the same product (a power of two)
_ZIG_XS = ZIG_X * 2.0**-52
_ZIG_MASK = np.uint64(ZIG_LAYERS - 1)
_I11 = np.int64(11)


@njit(**_FLAGS)
def _zig_point(w):
    """(layer, x = u·X[layer]) of a word, u ∈ [−1, 1) from its top 53 bits."""
    i = np.int64(w & _ZIG_MASK)
    return i, float(np.int64(w) >> _I11) * _ZIG_XS[i]


@njit(**_FLAGS)
def normal_fast(w):
    """The ziggurat's first test, as straight-line code (vectorisable): the standard
    normal of word w, or NaN where the point falls outside the layer's inner box."""
    i, x = _zig_point(w)
    return x if abs(x) < ZIG_X[i + 1] else np.nan


@njit(cache=True, nogil=True, error_model="numpy")
def normal_slow(w, s0, s1, s2, s3):
    """The whole ziggurat draw from word w, taking further words from the generator
    (s0..s3) where the first test fails: (normal, new state)."""
    while True:
        i, x = _zig_point(w)
        if abs(x) < ZIG_X[i + 1]:
            return x, s0, s1, s2, s3
        if i == 0:
            # the tail beyond r: r + e, e exponential with rate r, accepted with
            # probability e^(−e²/2) (Marsaglia 1964)
            while True:
                w1, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
                w2, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
                e = -math.log(1.0 - unit(w1)) / ZIG_R
                y = -math.log(1.0 - unit(w2))
                if y + y > e * e:
                    return (-ZIG_R - e if x < 0.0 else ZIG_R + e), s0, s1, s2, s3
        # the wedge: a height uniform across the layer, under the curve?
        w1, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
        y = ZIG_F[i] + unit(w1) * (ZIG_F[i + 1] - ZIG_F[i])
        if y < math.exp(-0.5 * x * x):
            return x, s0, s1, s2, s3
        w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)


@njit(**_FLAGS)
def normal(w, s0, s1, s2, s3):
    """A standard normal from word w (and, rarely, further words): (normal, state)."""
    z = normal_fast(w)
    if z != z:
        return normal_slow(w, s0, s1, s2, s3)
    return z, s0, s1, s2, s3


@njit(cache=True, nogil=True, error_model="numpy")
def fill_raw(state, kind, out):
    """Fill ``out`` with the stream's next ``len(out)`` raw numbers; advance ``state``.

    ``state``: uint64[4] (updated). ``kind``: 0 zeros (no words used), 1 normals,
    2 uniforms.
    """
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    n = out.shape[0]
    if kind == 0:
        out[:] = 0.0
    elif kind == 1:
        for i in range(n):
            w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            out[i], s0, s1, s2, s3 = normal(w, s0, s1, s2, s3)
    else:
        for i in range(n):
            w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            out[i] = unit(w)
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
