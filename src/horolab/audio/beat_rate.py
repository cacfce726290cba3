"""Finding the beat: onset candidates in the envelope and the beat interval they repeat at.

Works on the coarse envelope (RMS per millisecond frame of the high-passed signal),
block by block, keeping only the candidates. The beat interval is searched for over the whole
range of clocks and watches, 0.1 s (36,000 beats per hour) to 3 s (1,200).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from ..errors import HorolabError
from .dsp import robust_sigma

#: At most this many envelope frames are used to find the beat interval (~17 min at 1 ms).
MAX_ACF_FRAMES = 2**20

#: Length of the windows whose background sets the candidates' threshold, s.
THRESHOLD_WINDOW_S = 2.0


@dataclass(frozen=True)
class Candidates:
    """Local maxima of the envelope that may be ticks.

    Attributes
    ----------
    frame : envelope frame of each candidate (from the start of the analysed span).
    position : absolute sample number of its highest sample.
    amplitude : its envelope value (frame RMS).
    weight : its weight in the search for the beat, ``1 + ln(amplitude/threshold)``
        clipped to [1, 4] (so that neither a louder side nor a knock dominates).
    threshold : the median of the envelope levels candidates had to exceed.
    noise : the median background level of the envelope.
    """

    frame: np.ndarray
    position: np.ndarray
    amplitude: np.ndarray
    weight: np.ndarray
    threshold: float
    noise: float

    def __len__(self) -> int:
        return int(self.frame.size)


def block_candidates(
    env: np.ndarray,
    offset: np.ndarray,
    frame: int,
    first_frame: int,
    start: int,
    frame_s: float,
    k_sigma: float = 4.0,
    min_separation_s: float = 0.01,
) -> dict[str, np.ndarray | float]:
    """Candidates in one block of envelope frames ``first_frame …`` (see :class:`Candidates`).

    The threshold is the median plus ``k_sigma`` robust standard deviations of each
    ``THRESHOLD_WINDOW_S`` of the block (so it follows a background that changes
    through a long recording, and silence before the clock is heard does not lower it
    where it is), and at least 1 % of that window's 99.9th percentile (for recordings
    without noise). Peaks closer
    than ``min_separation_s`` are merged (the highest kept), so a ringing tick counts
    once.
    """
    if env.size == 0:
        z = np.zeros(0)
        return {
            "frame": z.astype(np.int64),
            "position": z,
            "amplitude": z,
            "weight": z,
            "threshold": math.nan,
            "noise": math.nan,
        }
    # the background of each window of the block: a recording that starts (or pauses)
    # in silence must not lower the threshold where the clock is heard, or every faint
    # sound of its beats becomes a candidate of the largest weight
    w = max(int(round(THRESHOLD_WINDOW_S / frame_s)), 1)
    bounds = list(range(0, env.size, w))
    if len(bounds) > 1 and env.size - bounds[-1] < w // 2:
        bounds.pop()  # a short last window joins the one before
    bounds.append(env.size)
    thr = np.empty(env.size)
    meds = []
    for a, b in itertools.pairwise(bounds):
        e = env[a:b]
        med = float(np.median(e))
        top = float(np.quantile(e, 0.999))
        thr[a:b] = max(med + k_sigma * robust_sigma(e), 0.01 * top, 1e-12)
        meds.append(med)
    dist = max(int(round(min_separation_s / frame_s)), 1)
    peaks, props = signal.find_peaks(env, height=thr, distance=dist)
    amp = props["peak_heights"].astype(np.float64)
    return {
        "frame": first_frame + peaks.astype(np.int64),
        "position": (start + (first_frame + peaks.astype(np.int64)) * frame + offset[peaks]).astype(
            np.float64
        ),
        "amplitude": amp,
        "weight": np.clip(1.0 + np.log(amp / thr[peaks]), 1.0, 4.0),
        "threshold": float(np.median(thr)),
        "noise": float(np.median(meds)),
    }


def merge_candidates(blocks: list[dict]) -> Candidates:
    """Join the candidates of consecutive blocks."""

    def cat(key: str, dtype) -> np.ndarray:
        parts = [np.asarray(b[key]) for b in blocks]
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

    thr = [b["threshold"] for b in blocks if math.isfinite(b["threshold"])]
    noise = [b["noise"] for b in blocks if math.isfinite(b["noise"])]
    return Candidates(
        frame=cat("frame", np.int64),
        position=cat("position", np.float64),
        amplitude=cat("amplitude", np.float64),
        weight=cat("weight", np.float64),
        threshold=float(np.median(thr)) if thr else math.nan,
        noise=float(np.median(noise)) if noise else math.nan,
    )


def sparse_autocorrelation(frame: np.ndarray, weight: np.ndarray, max_lag: int) -> np.ndarray:
    """Autocorrelation, up to ``max_lag``, of impulses ``weight`` at sorted ``frame``.

    ``acf[l] = Σ_{i<j, f_j − f_i = l} w_i·w_j`` for ``l ≥ 1`` (``acf[0]`` = Σ w²): the
    pairs are enumerated directly, so memory is that of the impulses, not of the train.
    """
    f = np.asarray(frame, dtype=np.int64)
    w = np.asarray(weight, dtype=np.float64)
    acf = np.zeros(max_lag + 1)
    acf[0] = float(np.dot(w, w))
    for k in range(1, f.size):
        d = f[k:] - f[:-k]
        close = d <= max_lag
        if not close.any():
            break
        acf += np.bincount(d[close], weights=(w[k:] * w[:-k])[close], minlength=max_lag + 1)
    return acf


@dataclass(frozen=True)
class BeatEstimate:
    """The beat interval found in the envelope.

    Attributes
    ----------
    beat_s : coarse beat interval (half the period), s.
    period_s : the period (two beats), s, refined on the same-side peak of the
        autocorrelation.
    confidence : fraction of the onset weight that recurs one beat later (1 = every
        onset has a partner, 0 = none).
    significance : that recurrence against chance coincidences, in standard deviations.
    """

    beat_s: float
    period_s: float
    confidence: float
    significance: float


def estimate_beat(
    cands: Candidates,
    n_frames: int,
    frame_s: float,
    min_beat_s: float,
    max_beat_s: float,
    tolerance: float = 0.03,
    min_confidence: float = 0.2,
    min_significance: float = 5.0,
) -> BeatEstimate:
    """The beat interval at which onsets repeat, from their autocorrelation.

    The onsets form an impulse train (weights growing with the log of their height,
    so a louder side or a knock cannot dominate); its autocorrelation, less the level
    expected from onsets at random, is summed over ±``tolerance`` around each trial lag
    from ``min_beat_s`` to ``2·max_beat_s``.

    1. The best lag is replaced by a half or a third of itself while that still
       explains at least half as much (a clock with unequal ticks correlates as well
       or better at its period as at its beat).
    2. The lag found is either the beat (ticks of both sides equally spaced, or one
       side silent) or the period (a clock out of beat: the two beat intervals differ
       and the half-way peak is split in two). It is the period when somewhere
       between 15 % and 85 % of it the correlation peaks at a quarter of its height
       or more — the other side's ticks, wherever they fall — unless half of it is
       shorter than the shortest beat searched for: then the inner peak is another
       sound of each beat, and the lag is the beat.
    3. The period is refined on its peak.

    A beat counts as detected when at least ``min_confidence`` of the onset weight
    recurs one period later and that is ``min_significance`` standard deviations above
    chance.
    """
    # the span the sounds occupy: chance pairs are counted over it, so that silence
    # before the clock starts (or after it stops) does not pass for a correlation at
    # every short lag
    first = int(cands.frame.min()) if cands.frame.size else 0
    use = (cands.frame >= first) & (cands.frame < first + MAX_ACF_FRAMES)
    f = cands.frame[use] - first
    n = min(int(f.max()) + 1, n_frames - first) if f.size else 0
    if f.size < 4:
        raise HorolabError(
            f"no detectable beat: found {f.size} tick-like sounds, too few to find a beat "
            f"between {min_beat_s:g} s and {max_beat_s:g} s"
        )
    w = cands.weight[use]
    if n < 2 * min_beat_s / frame_s:
        raise HorolabError(
            f"no detectable beat: the recording is too short ({n * frame_s:.2f} s) "
            f"to hold two beats of at least {min_beat_s:g} s"
        )
    max_lag = int(math.ceil(2 * max_beat_s * (1 + tolerance) / frame_s)) + 4
    acf = sparse_autocorrelation(f, w, max_lag)
    lags = np.arange(acf.size)
    pair_rate = (w.size**2 - w.size) / float(n) ** 2  # chance pairs per lag, per overlap frame
    acf = acf - (w.sum() ** 2 - (w * w).sum()) * np.clip(n - lags, 0, None) / float(n) ** 2
    acf[0] = 0.0
    csum = np.concatenate([[0.0], np.cumsum(acf)])
    mean_w2 = float(np.mean(w * w))

    def window(lo_s: float, hi_s: float) -> tuple[float, float]:
        """(sum of the autocorrelation over [lo, hi], its chance standard deviation)."""
        lo = max(int(math.floor(lo_s / frame_s)), 1)
        hi = min(int(math.ceil(hi_s / frame_s)), acf.size - 1)
        if hi < lo:
            return 0.0, math.inf
        ell = np.arange(lo, hi + 1)
        pairs = pair_rate * float(np.sum(np.clip(n - ell, 0, None)))
        return float(csum[hi + 1] - csum[lo]), mean_w2 * math.sqrt(max(pairs, 1.0))

    smooth = np.convolve(acf, np.ones(3) / 3, mode="same")

    def peak_near(tau: float, rel: float) -> float:
        """The lag of the highest (smoothed) autocorrelation within ±rel of tau, s."""
        lo = max(int(math.floor(tau * (1 - rel) / frame_s)), 1)
        hi = min(int(math.ceil(tau * (1 + rel) / frame_s)), smooth.size - 2)
        if hi <= lo:
            return tau
        k = lo + int(np.argmax(smooth[lo : hi + 1]))
        y0, y1, y2 = smooth[k - 1], smooth[k], smooth[k + 1]
        den = y0 - 2 * y1 + y2
        frac = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5)) if den < 0 else 0.0
        return (k + frac) * frame_s

    def score(tau: float) -> float:
        tol = max(tolerance * tau, 2 * frame_s)
        return window(tau - tol, tau + tol)[0]

    taus = np.exp(np.arange(math.log(min_beat_s), math.log(2 * max_beat_s) + 1e-9, 0.004))
    taus = taus[1.5 * taus / frame_s < n]
    if taus.size == 0:
        raise HorolabError(
            f"no detectable beat: the recording ({n * frame_s:.2f} s) is too short for "
            f"beats of {min_beat_s:g} s or more"
        )
    scores = np.array([score(t) for t in taus])
    best = float(taus[int(np.argmax(scores))])
    best_score = float(scores.max())
    changed = True
    while changed:
        changed = False
        for m in (3, 2):
            sub = best / m
            near = taus[(taus >= sub * (1 - tolerance)) & (taus <= sub * (1 + tolerance))]
            if near.size == 0:
                continue
            sc = np.array([score(t) for t in near])
            if sc.max() >= 0.5 * best_score:
                best, best_score = float(near[int(np.argmax(sc))]), float(sc.max())
                changed = True
                break
    best = peak_near(best, tolerance)
    best_score = score(best)
    inner = best * np.exp(np.arange(math.log(0.15), math.log(0.85), 0.004))
    inner_scores = np.array([score(t) for t in inner])
    k_in = int(np.argmax(inner_scores))
    tol_in = max(tolerance * inner[k_in], 2 * frame_s)
    _, sd_in = window(inner[k_in] - tol_in, inner[k_in] + tol_in)
    two_sided = inner_scores[k_in] >= 0.25 * best_score and inner_scores[k_in] >= 4.0 * sd_in
    if two_sided and 0.5 * best < min_beat_s * (1 - tolerance) <= best:
        # half of it is no beat: the inner peak is another sound of each beat (a quiet
        # start lowers the threshold until the beat's later sounds count), not a side
        two_sided = False
    period0 = best if two_sided else 2.0 * best
    beat0 = 0.5 * period0
    if not min_beat_s * (1 - tolerance) <= beat0 <= max_beat_s * (1 + tolerance):
        raise HorolabError(
            f"no detectable beat between {min_beat_s:g} s and {max_beat_s:g} s (the "
            f"sounds repeat every {best:.3g} s)"
        )
    total = float((w * w).sum())
    confidence = best_score / total if total > 0 else 0.0
    tol = max(tolerance * best, 2 * frame_s)
    _, sd = window(best - tol, best + tol)
    z = best_score / sd
    if not (math.isfinite(confidence) and confidence >= min_confidence and z >= min_significance):
        raise HorolabError(
            f"no detectable beat between {min_beat_s:g} s and {max_beat_s:g} s: the "
            f"tick-like sounds do not repeat regularly (confidence {confidence:.2f}, "
            f"significance {z:.1f} σ; need {min_confidence} and {min_significance} σ)"
        )
    period = peak_near(period0, 2 * tolerance)
    return BeatEstimate(
        beat_s=0.5 * period,
        period_s=period,
        confidence=min(confidence, 1.0),
        significance=z,
    )
