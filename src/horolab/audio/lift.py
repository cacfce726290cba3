"""The sounds inside a beat, the lift time and the balance amplitude.

A watch's beat is three sounds (:class:`~horolab.audio.synth.BeatSounds`): the
**unlock** (the impulse jewel enters the fork), the **impulse** and the **drop** (the
escape wheel's tooth drops, the lever hits its banking). Between the first and the
last the balance turns through the lift angle λ. For harmonic motion
``θ(t) = A·sin(2πt/T)`` — T the balance period, 7200/bph s — it turns from −λ/2 to
+λ/2 around its centre in the **lift time** ``t_l``::

    A·sin(π·t_l/T) = λ/2    ⇒    A = λ / (2·sin(π·t_l/T)).

Steps (after the beats are timed; each reads short pieces or streams in blocks):

1. **Sounds.** Around up to 128 beats per side, the magnitude of the analytic signal
   (high-passed) is averaged, aligned on the beat times: the sounds of a beat show as
   separate peaks of this mean envelope, above the background. The first and the last
   such peak are the unlock and the drop; a beat with one peak cannot be resolved.
2. **Templates.** For the first and the last sound of each side, pieces around their
   coarse position are aligned by cross-correlation to a fraction of a sample and
   averaged (:func:`~horolab.audio.template.align`); the sound's onset in the average
   is found as for the beat itself (:func:`~horolab.audio.template.onset_index`).
3. **Timing.** In every beat each template is matched near its expected place (the
   same gate as the beat timing: normalised correlation and matched amplitude); the
   lift time of the beat is the time from the onset of its first sound to the onset of
   its last, and its amplitude follows with the measured period.

The period used is the balance's own (two mean beat intervals), not the nominal one.
Each side's beats must agree on their lift time (a side timed now on one sound, now on
another is left out) and the two sides must agree with each other. The median offset
of each side's first sound from its beat times is kept (``first_sound_offset_s``):
:func:`~horolab.audio.listen.listen` uses it to refer the beats to their first sound
when a side's beat times refer to a later sound.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy import signal

from ..errors import HorolabError
from .beats import BeatTable
from .detect_robust import _read_pieces, _time_group
from .dsp import highpass_settle_s, highpass_sos, zero_phase_blocks
from .read import Span, iter_blocks
from .template import GateSettings, Template, align, onset_index

#: Lift angles accepted, degrees: (0, MAX_LIFT_ANGLE_DEG].
MAX_LIFT_ANGLE_DEG = 120.0


def check_lift_angle(lift_angle_deg: float) -> float:
    """``lift_angle_deg`` as a float, or a :class:`HorolabError` outside (0, 120] degrees."""
    ok = (
        isinstance(lift_angle_deg, (int, float, np.integer, np.floating))
        and not isinstance(lift_angle_deg, bool)
        and math.isfinite(lift_angle_deg)
        and 0 < lift_angle_deg <= MAX_LIFT_ANGLE_DEG
    )
    if not ok:
        raise HorolabError(
            f"lift angle = {lift_angle_deg} deg must be a number in (0, {MAX_LIFT_ANGLE_DEG:g}]"
        )
    return float(lift_angle_deg)


def amplitude_from_lift(
    lift_time_s: np.ndarray | float, period_s: float, lift_angle_deg: float
) -> np.ndarray:
    """Balance amplitude ``A = λ / (2·sin(π·t_l/T))``, degrees (NaN where t_l ∉ (0, T/2)).

    Parameters
    ----------
    lift_time_s : time from the first to the last sound of a beat, s.
    period_s : the balance period T (two beats), s.
    lift_angle_deg : the lift angle λ, degrees.
    """
    t = np.asarray(lift_time_s, dtype=np.float64)
    ok = np.isfinite(t) & (t > 0) & (t < 0.5 * period_s)
    s = np.sin(np.pi * np.where(ok, t, 0.25 * period_s) / period_s)
    return np.where(ok, lift_angle_deg / (2.0 * s), np.nan)


def lift_from_amplitude(amplitude_deg: float, period_s: float, lift_angle_deg: float) -> float:
    """The inverse: ``t_l = (T/π)·arcsin(λ/(2A))``, s."""
    return period_s / math.pi * math.asin(lift_angle_deg / (2.0 * amplitude_deg))


@dataclass(frozen=True)
class LiftSettings(GateSettings):
    """Tuning of the lift-time measurement (times in s).

    Attributes
    ----------
    before_fraction, after_fraction : the mean envelope spans this many beats before and
        after each beat's time (at most ``max_before_s``, ``max_after_s``); the beat's
        time may be that of any of its sounds, so both must exceed the longest lift
        time and stay short of the neighbouring beats.
    sample_beats : beats per side averaged into the mean envelope and the templates.
    smooth_s : length of the moving average applied to the mean envelope.
    min_prominence : a sound is a peak of the mean envelope whose prominence reaches this
        fraction of the envelope's highest peak above the background.
    sound_pre_s, sound_post_s : template extent before and after a sound's envelope peak.
    slack_s, slack_fraction : timing search half-width around a sound's expected place:
        the larger of ``slack_s`` and ``slack_fraction`` × the mean lift time.
    consistency_fraction, consistency_share : a side's lift times are used only when this
        share of its beats lie within this fraction of their median (else its beats were
        timed on different sounds); the two sides' medians must agree to the same fraction.
    onset_levels, min_quality_fraction, min_quality, amplitude_range : as for the beats
        (:class:`~horolab.audio.detect_robust.RobustSettings`).
    """

    before_fraction: float = 0.3
    after_fraction: float = 0.3
    max_before_s: float = 0.06
    max_after_s: float = 0.06
    sample_beats: int = 128
    smooth_s: float = 0.0002
    min_prominence: float = 0.15
    sound_pre_s: float = 0.001
    sound_post_s: float = 0.002
    first_slack_s: float = 0.0002
    slack_s: float = 0.0003
    slack_fraction: float = 0.15
    consistency_fraction: float = 0.05
    consistency_share: float = 0.8


#: Per side: templates of the first and last sound, and their offsets from the beat, samples.
SoundTemplates = tuple[Template, Template, int, int]


@dataclass(frozen=True)
class LiftMeasurement:
    """Lift time of every beat.

    Attributes
    ----------
    lift_time_s : per row of the beat table, time from the first to the last sound, s
        (NaN where not measured).
    sounds : per side (``"1"``, ``"-1"``), the offsets of the sounds found in the mean
        envelope from the beat time, s.
    reason : why the lift time could not be measured (None when it was).
    diagnostics : templates and counts.
    """

    lift_time_s: np.ndarray
    sounds: dict[str, list[float]]
    reason: str | None
    diagnostics: dict[str, Any] = field(default_factory=dict)
    templates: dict[int, SoundTemplates] | None = field(default=None, repr=False)

    @property
    def measured(self) -> np.ndarray:
        return np.isfinite(self.lift_time_s)


def _unresolved(n: int, reason: str, sounds=None, diag=None) -> LiftMeasurement:
    return LiftMeasurement(np.full(n, np.nan), sounds or {}, reason, diag or {})


def _sound_peaks(env: np.ndarray, st: LiftSettings, fs: int) -> np.ndarray:
    """Indices of the sounds in a mean envelope."""
    w = max(int(round(st.smooth_s * fs)), 1)
    e = np.convolve(env, np.ones(w) / w, mode="same")
    floor = float(np.median(e))
    top = float(np.max(e)) - floor
    if top <= 0:
        return np.zeros(0, dtype=np.int64)
    pk, _ = signal.find_peaks(
        e, height=floor + 0.1 * top, prominence=st.min_prominence * top, distance=w
    )
    return pk


def _valley(env: np.ndarray, a: int, b: int) -> int:
    return a + int(np.argmin(env[a : b + 1]))


def measure_lift(
    span: Span,
    beats: BeatTable,
    highpass_hz: float,
    beat_s: float,
    settings: LiftSettings | None = None,
    known: LiftMeasurement | None = None,
) -> LiftMeasurement:
    """Find the sounds inside the beats and time the first and last one in every beat.

    Parameters
    ----------
    span : the recording being analysed.
    beats : the beats found (their times anchor the search).
    highpass_hz : cut-off of the high-pass filter applied first, Hz (0: none).
    beat_s : the mean beat interval, s.
    settings : :class:`LiftSettings`.
    known : a measurement of the same watch whose sounds were resolved (its
        ``templates``): steps 1 and 2 are skipped and its templates time the beats (a
        live update).
    """
    st = settings or LiftSettings()
    fs = span.sample_rate_hz
    n = len(beats)
    before = int(round(min(st.before_fraction * beat_s, st.max_before_s) * fs))
    after = int(round(min(st.after_fraction * beat_s, st.max_after_s) * fs))
    sos = highpass_sos(highpass_hz, fs)
    pad = int(math.ceil(highpass_settle_s(highpass_hz) * fs)) + 16
    acc = beats.accepted
    anchor = np.round(beats.time_s * fs).astype(np.int64)
    sounds: dict[str, list[float]] = {}
    templates: dict[int, SoundTemplates] = {}
    if known is not None and known.templates is not None:
        sounds, templates = known.sounds, known.templates
        if any(int(np.sum(acc & (beats.side == side))) < 1 for side in (1, -1)):
            return _unresolved(n, "no accepted beat of one side", sounds)
    for side in () if templates else (1, -1):
        rows = np.flatnonzero(acc & (beats.side == side))
        if rows.size < 4:
            return _unresolved(n, f"too few beats of side {side:+d} to find their sounds")
        if rows.size > st.sample_beats:
            pick = np.linspace(0, rows.size - 1, st.sample_beats).round().astype(int)
            rows = rows[np.unique(pick)]
        filt, _, ok = _read_pieces(span, anchor[rows], -before, after, sos, pad)
        if ok.sum() < 4:
            return _unresolved(n, f"too few complete beats of side {side:+d}")
        env = np.mean(np.abs(signal.hilbert(filt[ok], axis=1)), axis=0)
        pk = _sound_peaks(env, st, fs)
        sounds[str(side)] = [float((p - before) / fs) for p in pk]
        if pk.size < 2:
            return _unresolved(
                n,
                "the sounds inside a beat cannot be separated: one sound per beat "
                f"(side {side:+d}) in the mean envelope",
                sounds,
            )
        first, last = int(pk[0]), int(pk[-1])
        pre_n = max(int(round(st.sound_pre_s * fs)), 4)
        post_n = max(int(round(st.sound_post_s * fs)), 8)
        # first sound: quiet before it; stop short of the next sound
        pre1 = min(pre_n, first)
        post1 = max(min(post_n, int(0.8 * (int(pk[1]) - first))), 4)
        # last sound: start after the valley that separates it from the one before
        v = _valley(env, int(pk[-2]), last)
        pre2 = max(min(pre_n, last - v), 4)
        post2 = max(min(post_n, env.size - last - 1), 4)
        lift_n = last - first
        slack1 = max(int(round(st.first_slack_s * fs)), 2)
        slack = max(int(round(max(st.slack_s, st.slack_fraction * lift_n / fs) * fs)), 2)
        t1 = _sound_template(
            span, anchor[rows] + first - before, pre1, post1, slack1, sos, pad, st, True
        )
        t2 = _sound_template(span, anchor[rows] + last - before, pre2, post2, slack, sos, pad, st)
        if t1 is None or t2 is None:
            return _unresolved(n, f"too few complete beats of side {side:+d}", sounds)
        templates[side] = (t1, t2, first - before, last - before)
    lift, counts, t_first = _time_sounds(span, beats, anchor, templates, sos, st, pad, beat_s)
    diag = {
        "templates": {
            str(s): {
                "first": t[0].to_dict(),
                "last": t[1].to_dict(),
                "first_offset_s": t[2] / fs,
                "last_offset_s": t[3] / fs,
            }
            for s, t in templates.items()
        },
        "beats_timed": counts,
    }
    if not np.isfinite(lift).any():
        return _unresolved(
            n, "the sounds inside a beat cannot be separated: no beat matched both", sounds, diag
        )
    # Each side's beats must agree on their lift time: a side whose beats are timed on
    # different sounds (its beat times refer now to the first, now to the last sound)
    # gives a mixture, and is left out rather than averaged.
    consistent = {}
    for side in (1, -1):
        m = (beats.side == side) & np.isfinite(lift)
        lt = lift[m]
        if lt.size == 0:
            consistent[side] = None
            continue
        med = float(np.median(lt))
        close = np.abs(lt - med) <= max(st.consistency_fraction * med, 20.0 / fs)
        consistent[side] = med if close.mean() >= st.consistency_share else None
        if consistent[side] is None:
            lift[beats.side == side] = np.nan
    diag["side_lift_time_s"] = {str(k): v for k, v in consistent.items()}
    # where, after each side's beat times, its first sound starts (its median offset)
    first_offset: dict[str, float | None] = {}
    for side in (1, -1):
        d = (t_first - beats.time_s)[(beats.side == side) & np.isfinite(lift)]
        first_offset[str(side)] = float(np.median(d)) if d.size else None
    diag["first_sound_offset_s"] = first_offset
    diag["first_sound_offset_spread_s"] = (
        float(max(t[2] for t in templates.values()) - min(t[2] for t in templates.values())) / fs
    )
    good = [v for v in consistent.values() if v is not None]
    if not good:
        return _unresolved(
            n,
            "the beats' sounds are not timed consistently (the beat times refer to different "
            "sounds in different beats)",
            sounds,
            diag,
        )
    if len(good) == 2 and abs(good[0] - good[1]) > st.consistency_fraction * min(good):
        return _unresolved(
            n,
            f"the two sides' lift times disagree ({1e3 * good[0]:.3f} and "
            f"{1e3 * good[1]:.3f} ms): different sounds were timed on each side",
            sounds,
            diag,
        )
    return LiftMeasurement(
        lift_time_s=lift, sounds=sounds, reason=None, diagnostics=diag, templates=templates
    )


def _sound_template(
    span: Span,
    centers: np.ndarray,
    pre: int,
    post: int,
    slack: int,
    sos,
    pad: int,
    st: LiftSettings,
    quiet_before: bool = False,
) -> Template | None:
    segs, raw, ok = _read_pieces(span, centers, -pre - slack, post + slack, sos, pad)
    segs, raw = segs[ok], raw[ok]
    if segs.shape[0] < 4:
        return None
    length = pre + post
    al = align(segs, slack, length)
    # the onset of the unfiltered average (a zero-phase filter smears a sound before it)
    src = al.apply(raw, slack) if sos is not None else al.template
    quiet = int(0.4 * pre) if quiet_before else 0
    onset = onset_index(src, st.onset_levels, quiet)
    return al.to_template(segs, slack, pre, onset, float(np.max(np.abs(al.template))))


def _time_sounds(
    span: Span,
    beats: BeatTable,
    anchor: np.ndarray,
    templates: dict[int, SoundTemplates],
    sos,
    st: LiftSettings,
    pad0: int,
    beat_s: float,
) -> tuple[np.ndarray, dict[str, int], np.ndarray]:
    """Stream the span and time the first and last sound of every accepted beat."""
    fs = span.sample_rate_hz
    n = len(beats)
    t_first = np.full(n, np.nan)
    t_last = np.full(n, np.nan)
    longest = max(max(t[0].samples.size, t[1].samples.size) for t in templates.values())
    reach = max(abs(t[3]) for t in templates.values()) + longest
    slack_max = max(int(round(st.first_slack_s * fs)), 2) + max(
        max(int(round(max(st.slack_s, st.slack_fraction * (t[3] - t[2]) / fs) * fs)), 2)
        for t in templates.values()
    )
    pad = reach + slack_max + pad0 + 16
    block = max(int(round(10.0 * fs)), 4 * pad)
    order = np.argsort(anchor, kind="stable")
    sa = anchor[order]
    acc = beats.accepted
    for b, y in zero_phase_blocks(iter_blocks(span, block, pad), sos):
        lo = np.searchsorted(sa, b.core_start)
        hi = np.searchsorted(sa, b.core_stop)
        if hi <= lo:
            continue
        rows = order[lo:hi]
        for side, (t1, t2, off1, off2) in templates.items():
            g = rows[acc[rows] & (beats.side[rows] == side)]
            if g.size == 0:
                continue
            slack2 = max(
                int(round(max(st.slack_s, st.slack_fraction * (off2 - off1) / fs) * fs)), 2
            )
            slack1 = max(int(round(st.first_slack_s * fs)), 2)
            for tmpl, off, half, out in ((t1, off1, slack1, t_first), (t2, off2, slack2, t_last)):
                gate = max(st.min_quality, st.min_quality_fraction * tmpl.quality)
                pos, _, _, found = _time_group(
                    y, b.data_start, anchor[g] + off, half, tmpl, gate, st.amplitude_range
                )
                out[g[found]] = pos[found] / fs
    lift = t_last - t_first
    lift[~(lift > 0)] = np.nan
    counts = {
        "first": int(np.isfinite(t_first).sum()),
        "last": int(np.isfinite(t_last).sum()),
        "both": int(np.isfinite(lift).sum()),
    }
    return lift, counts, t_first


@dataclass(frozen=True)
class AmplitudeSummary:
    """The lift time and balance amplitude of a recording.

    Attributes
    ----------
    lift_angle_deg : the lift angle used, degrees (None: not given).
    calibre : the calibre it was taken from (None: given directly or not at all).
    lift_time_ms, lift_time_ms_sd : mean and standard deviation of the beats' lift times,
        ms (None where not measured).
    amplitude_deg, amplitude_deg_sd : mean and standard deviation of the beats'
        amplitudes, degrees (None without a lift angle or a lift time).
    amplitude_beats : beats with a lift time.
    amplitude_reason : why there is no amplitude (None when there is one).
    """

    lift_angle_deg: float | None
    calibre: str | None
    lift_time_ms: float | None
    lift_time_ms_sd: float | None
    amplitude_deg: float | None
    amplitude_deg_sd: float | None
    amplitude_beats: int
    amplitude_reason: str | None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _mean_sd(x: np.ndarray) -> tuple[float | None, float | None]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None, None
    return float(np.mean(x)), (float(np.std(x, ddof=1)) if x.size > 1 else None)


def summarize_amplitude(
    lift: LiftMeasurement | None,
    period_s: float,
    lift_angle_deg: float | None,
    calibre: str | None = None,
    accepted: np.ndarray | None = None,
) -> tuple[AmplitudeSummary, np.ndarray | None]:
    """The summary, and the per-beat amplitudes (None without a lift angle).

    ``accepted`` restricts the means to those beats (the beat table's accepted rows).
    """
    if lift is None:
        reason = "the lift time was not measured"
        return AmplitudeSummary(lift_angle_deg, calibre, None, None, None, None, 0, reason), None
    lt = lift.lift_time_s if accepted is None else np.where(accepted, lift.lift_time_s, np.nan)
    amp = None
    if lift_angle_deg is not None:
        amp = amplitude_from_lift(lift.lift_time_s, period_s, lift_angle_deg)
    lt_mean, lt_sd = _mean_sd(lt)
    if lift.reason is not None:
        reason: str | None = lift.reason
    elif lift_angle_deg is None:
        reason = "no lift angle given (--lift-angle DEG or --calibre NAME)"
    else:
        reason = None
    a_mean = a_sd = None
    if amp is not None and reason is None:
        a_mean, a_sd = _mean_sd(amp if accepted is None else np.where(accepted, amp, np.nan))
        if a_mean is None:
            reason = "no beat has a lift time shorter than half the period"
    return (
        AmplitudeSummary(
            lift_angle_deg=lift_angle_deg,
            calibre=calibre,
            lift_time_ms=None if lt_mean is None else 1e3 * lt_mean,
            lift_time_ms_sd=None if lt_sd is None else 1e3 * lt_sd,
            amplitude_deg=a_mean,
            amplitude_deg_sd=a_sd,
            amplitude_beats=int(np.isfinite(lt).sum()),
            amplitude_reason=reason,
        ),
        amp,
    )
