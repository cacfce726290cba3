"""The paper's method (Section III): a fixed threshold, time between peaks, ±5 % rule.

    "The period is calculated by separating the peaks from the background using fixed
    threshold and calculating the time between peaks. The threshold is fitted to
    ensure a good compromise between the fraction of captured peaks and false signals
    due to the background noise. Any outliers (periods that differ from the mean by
    more than 5 %) … are discarded."

How horolab reads it (the paper leaves these open; docs/model.md, C11):

* the signal is used as recorded (no filter); a **peak** is a run of samples above the
  threshold, runs closer than a hold-off (40 ms) being one peak, timed at its highest
  sample (so to the nearest sample);
* peaks alternate between the two pallets, so the **period** is the time between every
  other peak (same side), and the side of a peak is the parity of its number, +1 for
  the parity with the higher median peak — a missed or false peak is not noticed;
* the **threshold** is chosen from a scan of 96 levels (24 per decade from twice the
  noise RMS): for each, the same-side periods within 5 % of their median count as
  captured and the others as false, and the level with the most captured minus false
  wins (the middle of the best ones on ties). A fixed ``threshold`` may be given.
* the 5 % rule is applied once, against the mean of all periods of the table's side.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..errors import HorolabError
from ..progress import progress_bar
from .beats import PeriodTable, make_beat_table
from .detect_robust import Detection, check_not_silent
from .dsp import robust_sigma
from .read import Excerpt, Span, iter_blocks, read_frames


@dataclass(frozen=True)
class PaperSettings:
    """Settings of the paper's method.

    Attributes
    ----------
    threshold : fixed threshold (full scale); None chooses it as described above.
    holdoff_s : runs above the threshold closer than this are one peak, s.
    outlier_fraction : periods further than this fraction from the mean are discarded.
    levels : number of threshold levels scanned.
    levels_per_decade : their spacing.
    block_s : length of the blocks the file is read in, s.
    """

    threshold: float | None = None
    holdoff_s: float = 0.04
    outlier_fraction: float = 0.05
    levels: int = 96
    levels_per_decade: int = 24
    block_s: float = 10.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Grouper:
    """Peaks above one threshold, gathered block by block (a run may cross blocks)."""

    def __init__(self, threshold: float, holdoff: int):
        self.threshold = threshold
        self.holdoff = holdoff
        self.open: tuple[int, float, int] | None = None  # (argmax, max, last index)
        self.pos: list[np.ndarray] = []
        self.height: list[np.ndarray] = []

    def feed(self, idx: np.ndarray, val: np.ndarray) -> None:
        """Add the samples ``idx`` (sorted, after those fed before) with values ``val``."""
        m = val >= self.threshold
        ii, vv = idx[m], val[m]
        if ii.size == 0:
            return
        brk = np.flatnonzero(np.diff(ii) > self.holdoff) + 1
        starts = np.concatenate([[0], brk])
        ends = np.concatenate([brk, [ii.size]])
        gid = np.repeat(np.arange(starts.size), ends - starts)
        order = np.lexsort((-vv, gid))
        first = order[starts]
        pos, hgt, last = ii[first], vv[first], ii[ends - 1]
        if self.open is not None:
            am, mx, prev_last = self.open
            if ii[0] - prev_last <= self.holdoff:  # the open peak continues
                if mx >= hgt[0]:
                    pos[0], hgt[0] = am, mx
            else:
                self.pos.append(np.array([am]))
                self.height.append(np.array([mx]))
        self.open = (int(pos[-1]), float(hgt[-1]), int(last[-1]))
        self.pos.append(pos[:-1])
        self.height.append(hgt[:-1])

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        if self.open is not None:
            self.pos.append(np.array([self.open[0]]))
            self.height.append(np.array([self.open[1]]))
            self.open = None
        if not self.pos:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        return np.concatenate(self.pos).astype(np.int64), np.concatenate(self.height)


def peaks_above(x: np.ndarray, threshold: float, holdoff: int) -> tuple[np.ndarray, np.ndarray]:
    """Peaks of ``x`` above ``threshold`` (whole array at once: the reference for the tests)."""
    idx = np.flatnonzero(x >= threshold)
    if idx.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    pos, hgt = [], []
    start = 0
    for k in range(1, idx.size + 1):
        if k == idx.size or idx[k] - idx[k - 1] > holdoff:
            run = idx[start:k]
            j = run[np.argmax(x[run])]
            pos.append(j)
            hgt.append(x[j])
            start = k
    return np.asarray(pos, dtype=np.int64), np.asarray(hgt, dtype=np.float64)


def _score(pos: np.ndarray, fraction: float) -> tuple[int, int]:
    """(captured, false): same-side periods within ``fraction`` of their median, and the rest."""
    if pos.size < 3:
        return 0, 0
    p = (pos[2:] - pos[:-2]).astype(np.float64)
    med = float(np.median(p))
    good = int(np.sum(np.abs(p - med) <= fraction * med))
    return good, int(p.size - good)


def detect_paper(
    span: Span,
    settings: PaperSettings | None = None,
    nominal_period_s: float | None = None,
    progress: bool | None = None,
) -> Detection:
    """Run the paper's method on ``span``; see the module docstring."""
    st = settings or PaperSettings()
    fs = span.sample_rate_hz
    holdoff = max(int(round(st.holdoff_s * fs)), 1)
    block = max(int(round(st.block_s * fs)), 1)
    first = read_frames(span, span.start, min(span.stop, span.start + block))
    sigma = robust_sigma(first)
    if sigma <= 0:
        sigma = float(np.std(first)) or 1e-5
    if st.threshold is not None:
        if not (math.isfinite(st.threshold) and st.threshold > 0):
            raise HorolabError(f"threshold = {st.threshold} must be a number > 0")
        levels = np.array([float(st.threshold)])
    else:
        levels = 2.0 * sigma * 10.0 ** (np.arange(st.levels) / st.levels_per_decade)
    groups = [_Grouper(float(v), holdoff) for v in levels]
    max_abs, ss = 0.0, 0.0
    with progress_bar(span.duration_s, "listen: peaks", " s", enabled=progress) as bar:
        for b in iter_blocks(span, block, 0):
            x = b.data
            if x.size:
                max_abs = max(max_abs, float(np.max(np.abs(x))))
                ss += float(np.dot(x, x))
            sel = np.flatnonzero(x >= levels[0])
            idx, val = sel + b.data_start, x[sel]
            for g in groups:
                g.feed(idx, val)
            bar.update(x.size / fs)
    check_not_silent(span.info.path, max_abs, math.sqrt(ss / max(span.frames, 1)))
    found = [g.finish() for g in groups]
    scan = []
    for v, (pos, _h) in zip(levels, found, strict=True):
        good, bad = _score(pos, st.outlier_fraction)
        scan.append(
            {
                "threshold": float(v),
                "peaks": int(pos.size),
                "captured": good,
                "false": bad,
                "score": good - bad,
            }
        )
    scores = np.array([s["score"] for s in scan])
    best = np.flatnonzero(scores == scores.max())
    k = int(best[best.size // 2])
    pos, hgt = found[k]
    threshold = float(levels[k])
    captured, false = scan[k]["captured"], scan[k]["false"]
    if pos.size < 6 or captured < 5 or captured < 0.3 * (captured + false):
        raise HorolabError(
            "no detectable beat: no threshold separates regular peaks from the background"
        )
    t = pos / fs
    # lag 2 (peaks alternate sides) unless a given nominal period says every peak is one
    lag = 2
    if nominal_period_s is not None and t.size > 2:
        m1 = float(np.median(np.diff(t)))
        m2 = float(np.median(t[2:] - t[:-2]))
        if abs(math.log(m1 / nominal_period_s)) < abs(math.log(m2 / nominal_period_s)):
            lag = 1
    number = np.arange(t.size) * (2 // lag)
    if lag == 2:
        loud = 0 if np.median(hgt[0::2]) >= np.median(hgt[1::2]) else 1
        sides = np.where(np.arange(t.size) % 2 == loud, 1, -1)
    else:
        loud = 0
        sides = np.ones(t.size, dtype=np.int64)
    # periods of the table's side, the 5 % rule against their mean
    start_idx = np.flatnonzero(sides[: t.size - lag] == 1)
    per = t[start_idx + lag] - t[start_idx]
    keep = np.abs(per - per.mean()) <= st.outlier_fraction * per.mean() if per.size else per
    used = np.zeros(t.size, dtype=bool)
    all_start = np.arange(t.size - lag)
    all_per = t[all_start + lag] - t[all_start]
    all_keep = np.abs(all_per - all_per.mean()) <= st.outlier_fraction * all_per.mean()
    used[all_start[all_keep]] = True
    used[all_start[all_keep] + lag] = True
    if int(keep.sum()) < 3:
        raise HorolabError(
            f"no detectable beat: at the threshold chosen ({threshold:.3g}) fewer than three "
            "periods lie within 5 % of their mean"
        )
    beats = make_beat_table(t, sides, number, hgt / threshold, hgt, ~used)
    periods = PeriodTable(
        start_s=t[start_idx][keep],
        period_s=per[keep],
        side=np.ones(int(keep.sum()), dtype=np.int64),
        quality=np.minimum(hgt[start_idx], hgt[start_idx + lag])[keep] / threshold,
    )
    # the paper does not count missed beats; estimate them from the long gaps
    step = float(np.median(np.diff(t)))
    beat = step if lag == 2 else 0.5 * step
    gaps = np.diff(t) / step
    missed = int(np.sum(np.round(gaps[gaps > 1.5]) - 1)) * (2 // lag)
    excerpt = _excerpt(span, float(t[0]), beat)
    diag = {
        "threshold": threshold,
        "threshold_sigma_units": threshold / sigma,
        "noise_rms_estimate": sigma,
        "holdoff_s": st.holdoff_s,
        "peaks": int(t.size),
        "lag": lag,
        "periods_total": int(per.size),
        "periods_rejected": int(per.size - keep.sum()),
        "threshold_scan": scan,
        "peak_dbfs": 20 * math.log10(max_abs),
    }
    return Detection(
        beats=beats, beats_missed=missed, diagnostics=diag, excerpt=excerpt, periods=periods
    )


def _excerpt(span: Span, first_beat_s: float, beat_s: float) -> Excerpt:
    fs = span.sample_rate_hz
    a = max(int((first_beat_s - 0.3 * beat_s) * fs), span.start)
    b = min(int((first_beat_s + min(5.7 * beat_s, 8.0)) * fs), span.stop)
    return Excerpt(a / fs, fs, read_frames(span, a, b).astype(np.float32))
