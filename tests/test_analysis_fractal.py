"""Box counting, D vs length and Higuchi's dimension: oracles and Monte Carlo references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fbm import FBM

from horolab.analysis import (
    box_counting,
    dimension_vs_length,
    fractional_brownian_motion,
    higuchi_dimension,
    sierpinski_points,
)
from horolab.errors import HorolabError

# --- a slow, obviously correct reference (one box at a time, plain Python) -----------


def _scaled(v):
    v = np.asarray(v, dtype=float)
    span = v.max() - v.min()
    return np.zeros_like(v) if span == 0 else np.clip((v - v.min()) / span, 0.0, 1.0)


def naive_points(t, y, k):
    """Boxes [i/2^k, (i+1)/2^k) (the last one closed) holding at least one point."""
    s = 2**k
    x, yy = _scaled(t), _scaled(y)

    def idx(v):
        return max(0, min(math.floor(v * s), s - 1))

    return len({(idx(a), idx(b)) for a, b in zip(x, yy, strict=True)})


TOL = 1e-9  # an interpolated crossing this close (in box units) to a grid line is on it


def naive_segments(t, y, k):
    """Boxes crossed by the polyline, one segment and one column at a time.

    Data points use plain floor; values interpolated at column boundaries are snapped to
    a grid line within TOL. A segment's value at a column's right edge belongs to the
    next column, so there it only bounds the rows from outside (half-open boxes).
    """
    s = 2**k
    x, yy = _scaled(t), _scaled(y)

    def clip(r):
        return max(0, min(r, s - 1))

    def row(v, exact):
        return clip(math.floor(v * s) if exact else math.floor(v * s + TOL))

    boxes = {(row(a, True), row(b, True)) for a, b in zip(x, yy, strict=True)}
    for i in range(len(x) - 1):
        x0, x1, y0, y1 = x[i], x[i + 1], yy[i], yy[i + 1]
        if x1 == x0:
            c = row(x0, True)
            boxes |= {(c, r) for r in range(row(min(y0, y1), True), row(max(y0, y1), True) + 1)}
            continue
        for c in range(row(x0, True), row(x1, True) + 1):
            xa, xb = max(x0, c / s), min(x1, (c + 1) / s)
            if xb <= xa:
                continue
            ya = y0 if xa == x0 else y0 + (y1 - y0) * (xa - x0) / (x1 - x0)
            yb = y1 if xb == x1 else y0 + (y1 - y0) * (xb - x0) / (x1 - x0)
            a_exact = xa == x0
            # b_end: the segment's end point lies in this column (not on its right edge)
            b_end = xb == x1 and (x1 < (c + 1) / s or c == s - 1)
            if ya <= yb:
                lo = row(ya, a_exact)
                hi = row(yb, True) if b_end else clip(math.ceil(yb * s - TOL) - 1)
            else:
                lo = row(yb, True) if b_end else row(yb, False)
                hi = row(ya, a_exact)
            boxes |= {(c, r) for r in range(lo, max(lo, hi) + 1)}
    return len(boxes)


def test_fast_counts_equal_the_naive_reference():
    rng = np.random.default_rng(0)
    for trial in range(90):
        n = int(rng.integers(4, 120))
        t = np.sort(rng.uniform(0, 10, n)) if trial % 2 else np.arange(n, dtype=float)
        if trial % 3 == 0:
            t = np.sort(rng.integers(0, 20, n)).astype(float)  # repeated t: vertical segments
        y = np.cumsum(rng.standard_normal(n))
        if trial % 5 == 0:
            y = np.round(y)  # quantised data: many values exactly on grid lines
        for cover, naive in (("points", naive_points), ("segments", naive_segments)):
            bc = box_counting(t, y, cover=cover)
            assert bc.n_occupied.tolist() == [naive(t, y, int(k)) for k in bc.k], (trial, cover)


def test_occupied_boxes_match_the_counts_and_segments_cover_the_points():
    rng = np.random.default_rng(1)
    t = np.arange(300.0)
    y = np.cumsum(rng.standard_normal(300))
    seg = box_counting(t, y, cover="segments")
    pts = box_counting(t, y, cover="points")
    for k in range(0, 9):
        bs, bp = seg.occupied_boxes(k), pts.occupied_boxes(k)
        assert len(bs) == seg.n_occupied[k] and len(bp) == pts.n_occupied[k]
        assert len({tuple(b) for b in bs}) == len(bs)
        assert {tuple(b) for b in bp} <= {tuple(b) for b in bs}
        assert bs.min() >= 0 and bs.max() < 2**k
    rect = seg.boxes_in_data_units(3)
    assert np.allclose(rect[:, 2], 299.0 / 8) and np.all(rect[:, 0] >= 0)


@pytest.mark.parametrize("cover", ["segments", "points"])
def test_straight_line_has_dimension_one(cover):
    t = np.linspace(0.0, 3.0, 2049)
    bc = box_counting(t, 5.0 * t - 2.0, cover=cover)
    assert bc.dimension == pytest.approx(1.0, abs=1e-12)
    # a horizontal line (zero range in y) too
    assert box_counting(t, np.ones_like(t), cover=cover).dimension == pytest.approx(1.0, abs=1e-12)


def test_filled_square_has_dimension_two():
    # 2^16 uniform points: at the last fitted level (4^6 boxes, 16 points per box on
    # average) a box is empty with probability e^-16, so D = 2 - O(1e-7); 0.01 is slack
    # for the binomial scatter of the counts (relative 1e-3 or less at every level).
    rng = np.random.default_rng(2)
    x, y = rng.random(2**16), rng.random(2**16)
    bc = box_counting(x, y, cover="points")
    assert bc.k_max == 6
    assert bc.dimension == pytest.approx(2.0, abs=0.01)


def test_sierpinski_has_dimension_log3_over_log2():
    x, y = sierpinski_points(8)
    bc = box_counting(x, y, cover="points")
    assert bc.n_occupied[:9].tolist() == [3**k for k in range(9)]
    assert bc.dimension == pytest.approx(math.log(3) / math.log(2), abs=1e-12)
    explicit = box_counting(x, y, k_min=0, k_max=8, cover="points")
    assert explicit.dimension == pytest.approx(math.log2(3), abs=1e-12)


# Reference means of the default segment count on fBm with n = 4096 periods (4097
# points, k = 1..12), measured offline with horolab's Davies-Harte generator over 400
# realisations: (mean, standard deviation of one realisation). Asymptotically D = 2 - H;
# a correct count at this length gives less (see the module docstring of fractal.py).
BOX_FBM_4096 = {
    0.3: (1.5385, 0.0190),
    0.5: (1.3858, 0.0272),
    0.7: (1.2278, 0.0377),
    0.9: (1.0950, 0.0389),
}
# Higuchi (k_max 16) on the same series: nearly unbiased for 2 - H.
HIGUCHI_FBM_4096 = {
    0.3: (1.7007, 0.0108),
    0.5: (1.5002, 0.0141),
    0.7: (1.3005, 0.0168),
    0.9: (1.1058, 0.0324),
}


@pytest.mark.parametrize("hurst", [0.3, 0.5, 0.7, 0.9])
def test_box_and_higuchi_on_fbm_from_an_independent_generator(hurst):
    n, reps = 4096, 24
    np.random.seed(1000 + int(hurst * 10))  # noqa: NPY002 - fbm draws from the global RNG
    t = np.arange(n + 1.0)
    box, hig = [], []
    for _ in range(reps):
        y = np.concatenate([[0.0], np.cumsum(FBM(n, hurst, length=n).fgn())])
        box.append(box_counting(t, y).dimension)
        hig.append(higuchi_dimension(y).dimension)
    for values, (mean, sd) in ((box, BOX_FBM_4096[hurst]), (hig, HIGUCHI_FBM_4096[hurst])):
        # 4 sigma of the difference of two Monte Carlo means (24 here, 400 offline)
        tol = 4.0 * math.sqrt(sd**2 / reps + sd**2 / 400)
        assert np.mean(values) == pytest.approx(mean, abs=tol)
    # Higuchi agrees with D = 2 - H within its measured bias (< 0.006) and 4 sigma
    assert np.mean(hig) == pytest.approx(
        2.0 - hurst, abs=0.006 + 4 * HIGUCHI_FBM_4096[hurst][1] / math.sqrt(reps)
    )


def test_higuchi_of_a_line_is_one_and_of_brownian_motion_about_1_5():
    assert higuchi_dimension(np.linspace(0, 1, 1000) * 7).dimension == pytest.approx(1.0, abs=1e-9)
    rng = np.random.default_rng(5)
    d = higuchi_dimension(fractional_brownian_motion(2**16, 0.5, rng)).dimension
    # one realisation: spread ~0.014 at n = 4096, smaller at 2^16; 4 sigma of the former
    assert d == pytest.approx(1.5, abs=0.056)


def test_dimension_vs_length():
    rng = np.random.default_rng(3)
    n = 2048
    t = np.arange(n + 1.0)
    y = fractional_brownian_motion(n, 0.5, rng)
    dvl = dimension_vs_length(t, y)
    assert dvl.lengths.tolist() == [4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048]
    assert dvl.dimension_mean[-1] == pytest.approx(box_counting(t, y).dimension)
    assert dvl.n_windows[0] == 16 and dvl.n_windows[-1] == 1
    assert np.all(dvl.dimension_std[:-1] > 0)
    pre = dimension_vs_length(t, y, lengths=[10, 100], method="prefix")
    assert pre.dimension_mean[1] == pytest.approx(box_counting(t[:101], y[:101]).dimension)
    line = dimension_vs_length(t, 0.5 * t)
    assert np.allclose(line.dimension_mean, 1.0)


def test_box_counting_rejects_bad_input():
    t = np.arange(10.0)
    with pytest.raises(HorolabError, match="non-decreasing"):
        box_counting(t[::-1], t)
    with pytest.raises(HorolabError, match="at least 4"):
        box_counting(t[:3], t[:3])
    with pytest.raises(HorolabError, match="NaN"):
        box_counting(t, np.where(t == 4, np.nan, t))
    with pytest.raises(HorolabError, match="k_max"):
        box_counting(t, t, k_min=3, k_max=2)
    with pytest.raises(HorolabError, match="zero range"):
        box_counting(np.ones(10), t, cover="points")
    with pytest.raises(HorolabError, match="lengths"):
        dimension_vs_length(t, t, lengths=[2])
    with pytest.raises(HorolabError, match="k_max"):
        higuchi_dimension(t, k_max=50)


def test_compiled_segment_count_equals_the_numpy_one():
    # the compiled pass does the numpy version's floating-point operations element by
    # element: the counts are the same integers, on long and awkward records too
    from horolab.analysis.fractal import _count_segments, _count_segments_numpy, _scale

    rng = np.random.default_rng(4)
    for trial in range(40):
        n = int(rng.integers(4, 5000)) if trial < 36 else 2**17 + int(rng.integers(0, 99))
        t = np.sort(rng.uniform(0, 10, n)) if trial % 2 else np.arange(n, dtype=float)
        if trial % 3 == 0:
            t = np.sort(rng.integers(0, n // 2 + 2, n)).astype(float)  # vertical segments
        y = np.cumsum(rng.standard_normal(n))
        if trial % 5 == 0:
            y = np.round(y)  # values on grid lines
        xs, ys = _scale(t)[0], _scale(y)[0]
        levels = int(np.floor(np.log2(n - 1))) + 2 + trial % 4
        assert _count_segments(xs, ys, levels).tolist() == (
            _count_segments_numpy(xs, ys, levels).tolist()
        ), trial


def test_fitted_levels_alone_give_the_same_dimension():
    # dimension_vs_length counts only the levels it fits; a level's count does not
    # depend on the finer levels, so the dimension is the same number
    from horolab.analysis.fractal import _box_counting

    rng = np.random.default_rng(6)
    for n in (5, 17, 100, 1025, 3000):
        t = np.cumsum(rng.uniform(0.5, 1.5, n))
        y = np.cumsum(rng.standard_normal(n))
        for k_min in (None, 0, 2):
            full = box_counting(t, y, k_min=k_min)
            part = _box_counting(t, y, k_min, None, "segments", fit_only=True)
            assert part.dimension == full.dimension
            assert part.n_occupied.tolist() == full.n_occupied[: part.k.size].tolist()
