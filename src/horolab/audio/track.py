"""Following the clock beat by beat through the envelope candidates.

Starting from the onset best supported by its neighbours (others one beat and one
period away), the tracker predicts each next beat from the last beat of the *same*
side one or more periods earlier (so beat error does not matter), looks for a
candidate in a window around the prediction, and when there is none (or only
something far louder or quieter than that side's ticks — a knock) it records the
beat as missed instead of taking the wrong sound. Positions are coarse (the loudest
sample of the tick); :mod:`.detect_robust` times each beat precisely afterwards.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrackSettings:
    """Tuning of the tracker (times in s, factors dimensionless).

    Attributes
    ----------
    window_fraction : half-width of the search window for a beat predicted from the
        same side, as a fraction of the beat interval (grows with the square root of
        the number of periods since that beat).
    min_window_s : smallest search half-width, s.
    first_window_fraction : half-width, in beats, when the other side is not yet known.
    knock_factor : a candidate louder than this many times the side's typical tick,
        or quieter than its inverse, is not taken.
    max_consecutive_missed : the track ends after this many missed beats in a row.
    history : number of recent periods and amplitudes the predictions use.
    """

    window_fraction: float = 0.06
    min_window_s: float = 0.003
    first_window_fraction: float = 0.3
    knock_factor: float = 4.0
    max_consecutive_missed: int = 24
    history: int = 9


@dataclass(frozen=True)
class Track:
    """The beat slots from the first beat found to the last.

    Attributes
    ----------
    beat_number : 0, 1, 2, … (consecutive; parity alternates with the side).
    position : coarse sample position of each beat (predicted where missed).
    found : whether a candidate was taken for the beat.
    amplitude : envelope amplitude of the candidate taken (NaN where missed).
    """

    beat_number: np.ndarray
    position: np.ndarray
    found: np.ndarray
    amplitude: np.ndarray

    def __len__(self) -> int:
        return int(self.beat_number.size)


def _seed(pos: np.ndarray, amp: np.ndarray, beat: float) -> int:
    """The candidate with most neighbours one beat and one period away.

    Among the best supported, the one of most typical loudness is taken (a knock that
    happens to fall near a tick must not set the scale for the ticks that follow).
    """
    support = np.zeros(pos.size)
    for lag, tol in (
        (2 * beat, 0.01 * 2 * beat),
        (4 * beat, 0.015 * 4 * beat),
        (beat, 0.15 * beat),
    ):
        for sign in (1.0, -1.0):
            target = pos + sign * lag
            lo = np.searchsorted(pos, target - tol)
            hi = np.searchsorted(pos, target + tol)
            support += hi > lo
    best = np.flatnonzero(support == support.max())
    la = np.log(np.maximum(amp[best], 1e-300))
    return int(best[np.argmin(np.abs(la - np.median(la)))])


def _median(values) -> float:
    """The median of a few floats, as :func:`numpy.median` gives it (mean of the middle two).

    The tracker takes one per beat of at most ``history`` values: ``np.median`` on a
    deque costs ~0.1 ms (array conversion, partition), this a microsecond.
    """
    v = sorted(values)
    k = len(v) // 2
    return float(v[k]) if len(v) % 2 else (v[k - 1] + v[k]) / 2.0


def _follow(
    pos: np.ndarray,
    amp: np.ndarray,
    seed: int,
    beat: float,
    end: float,
    fs: float,
    st: TrackSettings,
) -> list[tuple[int, float, bool, float]]:
    """Track forward (increasing positions) from candidate ``seed``; slots after the seed.

    Per beat this is scalar work (a prediction, a window, one or two candidates in it),
    so it runs on Python floats and :func:`bisect.bisect_left` (``np.searchsorted``'s
    answer on a sorted list); numpy is used only where a window holds several candidates.
    """
    slots: list[tuple[int, float, bool, float]] = []
    pos_l = pos.tolist()
    amp_l = amp.tolist()
    last_found: dict[int, tuple[int, float]] = {0: (0, pos_l[seed])}
    periods: deque[float] = deque(maxlen=st.history)
    amps: dict[int, deque[float]] = {
        0: deque([amp_l[seed]], maxlen=st.history),
        1: deque(maxlen=st.history),
    }
    found_pos: dict[int, float] = {0: pos_l[seed]}
    misses = 0
    n = 0
    min_w = st.min_window_s * fs
    knock = st.knock_factor
    while True:
        n += 1
        parity = n % 2
        period = _median(periods) if periods else 2.0 * beat
        b = 0.5 * period
        if parity in last_found:
            m, pm = last_found[parity]
            k = (n - m) / 2.0
            pred = pm + k * period
            w = max(min_w, st.window_fraction * b * math.sqrt(k))
            w = min(w, 0.3 * b)
        else:
            m, pm = last_found[1 - parity]
            pred = pm + (n - m) * b
            w = st.first_window_fraction * b
        if pred - w > end:
            break
        lo = bisect_left(pos_l, pred - w)
        hi = bisect_left(pos_l, pred + w)
        choice = -1
        if hi > lo:
            typical = _median(amps[parity]) if len(amps[parity]) >= 3 else None
            if hi == lo + 1:  # one candidate: taken unless it is a knock
                ca1 = amp_l[lo]
                if typical is None or (ca1 <= knock * typical and ca1 >= typical / knock):
                    choice = lo
            else:
                cp, ca = pos[lo:hi], amp[lo:hi]
                ok = np.ones(cp.size, dtype=bool)
                if typical is not None:
                    ok = (ca <= knock * typical) & (ca >= typical / knock)
                if ok.any():
                    score = ca * np.exp(-0.5 * ((cp - pred) / (0.5 * w)) ** 2)
                    score[~ok] = -1.0
                    choice = lo + int(np.argmax(score))
        if choice >= 0:
            p = pos_l[choice]
            if n - 2 in found_pos:
                periods.append(p - found_pos[n - 2])
            found_pos[n] = p
            last_found[parity] = (n, p)
            amps[parity].append(amp_l[choice])
            slots.append((n, p, True, amp_l[choice]))
            misses = 0
        else:
            slots.append((n, pred, False, math.nan))
            misses += 1
            if misses > st.max_consecutive_missed:
                break
        found_pos.pop(n - 4, None)
    return slots


def track_beats(
    position: np.ndarray,
    amplitude: np.ndarray,
    beat_s: float,
    sample_rate_hz: float,
    first: float,
    last: float,
    settings: TrackSettings | None = None,
) -> Track:
    """Follow the beat through candidate onsets (absolute sample positions, sorted).

    ``first`` and ``last`` bound the analysed samples; ``beat_s`` is the coarse beat.
    """
    st = settings or TrackSettings()
    pos = np.asarray(position, dtype=np.float64)
    amp = np.asarray(amplitude, dtype=np.float64)
    beat = beat_s * sample_rate_hz
    s = _seed(pos, amp, beat)
    fwd = _follow(pos, amp, s, beat, last, sample_rate_hz, st)
    # backward: mirror the positions
    rpos = -pos[::-1]
    ramp = amp[::-1]
    bwd = _follow(rpos, ramp, pos.size - 1 - s, beat, -first, sample_rate_hz, st)
    rows = [(-n, -p, f, a) for (n, p, f, a) in reversed(bwd)]
    rows.append((0, float(pos[s]), True, float(amp[s])))
    rows.extend(fwd)
    n = np.array([r[0] for r in rows], dtype=np.int64)
    p = np.array([r[1] for r in rows])
    f = np.array([r[2] for r in rows], dtype=bool)
    a = np.array([r[3] for r in rows])
    inside = (p >= first) & (p < last)
    f &= inside
    idx = np.flatnonzero(f)
    lo, hi = idx[0], idx[-1] + 1
    n, p, f, a = n[lo:hi], p[lo:hi], f[lo:hi], a[lo:hi]
    n = n - n[0]
    p = _interpolate_missed(n, p, f)
    return Track(beat_number=n, position=p, found=f, amplitude=a)


def _interpolate_missed(n: np.ndarray, p: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Predict missed beats from the found beats of the same side on both sides of them."""
    p = p.copy()
    for parity in (0, 1):
        same = (n % 2) == parity
        good = same & f
        miss = same & ~f
        if good.sum() >= 2 and miss.any():
            ng = n[good]
            miss &= (n > ng[0]) & (n < ng[-1])
            p[miss] = np.interp(n[miss], ng, p[good])
    return p
