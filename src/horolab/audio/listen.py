"""Measure a clock from a recording of its ticking: :func:`listen`.

>>> from horolab.audio import listen
>>> r = listen("clock.wav", nominal_period_s=1.8)            # doctest: +SKIP
>>> r.summary.rate_s_per_day, r.summary.beat_error_ms         # doctest: +SKIP
>>> r.beats.time_s, r.periods.period_s                        # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import HorolabError
from ..results import Result
from .beats import (
    BeatSummary,
    BeatTable,
    PeriodTable,
    make_beat_table,
    same_side_periods,
    summarize,
)
from .detect_paper import PaperSettings, detect_paper
from .detect_robust import RobustSettings, detect_robust
from .lift import (
    AmplitudeSummary,
    LiftMeasurement,
    LiftSettings,
    check_lift_angle,
    measure_lift,
    summarize_amplitude,
)
from .read import AudioInfo, Excerpt, audio_info, select_span

METHODS = ("robust", "paper")


@dataclass(frozen=True)
class ListenModel:
    """What the robust method learned about a clock, to measure more of it quickly.

    Attributes
    ----------
    beat_s : the beat interval found, s.
    templates : the tick template of each side (+1, −1).
    lift : the measurement whose sound templates time the lift (None: not resolved).
    highpass_hz : the high-pass the templates were learned through, Hz.
    """

    beat_s: float
    templates: dict[int, Any] = field(repr=False)
    lift: LiftMeasurement | None = field(default=None, repr=False)
    highpass_hz: float = RobustSettings().highpass_hz


@dataclass(frozen=True)
class ListenResult(Result):
    """A measured clock.

    Attributes
    ----------
    info : the recording.
    method : "robust" or "paper".
    channel : the channel analysed (0-based).
    start_s, duration_s : the part of the recording analysed, s.
    beats : one row per tick (:class:`~horolab.audio.beats.BeatTable`).
    periods : consecutive periods of side +1, the format of ``horolab simulate --out``.
    summary : rate, beat error, beats per hour, … (:class:`~horolab.audio.beats.BeatSummary`).
    threshold : the paper's method's threshold (full scale); None for the robust method.
    settings : the method's settings.
    diagnostics : what the method found on the way (beat estimate, templates, threshold
        scan, …).
    excerpt : a few beats of the signal, for plots.
    amplitude : lift time and balance amplitude (:class:`~horolab.audio.lift.AmplitudeSummary`).
    lift : the sounds inside the beats and every beat's lift time (None when not looked for).
    """

    info: AudioInfo
    method: str
    channel: int
    start_s: float
    duration_s: float
    beats: BeatTable
    periods: PeriodTable
    summary: BeatSummary
    threshold: float | None
    settings: dict[str, Any]
    diagnostics: dict[str, Any] = field(repr=False)
    excerpt: Excerpt | None = field(default=None, repr=False)
    amplitude: AmplitudeSummary | None = None
    lift: LiftMeasurement | None = field(default=None, repr=False)
    model: ListenModel | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The summary with the file, channel, span and threshold: what ``--json`` prints."""
        d = self.summary.to_dict()
        d.update(
            file=self.info.path,
            channel=self.channel,
            sample_rate_hz=self.info.sample_rate_hz,
            start_s=self.start_s,
            analysed_duration_s=self.duration_s,
            threshold=self.threshold,
        )
        if self.amplitude is not None:
            d.update(self.amplitude.to_dict())
        return d

    def metadata(self, command: str | None = None) -> dict[str, Any]:
        """Everything about how the tables were made, for their JSON sidecars."""
        from .._version import __version__

        meta: dict[str, Any] = {
            "horolab_version": __version__,
            "method": self.method,
            "file": self.info.to_dict(),
            "channel": self.channel,
            "start_s": self.start_s,
            "duration_s": self.duration_s,
            "threshold": self.threshold,
            "settings": self.settings,
            "summary": self.summary.to_dict(),
            "diagnostics": self.diagnostics,
        }
        if self.amplitude is not None:
            meta["amplitude"] = self.amplitude.to_dict()
        if self.lift is not None:
            meta["lift"] = {"sounds_s": self.lift.sounds, **self.lift.diagnostics}
        if command is not None:
            meta["command"] = command
        return meta


def listen(
    path: str | os.PathLike[str],
    method: str = "robust",
    nominal_period_s: float | None = None,
    channel: int = 0,
    start_s: float | None = None,
    duration_s: float | None = None,
    settings: RobustSettings | PaperSettings | None = None,
    progress: bool | None = None,
    lift_angle_deg: float | None = None,
    calibre: str | None = None,
    lift: bool | LiftSettings = True,
    model: ListenModel | None = None,
    prefiltered: bool = False,
) -> ListenResult:
    """Measure the clock in a recording.

    Parameters
    ----------
    path : WAV, FLAC or anything else libsndfile reads, any sample rate.
    method : "robust" (default; see :mod:`.detect_robust`) or "paper" (Section III of
        the paper; see :mod:`.detect_paper`).
    nominal_period_s : the period (two beats) the rate refers to, s; default the
        nearest standard beat.
    channel : which channel to analyse (0-based).
    start_s, duration_s : analyse only this part, s.
    settings : :class:`RobustSettings` or :class:`PaperSettings` matching ``method``.
    progress : show progress bars (None: on a terminal).
    lift_angle_deg : the movement's lift angle, degrees in (0, 120]: gives the amplitude.
    calibre : a calibre of :data:`horolab.audio.calibres.CALIBRES` whose lift angle to use.
    lift : measure the lift time of every beat (True, or :class:`LiftSettings`; False:
        skip it, no amplitude).
    model : what an earlier measurement of the same clock learned (``result.model``,
        robust method): its beat interval and templates are used instead of being
        searched for and learned again — a live update (:mod:`.live`).
    prefiltered : with ``model``: the recording is already high-passed through the
        model's filter (a live stretch, filtered once for all passes), so the robust
        method does not filter it again.

    Raises
    ------
    HorolabError
        For a file that is not audio, an empty or silent recording, one with no
        detectable beat, or a bad argument.
    """
    if method not in METHODS:
        raise HorolabError(f"method = {method!r} must be one of {', '.join(METHODS)}")
    if nominal_period_s is not None and not (
        isinstance(nominal_period_s, (int, float, np.floating))
        and math.isfinite(nominal_period_s)
        and nominal_period_s > 0
    ):
        raise HorolabError(f"nominal period = {nominal_period_s} s must be a number > 0")
    calibre_name = None
    if calibre is not None:
        from .calibres import calibre as find_calibre

        if lift_angle_deg is not None:
            raise HorolabError("give a lift angle or a calibre, not both")
        c = find_calibre(calibre)
        lift_angle_deg, calibre_name = c.lift_angle_deg, c.name
    if lift_angle_deg is not None:
        lift_angle_deg = check_lift_angle(lift_angle_deg)
    info = audio_info(path)
    span = select_span(info, channel, start_s, duration_s)
    if method == "robust":
        st = settings if settings is not None else RobustSettings()
        if not isinstance(st, RobustSettings):
            raise HorolabError("settings for the robust method must be RobustSettings")
        if prefiltered and model is not None:
            st = replace(st, highpass_hz=0.0)
        known = None if model is None else (model.beat_s, model.templates)
        det = detect_robust(span, st, progress, known)
        threshold = None
    else:
        st = settings if settings is not None else PaperSettings()
        if not isinstance(st, PaperSettings):
            raise HorolabError("settings for the paper's method must be PaperSettings")
        det = detect_paper(span, st, nominal_period_s, progress)
        threshold = float(det.diagnostics["threshold"])
    periods = det.periods if det.periods is not None else same_side_periods(det.beats, 1)
    summary = summarize(
        det.beats,
        periods,
        method,
        nominal_period_s,
        beats_missed=det.beats_missed,
        periods_rejected=int(det.diagnostics.get("periods_rejected", 0)),
    )
    lift_m = None
    beats = det.beats
    if lift is not False and math.isfinite(summary.mean_period_s):
        lst = lift if isinstance(lift, LiftSettings) else LiftSettings()
        hp = st.highpass_hz if isinstance(st, RobustSettings) else RobustSettings().highpass_hz
        known_lift = None if model is None else model.lift
        lift_m = measure_lift(span, beats, hp, summary.mean_beat_interval_s, lst, known_lift)
    amp_summary, amp = summarize_amplitude(
        lift_m, summary.mean_period_s, lift_angle_deg, calibre_name, beats.accepted
    )
    if lift_m is not None and lift_m.reason is None and method == "robust":
        # a watch: refer every beat to the onset of its first sound (the unlock), as a
        # timegrapher does, when a side's template was aligned on a later sound (on
        # different sounds for the two sides, or on the same later one: which sound a
        # template is aligned on depends on the stretch it was learned from, and the
        # beat times of a live run must all refer to the same sound)
        off = lift_m.diagnostics.get("first_sound_offset_s", {})
        o_plus, o_minus = off.get("1"), off.get("-1")
        if o_plus is not None and o_minus is not None and max(abs(o_plus), abs(o_minus)) > 5e-4:
            b = beats
            t = b.time_s + np.where(b.side == 1, o_plus, o_minus)
            beats = make_beat_table(t, b.side, b.beat_number, b.quality, b.amplitude, b.rejected)
            periods = same_side_periods(beats, 1)
            summary = summarize(
                beats, periods, method, nominal_period_s, beats_missed=det.beats_missed
            )
            lift_m.diagnostics["beat_times_shifted_to_first_sound_s"] = {"1": o_plus, "-1": o_minus}
            amp_summary, amp = summarize_amplitude(
                lift_m, summary.mean_period_s, lift_angle_deg, calibre_name, beats.accepted
            )
    if lift_m is not None:
        beats = replace(beats, lift_time_s=lift_m.lift_time_s, amplitude_deg=amp)
    learned = None
    if det.templates is not None:
        keep = lift_m if lift_m is not None and lift_m.templates is not None else None
        if keep is None and model is not None:
            keep = model.lift
        beat_s = float(det.diagnostics["beat_estimate_s"])
        hp_learned = model.highpass_hz if model is not None else float(st.highpass_hz)
        learned = ListenModel(beat_s, det.templates, keep, hp_learned)
    return ListenResult(
        info=info,
        method=method,
        channel=span.channel,
        start_s=span.start_s,
        duration_s=span.duration_s,
        beats=beats,
        periods=periods,
        summary=summary,
        threshold=threshold,
        settings=st.to_dict(),
        diagnostics=det.diagnostics,
        excerpt=det.excerpt,
        amplitude=amp_summary,
        lift=lift_m,
        model=learned,
    )
