"""Beats and periods measured from a recording, and what a horologist reads from them.

Vocabulary (the one timegraphers use):

* a **beat** is one tick, the moment a pallet releases the escape wheel; a clock beats
  twice per period, once on each side;
* the **beat interval** is the time from one beat to the next (alternately tick→tock
  and tock→tick); **beats per hour** is 3600 s over the mean beat interval;
* a **period** is the time between two beats of the same side (two beat intervals) —
  the pendulum's period, and what ``horolab simulate`` tabulates;
* the **rate** is how many seconds a day the clock gains (+) or loses (−) against a
  nominal period: ``86400·(T_nominal/T_mean − 1)``;
* the **beat error** is the offset of one side's beats from the midpoint between the
  other side's neighbouring beats, i.e. half the difference of the two alternating
  beat intervals, in ms (timegraphers show its magnitude).

Side +1 is the louder tick ("tick"), −1 the quieter ("tock"): which pallet is left
and which right cannot be told from the sound alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..results import Result
from .dsp import robust_sigma

SECONDS_PER_DAY = 86400.0

#: Standard beat rates, beats per hour: watches and chronometers (36000 … 7200) and
#: clocks (a seconds pendulum beats 3600 times an hour; Big Ben's 2 s beat is 1800).
STANDARD_BEATS_PER_HOUR = (
    36000,
    28800,
    25200,
    21600,
    19800,
    18000,
    16200,
    14400,
    10800,
    9000,
    7200,
    5400,
    4800,
    4320,
    3600,
    3000,
    2880,
    2400,
    2160,
    1800,
    1440,
    1200,
)

#: Range of beat intervals searched for, s (36,000 down to 1,200 beats per hour).
MIN_BEAT_S = 0.1
MAX_BEAT_S = 3.0


def nearest_standard_beat(beat_interval_s: float) -> float:
    """The standard beat interval (s) nearest to ``beat_interval_s`` (nearest in ratio)."""
    beats = 3600.0 / np.asarray(STANDARD_BEATS_PER_HOUR, dtype=float)
    return float(beats[np.argmin(np.abs(np.log(beats / beat_interval_s)))])


@dataclass(frozen=True)
class BeatTable:
    """One row per tick found.

    Attributes
    ----------
    time_s : time of the tick from the start of the file, s (for the robust method the
        onset of the tick sound; for the paper's method the highest sample of its peak).
    side : +1 (the louder tick, "tick") or −1 ("tock").
    beat_number : position in the sequence of beats counted from the first one found;
        a gap marks missed beats.
    interval_s : time since the previous beat (NaN when that beat is missing or rejected).
    quality : how tick-like the sound is: normalised correlation with the template
        (robust method, 1 = identical) or peak height over the threshold (paper's method).
    amplitude : peak size relative to a typical tick of the same side (robust) or the
        peak sample value (paper).
    rejected : True for ticks rejected as timing outliers (kept in the table, not used).
    lift_time_s : time from the first to the last sound of the beat, s (NaN where not
        measured; None when the lift time was not looked for).
    amplitude_deg : balance amplitude from the lift time and the lift angle, degrees
        (None without a lift angle).
    """

    time_s: np.ndarray
    side: np.ndarray
    beat_number: np.ndarray
    interval_s: np.ndarray
    quality: np.ndarray
    amplitude: np.ndarray
    rejected: np.ndarray
    lift_time_s: np.ndarray | None = None
    amplitude_deg: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.time_s.size)

    def columns(self) -> dict[str, np.ndarray]:
        """The table as columns for :func:`horolab.io.write_table`."""
        return {
            "time_s": self.time_s,
            "side": self.side.astype(np.int64),
            "beat_number": self.beat_number.astype(np.int64),
            "interval_s": self.interval_s,
            "quality": self.quality,
            "amplitude": self.amplitude,
            "rejected": self.rejected.astype(bool),
            **({} if self.lift_time_s is None else {"lift_time_ms": 1e3 * self.lift_time_s}),
            **({} if self.amplitude_deg is None else {"amplitude_deg": self.amplitude_deg}),
        }

    @property
    def accepted(self) -> np.ndarray:
        return ~self.rejected


def make_beat_table(
    time_s: np.ndarray,
    side: np.ndarray,
    beat_number: np.ndarray,
    quality: np.ndarray,
    amplitude: np.ndarray,
    rejected: np.ndarray,
) -> BeatTable:
    """Build a :class:`BeatTable`, sorted by beat number, with its intervals filled in."""
    order = np.argsort(beat_number, kind="stable")
    t = np.asarray(time_s, dtype=np.float64)[order]
    n = np.asarray(beat_number, dtype=np.int64)[order]
    rej = np.asarray(rejected, dtype=bool)[order]
    interval = np.full(t.size, np.nan)
    if t.size > 1:
        ok = (np.diff(n) == 1) & ~rej[1:] & ~rej[:-1]
        interval[1:][ok] = np.diff(t)[ok]
    return BeatTable(
        time_s=t,
        side=np.asarray(side, dtype=np.int64)[order],
        beat_number=n,
        interval_s=interval,
        quality=np.asarray(quality, dtype=np.float64)[order],
        amplitude=np.asarray(amplitude, dtype=np.float64)[order],
        rejected=rej,
    )


@dataclass(frozen=True)
class PeriodTable:
    """Consecutive periods of one side, in the format ``horolab simulate --out`` writes.

    Attributes
    ----------
    start_s : time of the beat that starts the period, s.
    period_s : time to the next beat of the same side, s.
    side : the side whose beats bound the period.
    quality : the lower quality of the two beats.
    """

    start_s: np.ndarray
    period_s: np.ndarray
    side: np.ndarray
    quality: np.ndarray

    def __len__(self) -> int:
        return int(self.start_s.size)

    def columns(self) -> dict[str, np.ndarray]:
        return {
            "start_s": self.start_s,
            "period_s": self.period_s,
            "side": self.side.astype(np.int64),
            "quality": self.quality,
        }


def same_side_periods(beats: BeatTable, side: int) -> PeriodTable:
    """Periods between accepted beats of ``side`` two beat numbers apart."""
    m = beats.accepted & (beats.side == side)
    t, n, q = beats.time_s[m], beats.beat_number[m], beats.quality[m]
    ok = np.diff(n) == 2 if t.size > 1 else np.zeros(0, dtype=bool)
    return PeriodTable(
        start_s=t[:-1][ok] if t.size else t,
        period_s=np.diff(t)[ok] if t.size else t,
        side=np.full(int(ok.sum()), side, dtype=np.int64),
        quality=np.minimum(q[:-1], q[1:])[ok] if t.size > 1 else q[:0],
    )


def side_offsets(beats: BeatTable) -> np.ndarray:
    """For each accepted +1 beat between two accepted −1 beats: its offset from their midpoint, s.

    Positive when the interval from the −1 beat to the +1 beat is the longer one.
    """
    acc = beats.accepted
    t, s, n = beats.time_s, beats.side, beats.beat_number
    idx = {int(k): i for i, k in enumerate(n) if acc[i]}
    out = []
    for i in np.flatnonzero(acc & (s == 1)):
        a, b = idx.get(int(n[i]) - 1), idx.get(int(n[i]) + 1)
        if a is not None and b is not None and s[a] == -1 and s[b] == -1:
            out.append(t[i] - 0.5 * (t[a] + t[b]))
    return np.asarray(out, dtype=np.float64)


@dataclass(frozen=True)
class BeatSummary(Result):
    """What a timegrapher shows, and a physicist's error bars.

    Attributes
    ----------
    method : "robust" or "paper".
    beats_per_hour : 3600 s / mean beat interval.
    mean_beat_interval_s : half the mean period, s.
    mean_period_s : mean of the measured periods (same-side beats), s.
    mean_period_uncertainty_s : standard error of ``mean_period_s`` assuming independent
        periods (white frequency noise), σ_T/√(number of periods spanned), s.
    nominal_period_s : the period the rate refers to, s.
    nominal_source : "given" or "nearest standard beat".
    rate_s_per_day : seconds gained (+) or lost (−) per day against the nominal period.
    rate_uncertainty_s_per_day : from ``mean_period_uncertainty_s``.
    beat_error_ms : ``|offset|`` between the two sides' beats, ms.
    beat_error_signed_ms : the offset with its sign (see :func:`side_offsets`), ms.
    beat_error_uncertainty_ms : standard error of the beat error, ms.
    sigma_period_s : standard deviation of single periods, s.
    sigma_beat_interval_s : standard deviation of beat intervals about their side's mean
        (the beat error's alternation removed), s.
    beats_found : ticks used (found and not rejected).
    beats_missed : beats with no acceptable tick between the first and last one found.
    beats_rejected : ticks found but rejected (timing outliers; for the paper's method the
        peaks that belong to no accepted period).
    periods : number of periods in the period table.
    periods_rejected : periods discarded (the paper's 5 % rule; 0 for the robust method,
        which rejects beats rather than periods).
    duration_s : time from the first to the last beat found, s.
    """

    method: str
    beats_per_hour: float
    mean_beat_interval_s: float
    mean_period_s: float
    mean_period_uncertainty_s: float
    nominal_period_s: float
    nominal_source: str
    nominal_beats_per_hour: float
    rate_s_per_day: float
    rate_uncertainty_s_per_day: float
    beat_error_ms: float
    beat_error_signed_ms: float
    beat_error_uncertainty_ms: float
    sigma_period_s: float
    sigma_beat_interval_s: float
    beats_found: int
    beats_missed: int
    beats_rejected: int
    periods: int
    periods_rejected: int
    duration_s: float


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if x.size > 1 else math.nan


def summarize(
    beats: BeatTable,
    periods: PeriodTable,
    method: str,
    nominal_period_s: float | None = None,
    beats_missed: int | None = None,
    beats_rejected: int | None = None,
    periods_rejected: int = 0,
) -> BeatSummary:
    """The summary of a measurement from its beat and period tables.

    ``beats_missed`` defaults to the gaps in the beat numbers between the first and the
    last beat; ``beats_rejected`` to the rejected rows of ``beats``.
    """
    acc = beats.accepted
    p = periods.period_s
    if p.size:
        mean_p = float(np.mean(p))
    else:  # no period with both ends present: fall back on the beat numbers
        t, n = beats.time_s[acc], beats.beat_number[acc]
        mean_p = 2.0 * float((t[-1] - t[0]) / (n[-1] - n[0])) if t.size > 1 else math.nan
    sigma_p = _std(p)
    t_acc = beats.time_s[acc]
    span = float(t_acc[-1] - t_acc[0]) if t_acc.size > 1 else 0.0
    n_indep = max(span / mean_p, 1.0) if math.isfinite(mean_p) and mean_p > 0 else 1.0
    mean_p_err = sigma_p / math.sqrt(n_indep) if math.isfinite(sigma_p) else math.nan
    if nominal_period_s is None:
        nominal = 2.0 * nearest_standard_beat(0.5 * mean_p) if math.isfinite(mean_p) else math.nan
        source = "nearest standard beat"
    else:
        nominal, source = float(nominal_period_s), "given"
    rate = SECONDS_PER_DAY * (nominal / mean_p - 1.0)
    rate_err = SECONDS_PER_DAY * nominal * mean_p_err / mean_p**2
    off = side_offsets(beats)
    be = float(np.mean(off)) if off.size else math.nan
    be_err = _std(off) / math.sqrt(off.size) if off.size > 1 else math.nan
    iv = beats.interval_s
    sides_next = beats.side
    resid = []
    for s in (1, -1):
        v = iv[(sides_next == s) & np.isfinite(iv)]
        if v.size:
            resid.append(v - np.mean(v))
    resid_all = np.concatenate(resid) if resid else np.zeros(0)
    if beats_missed is None:
        n = beats.beat_number
        beats_missed = int(n[-1] - n[0] + 1 - n.size) if n.size else 0
    if beats_rejected is None:
        beats_rejected = int(beats.rejected.sum())
    return BeatSummary(
        method=method,
        beats_per_hour=7200.0 / mean_p,
        mean_beat_interval_s=0.5 * mean_p,
        mean_period_s=mean_p,
        mean_period_uncertainty_s=mean_p_err,
        nominal_period_s=nominal,
        nominal_source=source,
        nominal_beats_per_hour=7200.0 / nominal,
        rate_s_per_day=rate,
        rate_uncertainty_s_per_day=rate_err,
        beat_error_ms=abs(be) * 1e3,
        beat_error_signed_ms=be * 1e3,
        beat_error_uncertainty_ms=be_err * 1e3,
        sigma_period_s=sigma_p,
        sigma_beat_interval_s=_std(resid_all) if resid_all.size > 2 else math.nan,
        beats_found=int(acc.sum()),
        beats_missed=int(beats_missed),
        beats_rejected=int(beats_rejected),
        periods=int(p.size),
        periods_rejected=int(periods_rejected),
        duration_s=span,
    )


def reject_timing_outliers(
    time_s: np.ndarray,
    beat_number: np.ndarray,
    side: np.ndarray,
    k_sigma: float = 5.0,
    spike_ratio: float = 1.5,
    max_rounds: int = 50,
) -> np.ndarray:
    """Flag ticks whose time does not fit their neighbours: the robust outlier rule.

    For every tick the residual ``d`` from the straight line through its nearest
    accepted neighbours of the same side is compared with the scatter of all such
    residuals (σ from the median absolute deviation). A tick is rejected when
    ``|d| > k_sigma·σ`` *and* its residual is at least ``spike_ratio`` times those of
    its two neighbours: a mis-timed tick shows as a spike (d, −d/2, −d/2), whereas a
    genuinely long or short period shows as a step (d, −d) and is kept, so the heavy
    tails of the period distribution that the paper discusses are not cut away. The
    worst offenders go first, and the rule is repeated until nothing changes.

    Returns a boolean array, True where rejected.
    """
    t = np.asarray(time_s, dtype=np.float64)
    n = np.asarray(beat_number, dtype=np.int64)
    rejected = np.zeros(t.size, dtype=bool)
    for s in np.unique(side):
        idx = np.flatnonzero(side == s)
        idx = idx[np.argsort(n[idx])]
        alive = np.ones(idx.size, dtype=bool)
        sigma = None
        for _ in range(max_rounds):
            live = idx[alive]
            if live.size < 5:
                break
            tt, nn = t[live], n[live].astype(np.float64)
            w = (nn[1:-1] - nn[:-2]) / (nn[2:] - nn[:-2])
            d = tt[1:-1] - (tt[:-2] + w * (tt[2:] - tt[:-2]))
            if sigma is None:
                sigma = robust_sigma(d)
            if sigma <= 0:
                break
            a = np.abs(d)
            left = np.concatenate([[0.0], a[:-1]])
            right = np.concatenate([a[1:], [0.0]])
            bad = (a > k_sigma * sigma) & (a >= spike_ratio * np.maximum(left, right))
            if not bad.any():
                break
            # reject only local worst offenders this round (neighbours change after)
            cand = np.flatnonzero(bad)
            keep: list[int] = []
            for c in cand[np.argsort(-a[cand])]:
                if all(abs(c - k) > 1 for k in keep):
                    keep.append(int(c))
            pos = np.flatnonzero(alive)[1:-1][np.asarray(keep)]
            alive[pos] = False
        rejected[idx[~alive]] = True
    return rejected
