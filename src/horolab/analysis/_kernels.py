"""Compiled loops of the analysis (numba, cached beside this file on first use).

Each kernel does what a numpy expression in :mod:`.fractal` or :mod:`.hurst` did, with
the same floating-point operations per element (so the same integer box counts, and
sums that differ only in the order of addition); the tests compare them with plain
numpy references. Imported only where a kernel is needed: ``import horolab.analysis``
does not load numba.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def count_segments_merged(
    xs: np.ndarray, ys: np.ndarray, fine: int, tol: float, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Occupied boxes of the polyline at levels ``fine, fine - 1, ..., 0`` into ``out``.

    ``xs`` ascending in [0, 1] with ``xs[0] = 0``; ``ys`` in [0, 1]. The points' extremes
    per column and the polyline's value at each inner column boundary (from the left)
    are found once at level ``fine`` and merged pairwise toward coarse levels, as
    ``fractal._count_segments`` does.
    """
    n = xs.size
    side = 1 << fine
    pmin = np.full(side, np.inf)
    pmax = np.full(side, -np.inf)
    for i in range(n):
        c = min(np.int64(np.floor(xs[i] * side)), side - 1)
        if ys[i] < pmin[c]:
            pmin[c] = ys[i]
        if ys[i] > pmax[c]:
            pmax[c] = ys[i]
    # the polyline at b = j / side, j = 1 .. side - 1, approached from the left: the
    # segment ending at the first point at or right of b (np.searchsorted, side="left")
    yb = np.empty(max(side - 1, 0))
    i = 0
    for j in range(1, side):
        b = j / side
        while i < n - 1 and xs[i] < b:
            i += 1
        x0 = xs[i - 1]
        x1 = xs[i]
        y0 = ys[i - 1]
        y1 = ys[i]
        yb[j - 1] = y0 + (y1 - y0) * ((b - x0) / (x1 - x0))
    for k in range(fine, -1, -1):
        sk = 1 << k
        step = 1 << (fine - k)
        total = 0
        for c in range(sk):
            if np.isfinite(pmin[c]):
                lo = min(np.int64(np.floor(pmin[c] * sk)), sk - 1)
                hi = min(np.int64(np.floor(pmax[c] * sk)), sk - 1)
            else:
                lo = sk
                hi = -1
            if c >= 1:  # left edge: attained by this column
                at = min(np.int64(np.floor(yb[c * step - 1] * sk + tol)), sk - 1)
                lo = min(lo, at)
                hi = max(hi, at)
            if c <= sk - 2:  # right edge: approached from inside, not attained
                v = yb[(c + 1) * step - 1] * sk
                at = min(np.int64(np.floor(v + tol)), sk - 1)
                below = min(max(np.int64(np.ceil(v - tol)) - 1, 0), sk - 1)
                lo = min(lo, at)
                hi = max(hi, below)
            total += hi - lo + 1
        out[k] = total
        if k:
            for c in range(sk // 2):
                pmin[c] = min(pmin[2 * c], pmin[2 * c + 1])
                pmax[c] = max(pmax[2 * c], pmax[2 * c + 1])


@njit(cache=True, nogil=True)
def _dot4(a: np.ndarray, b: np.ndarray, lo: int, n: int) -> float:  # pragma: no cover
    """``sum(a[lo:lo+n] * b[:n])`` in four interleaved partial sums (a fixed order, so
    the same result on every run, and four times the speed of one running sum)."""
    s0 = s1 = s2 = s3 = 0.0
    m = n - n % 4
    for j in range(0, m, 4):
        s0 += a[lo + j] * b[j]
        s1 += a[lo + j + 1] * b[j + 1]
        s2 += a[lo + j + 2] * b[j + 2]
        s3 += a[lo + j + 3] * b[j + 3]
    for j in range(m, n):
        s0 += a[lo + j] * b[j]
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, nogil=True)
def dfa_fluctuation(profile: np.ndarray, s: int, qt: np.ndarray) -> float:  # pragma: no cover
    """DFA's ``F(s)``: the root-mean-square residual of the profile about a polynomial
    fitted in each window of ``s`` samples (windows from the start and from the end);
    ``qt``: an orthonormal basis of the polynomials, one row per polynomial
    (``(order + 1) x s``)."""
    n = profile.size
    nw = n // s
    p = qt.shape[0]
    d = np.empty(s)
    ones = np.ones(s)
    total = 0.0
    for w in range(2 * nw):
        start = w * s if w < nw else n - nw * s + (w - nw) * s
        mean = _dot4(profile, ones, start, s) / s
        for j in range(s):
            d[j] = profile[start + j] - mean
        ss = _dot4(d, d, 0, s)
        pp = 0.0
        for c in range(p):
            pr = _dot4(d, qt[c], 0, s)
            pp += pr * pr
        total += ss - pp
    return np.sqrt(max(total / (2 * nw) / s, 0.0))


@njit(cache=True, nogil=True)
def rescaled_range(x: np.ndarray, w: int) -> float:  # pragma: no cover - compiled
    """Mean rescaled range over the ``len(x) // w`` windows of ``w`` samples that have a
    non-zero standard deviation (NaN when none has)."""
    nw = x.size // w
    dev = np.empty(w)
    total = 0.0
    count = 0
    for k in range(nw):
        start = k * w
        acc = 0.0
        for j in range(w):
            acc += x[start + j]
        mean = acc / w
        corr = 0.0  # one refinement: the window mean as accurate as numpy's pairwise one
        for j in range(w):
            corr += x[start + j] - mean
        mean += corr / w
        z = 0.0
        zmax = -np.inf
        zmin = np.inf
        dsum = 0.0
        for j in range(w):
            dev[j] = x[start + j] - mean
            dsum += dev[j]
            z += dev[j]
            zmax = max(zmax, z)
            zmin = min(zmin, z)
        dmean = dsum / w
        var = 0.0
        for j in range(w):
            e = dev[j] - dmean
            var += e * e
        sd = np.sqrt(var / w)
        if sd > 0:
            total += (max(zmax, 0.0) - min(zmin, 0.0)) / sd
            count += 1
    return total / count if count else np.nan
