"""N against ΔS: accuracy per run, and the paper's regions 1, 2, 3 found from data.

* region 1: the escapement does not advance (no steady state above α_r, no ticks);
* region 2 and 3: among the running clocks, log N against log ΔS is fitted by one
  line and by two lines with a breakpoint (every split with at least three points a
  side); if the two-line fit is better at the 1 % level, region 3 starts at the
  breakpoint. Because the breakpoint is the best of many, its significance is the
  sup-F test with a residual-bootstrap null (:func:`breakpoint_test`), not a plain F
  test. The slope of region 2 is the fitted log–log slope (1 = linear).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis import accuracy
from .common import loglog_fit


@dataclass(frozen=True)
class Curve:
    """One N(ΔS) curve: per-run values, in torque order."""

    torque_Nm: np.ndarray
    entropy_J_per_K: np.ndarray
    entropy_paper_J_per_K: np.ndarray
    accuracy_N: np.ndarray
    accuracy_N_stderr: np.ndarray
    amplitude_rad: np.ndarray
    counting: np.ndarray


def curve(torques: np.ndarray, runs) -> Curve:
    n, se, s, sp, amp, ok = [], [], [], [], [], []
    for r in runs:
        good = bool(
            r.summary["counts_time"]
            and r.summary["completed"]
            and r.summary.get("sustained", True)
            and r.summary["periods"] >= 4
        )
        ok.append(good)
        s.append(r.summary["entropy_per_period_J_per_K"])
        sp.append(r.summary["entropy_paper_per_period_J_per_K"])
        amp.append(r.summary["mean_amplitude_rad"])
        if good:
            a = accuracy(r.periods["period_s"])
            n.append(a.accuracy_N)
            se.append(a.accuracy_N_stderr)
        else:
            n.append(math.nan)
            se.append(math.nan)
    f = np.asarray
    return Curve(
        f(torques, float),
        f(s, float),
        f(sp, float),
        f(n, float),
        f(se, float),
        f(amp, float),
        f(ok, bool),
    )


#: Bootstrap draws of the breakpoint test (fixed seed: the test is a function of the data).
BOOTSTRAP = 1999


def _sse_line(x: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Residual sum of squares of a straight-line fit, for each row of ``ys``."""
    xc = x - x.mean()
    yc = ys - ys.mean(axis=-1, keepdims=True)
    sxx = float(xc @ xc)
    sxy = yc @ xc
    return np.sum(yc * yc, axis=-1) - sxy * sxy / sxx


def sup_f(x: np.ndarray, ys: np.ndarray, min_side: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The largest F statistic of a two-line fit over every split, per row of ``ys``.

    ``F = ((SSE1 − SSE2)/2) / (SSE2/(n − 4))``; splits keep ``min_side`` points a side.
    Returns the sup-F values and the split index where each is reached.
    """
    ys = np.atleast_2d(ys)
    n = x.size
    sse1 = _sse_line(x, ys)
    splits = range(min_side, n - min_side + 1)
    sse2 = np.stack([_sse_line(x[:j], ys[:, :j]) + _sse_line(x[j:], ys[:, j:]) for j in splits])
    best = np.argmin(sse2, axis=0)
    s2 = np.maximum(sse2[best, np.arange(ys.shape[0])], 1e-300)
    f = ((sse1 - s2) / 2) / (s2 / (n - 4))
    return f, best + min_side


def breakpoint_test(x: np.ndarray, y: np.ndarray, min_side: int = 3, seed: int = 0) -> dict:
    """Is a broken line better than one line? The sup-F test with a bootstrap null.

    Picking the best of many breakpoints and then applying a plain F test rejects a
    straight line far too often. Here the null distribution of sup-F is drawn by a
    residual bootstrap of the one-line fit (residuals resampled with replacement), so
    the p-value accounts for the search over breakpoints.
    """
    f, j = sup_f(x, y[None, :], min_side)
    a = np.vstack([x, np.ones_like(x)]).T
    coef = np.linalg.lstsq(a, y, rcond=None)[0]
    fit = a @ coef
    resid = y - fit
    rng = np.random.default_rng(seed)
    draws = fit + rng.choice(resid, size=(BOOTSTRAP, x.size), replace=True)
    f_null, _ = sup_f(x, draws, min_side)
    p = (1 + int(np.sum(f_null >= f[0]))) / (BOOTSTRAP + 1)
    return {"sup_f": float(f[0]), "split": int(j[0]), "p_value": float(p)}


def regions(c: Curve, min_side: int = 3, alpha: float = 0.01) -> dict:
    """Region boundaries (in ΔS, J/K) and the slopes of regions 2 and 3."""
    idx = np.flatnonzero(c.counting & np.isfinite(c.accuracy_N) & (c.accuracy_N > 0))
    out: dict = {"running_points": int(idx.size)}
    stopped = np.flatnonzero(~c.counting)
    if stopped.size and idx.size:
        below = stopped[stopped < idx[0]]
        out["region1_end_J_per_K"] = (
            float(math.sqrt(c.entropy_J_per_K[below[-1]] * c.entropy_J_per_K[idx[0]]))
            if below.size and c.entropy_J_per_K[below[-1]] > 0
            else float(c.entropy_J_per_K[idx[0]])
        )
        out["region1_torque_below_Nm"] = float(c.torque_Nm[idx[0]])
    else:
        out["region1_end_J_per_K"] = None
    if idx.size < 2 * min_side:
        slope, se, _ = loglog_fit(c.entropy_J_per_K[idx], c.accuracy_N[idx])
        out.update(
            region2=[float(c.entropy_J_per_K[idx].min()), float(c.entropy_J_per_K[idx].max())]
            if idx.size
            else None,
            slope_loglog=slope,
            slope_loglog_stderr=se,
            region3_start_J_per_K=None,
            region3_slope_loglog=None,
            breakpoint_p_value=None,
            region2_points=int(idx.size),
        )
        return out
    x = np.log10(c.entropy_J_per_K[idx])
    y = np.log10(c.accuracy_N[idx])
    test = breakpoint_test(x, y, min_side=min_side)
    j, p = test["split"], test["p_value"]
    two = p < alpha
    r2 = idx[:j] if two else idx
    slope, se, _ = loglog_fit(c.entropy_J_per_K[r2], c.accuracy_N[r2])
    out.update(
        region2=[float(c.entropy_J_per_K[r2].min()), float(c.entropy_J_per_K[r2].max())],
        slope_loglog=slope,
        slope_loglog_stderr=se,
        breakpoint_sup_f=test["sup_f"],
        breakpoint_p_value=p,
        breakpoint_test=f"sup-F over splits, residual bootstrap ({BOOTSTRAP} draws)",
        region2_points=int(r2.size),
        region3_start_J_per_K=(
            float(math.sqrt(c.entropy_J_per_K[idx[j - 1]] * c.entropy_J_per_K[idx[j]]))
            if two
            else None
        ),
    )
    if two:
        s3, se3, _ = loglog_fit(c.entropy_J_per_K[idx[j:]], c.accuracy_N[idx[j:]])
        out.update(
            region3_slope_loglog=s3,
            region3_slope_loglog_stderr=se3,
            peak_N_region2=float(np.max(c.accuracy_N[r2])),
        )
    else:
        out.update(region3_slope_loglog=None, peak_N_region2=float(np.max(c.accuracy_N[r2])))
    return out


def ratio_at_equal_entropy(a: Curve, b: Curve, ra: dict, rb: dict) -> float | None:
    """Median of N_a/N_b over the ΔS where both are in region 2 (log interpolation)."""
    if not ra.get("region2") or not rb.get("region2"):
        return None
    lo = max(ra["region2"][0], rb["region2"][0])
    hi = min(ra["region2"][1], rb["region2"][1])
    if not lo < hi:
        return None
    grid = np.geomspace(lo, hi, 9)

    def interp(c: Curve, r: dict) -> np.ndarray:
        m = (
            c.counting
            & (c.entropy_J_per_K >= r["region2"][0])
            & (c.entropy_J_per_K <= r["region2"][1])
        )
        return 10 ** np.interp(
            np.log10(grid), np.log10(c.entropy_J_per_K[m]), np.log10(c.accuracy_N[m])
        )

    return float(np.median(interp(a, ra) / interp(b, rb)))
