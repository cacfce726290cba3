"""Standard normals by the ziggurat method, exact, with a vectorisable fast path.

The area under f(x) = e^(−x²/2), x ≥ 0, is covered by ``ZIG_LAYERS`` = 4096 boxes of
equal area stacked from the foot: box i spans [0, X_i] × [F_i, F_{i+1}]; the base box
(i = 0) spans [0, X_0] × [0, f(r)], its part beyond r standing for the tail. A word
of the clock's generator gives the box ``i = w & 4095`` and, from its top 52 bits
read as a signed integer, u ∈ [−1, 1); the point is x = u·X_i (Marsaglia & Tsang
2000, in the form of Doornik 2005):

* |x| < W_i, the box's inner width (the curve's extent at its top), lies under the
  curve: x is the normal. This is 99.88 % of words: one table look-up and a
  multiplication (:func:`normal_fast`, which the lane kernel runs in its vector loop);
* otherwise (:func:`normal_slow`) a further word decides: in box i ≥ 1 a height
  uniform across the box, kept if under the curve (the wedge); in the base box, with
  probability tail(r)/((X_0 − r)·f(r)), a value from the tail beyond r by
  Marsaglia's exponential method. A rejected point starts again with the next word.

Exactness. Every box covers the curve's part in its height range and the boxes have
equal area, so the accepted points are distributed as f exactly; the only
approximation is that F is rounded to doubles, which leaves the box areas equal to
~10⁻¹² (tested). X_i is rounded up and W_i down to doubles whose mantissa fits in 20
bits, so both fit into one 64-bit table entry (the top 32 bits of each): the fast
path needs a single gather. The top box reaches above f = 1; its excess is rejected.
"""

from __future__ import annotations

import math
import struct

import numpy as np
from numba import njit

from .vecmath import biased_float, float_of
from .xoshiro import next_word, unit

#: bits of a word that pick the box, and the boxes
ZIG_BITS = 12
ZIG_LAYERS = 1 << ZIG_BITS

_HI = -(1 << 32)  # the top 32 bits of a 64-bit word, as a signed integer mask
_FLAGS = {"cache": True, "nogil": True, "inline": "always", "error_model": "numpy"}


def tail_area(r: float) -> float:
    """∫_r^∞ e^(−x²/2) dx."""
    return math.sqrt(0.5 * math.pi) * math.erfc(r / math.sqrt(2.0))


_DOUBLE = struct.Struct("<d")
_INT64 = struct.Struct("<q")


def _bits(x: float) -> int:
    """The bits of double x, as a signed integer."""
    return _INT64.unpack(_DOUBLE.pack(x))[0]


def _double(b: int) -> float:
    """The double of bits b (a signed 64-bit integer)."""
    return _DOUBLE.unpack(_INT64.pack(b))[0]


def _short(x: float, up: bool) -> float:
    """x > 0 rounded up or down to a double whose bits beyond the top 32 are zero."""
    b = _bits(x)
    t = b & _HI
    if up and t != b:
        t += 1 << 32
    return _double(t)


def _width(y: float) -> float:
    """f⁻¹(y) = √(−2 ln y), 0 < y < 1."""
    return math.sqrt(-2.0 * math.log(y))


def _boxes(n: int, r: float):
    """(X, W, F, area) of n boxes with base edge r (a short double), or None where they
    reach f = 1 before the last box (r too small)."""
    f1 = math.exp(-0.5 * r * r)
    x0 = _short((r * f1 + tail_area(r)) / f1 * (1 + 4e-16), up=True)
    area = x0 * f1
    x, w, f = np.zeros(n), np.zeros(n), np.zeros(n + 1)
    x[0], w[0], f[1] = x0, r, f1
    for i in range(1, n):
        # wide enough for the curve at its foot F_i (rounded up, with a margin for the
        # logarithm's last bit); its top follows from the equal area
        x[i] = r if i == 1 else _short(_width(f[i]) * (1 + 4e-16), up=True)
        f[i + 1] = f[i] + area / x[i]
        if f[i + 1] < 1.0:
            w[i] = _short(_width(f[i + 1]) * (1 - 4e-16), up=False)
        elif i < n - 1:
            return None
    return x, w, f, area


def ziggurat_base(n: int) -> float:
    """The base edge r for n boxes: the largest short double whose boxes still reach
    f = 1 (bisection over the short doubles; the smallest excess of the top box)."""
    lo = _bits(2.0) >> 32
    hi = _bits(8.0) >> 32
    while hi - lo > 1:
        mid = (lo + hi) // 2
        res = _boxes(n, _double(mid << 32))
        if res is None or res[2][n] >= 1.0:
            lo = mid
        else:
            hi = mid
    return _double(lo << 32)


def ziggurat_tables(n: int, r: float):
    """(X, W, F, area, T): the boxes of :func:`_boxes` and the packed table T, whose
    entry i holds X_i·2^(ZIG_BITS − 63) in its top 32 bits and W_i in its low 32."""
    res = _boxes(n, r)
    if res is None or res[2][n] < 1.0:
        raise ValueError(f"base edge {r} does not close {n} boxes")
    x, w, f, area = res
    xs = (x * 2.0 ** (ZIG_BITS - 63)).view(np.int64)
    t = (xs & _HI) | (w.view(np.int64) >> 32)
    return x, w, f, area, t


#: the base edge, ``ziggurat_base(ZIG_LAYERS)`` (tested; a constant, so that import does
#: not run the bisection)
ZIG_R = 4.385944366455078
ZIG_X, ZIG_W, ZIG_F, ZIG_AREA, ZIG_T = ziggurat_tables(ZIG_LAYERS, ZIG_R)
#: the base box's part beyond r, and the tail's area it stands for
ZIG_TAIL_BOX = (ZIG_X[0] - ZIG_R) * ZIG_F[1]
ZIG_TAIL = tail_area(ZIG_R)
_MASK = np.uint64(ZIG_LAYERS - 1)
_HI64 = np.int64(_HI)
_I32 = np.int64(32)
_SIGN = np.uint64(1 << 63)
_SHIFT = np.uint64(ZIG_BITS)
_MAGIC = 1.5 * 2.0**52


@njit(**_FLAGS)
def _signed_top(w):
    """float(int64(w) >> ZIG_BITS), exactly, without an integer-to-float conversion:
    the signed 52-bit value v plus 2⁵¹ is the unsigned (w ^ 2⁶³) >> ZIG_BITS, which
    :func:`~horolab.engine.vecmath.biased_float` makes 2⁵² + 2⁵¹ + v; the subtraction of
    1.5·2⁵² is exact."""
    return biased_float((w ^ _SIGN) >> _SHIFT) - _MAGIC


@njit(**_FLAGS)
def _point(w):
    """(box, x = u·X_box, inner width W_box) of a word: one table entry."""
    i = np.int64(w & _MASK)
    e = ZIG_T[i]
    x = _signed_top(w) * float_of(e & _HI64)
    return i, x, float_of(e << _I32)


@njit(**_FLAGS)
def normal_fast(w):
    """The first test, as straight-line code (vectorisable): the standard normal of
    word w, or NaN where the point falls outside its box's inner width."""
    _, x, width = _point(w)
    return x if abs(x) < width else np.nan


@njit(cache=True, nogil=True, error_model="numpy")
def normal_slow(w, s0, s1, s2, s3):
    """The whole draw from word w, taking further words from the generator (s0..s3)
    where the first test fails: (normal, new state)."""
    while True:
        i, x, width = _point(w)
        if abs(x) < width:
            return x, s0, s1, s2, s3
        w1, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
        if i == 0:
            if unit(w1) * ZIG_TAIL_BOX < ZIG_TAIL:
                # the tail beyond r: r + e, e exponential with rate r, kept with
                # probability e^(−e²/2) (Marsaglia 1964)
                while True:
                    w1, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
                    w2, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
                    e = -math.log(1.0 - unit(w1)) / ZIG_R
                    y = -math.log(1.0 - unit(w2))
                    if y + y > e * e:
                        return (-ZIG_R - e if x < 0.0 else ZIG_R + e), s0, s1, s2, s3
        else:
            # the wedge: a height uniform across the box, under the curve?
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
