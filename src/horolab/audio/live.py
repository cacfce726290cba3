"""Live measurement of a stream: an update every few seconds, every beat logged as it comes.

The stream arrives in blocks (standard input, a sound card). Every ``update_s`` seconds
of audio the newest stretch — the last ``update_s`` seconds and ``overlap_s`` before
them — is measured (:func:`~horolab.audio.listen.listen` on a short WAV) and gives one
:class:`LiveUpdate`: what a timegrapher's display shows. The beats of that stretch that
lie away from its edges (each beat is reported by exactly one stretch) go to
``on_beats``, e.g. a log file. Memory is one stretch, whatever the stream's length.

The first stretch that shows the clock learns it: the beat interval, each side's tick
template and the templates of the sounds inside a beat (a
:class:`~horolab.audio.listen.ListenModel`). Later stretches are measured with what
was learned — one scan for the ticks, one timing pass, one pass for the lift — rather
than searched and learned afresh, which made an update cost ~0.8 s of CPU for 10 s
of audio and now costs a few hundredths. A stretch the learned sounds no longer match
(another watch, a new position that changes the sound) is measured from scratch and
its model replaces the old one.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import HorolabError


@dataclass(frozen=True)
class LiveUpdate:
    """One update of a live measurement (None where the stretch gave no value).

    Attributes
    ----------
    elapsed_s : audio received so far, s.
    rate_s_per_day, beat_error_ms, beats_per_hour : of the newest stretch.
    amplitude_deg, lift_time_ms : of the newest stretch (amplitude needs a lift angle).
    beats : beats reported so far.
    beats_in_update : beats of this update.
    note : why the stretch gave no measurement (None when it did).
    """

    elapsed_s: float
    rate_s_per_day: float | None
    beat_error_ms: float | None
    beats_per_hour: float | None
    amplitude_deg: float | None
    lift_time_ms: float | None
    beats: int
    beats_in_update: int
    note: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"update": True, **asdict(self)}

    def line(self) -> str:
        def f(x: float | None, spec: str, unit: str) -> str:
            return "n/a" if x is None or not math.isfinite(x) else f"{x:{spec}}{unit}"

        s = (
            f"{self.elapsed_s:9.1f} s  rate {f(self.rate_s_per_day, '+7.1f', ' s/day')}  "
            f"beat error {f(self.beat_error_ms, '.2f', ' ms')}  "
            f"amplitude {f(self.amplitude_deg, '.0f', '°')}  beats {self.beats}"
        )
        return s + (f"  ({self.note})" if self.note else "")


def _num(x: Any) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _fits(result: Any) -> bool:
    """Whether what was learned still matches the clock: both sides timed, few misses.

    A model learned from a stretch that held two watches (or a change of position) may
    match one side of the new sound only: the beat error is then missing and every
    other beat missed, and the stretch is measured from scratch instead.
    """
    s = result.summary
    slots = s.beats_found + s.beats_missed
    return math.isfinite(s.beat_error_ms) and s.beats_missed <= 0.2 * slots


class LiveMeter:
    """Feed it blocks; it measures a stretch every ``update_s`` seconds of audio.

    Parameters
    ----------
    sample_rate_hz : of the stream.
    channel : the channel measured.
    update_s : seconds of audio between updates (>= 2).
    analyse : ``analyse(path, model=None) -> ListenResult`` for one stretch (a WAV file),
        ``model`` what an earlier stretch learned (``ListenResult.model``).
    on_update : called with every :class:`LiveUpdate`.
    on_beats : called with the columns of each stretch's own beats (times from the start
        of the stream, s) and the stretch's result.
    overlap_s : audio before each stretch measured with it, so that beats at its edge
        are whole.
    """

    def __init__(
        self,
        sample_rate_hz: int,
        channel: int,
        update_s: float,
        analyse: Callable[[str], Any],
        on_update: Callable[[LiveUpdate], None],
        on_beats: Callable[[dict[str, np.ndarray], Any], None] | None = None,
        overlap_s: float = 2.0,
    ) -> None:
        if not (isinstance(update_s, (int, float)) and math.isfinite(update_s) and update_s >= 2):
            raise HorolabError(f"--update-s {update_s} must be a number of seconds >= 2")
        self.fs = int(sample_rate_hz)
        self.channel = int(channel)
        self.update = int(round(update_s * self.fs))
        self.overlap = int(round(overlap_s * self.fs))
        self.analyse = analyse
        self.on_update = on_update
        self.on_beats = on_beats
        self.received = 0  # frames
        self.reported_to = 0  # beats before this frame have been reported
        self.beats = 0
        self._buf: list[np.ndarray] = []
        self._buf_start = 0  # frame number of the buffer's first sample
        self._next = self.update
        self.model = None  # what the last stretch learned about the clock
        self.relearned = 0  # stretches measured from scratch
        self._dir = tempfile.TemporaryDirectory(prefix="horolab-live-")

    def close(self) -> None:
        self._dir.cleanup()

    def feed(self, block: np.ndarray) -> None:
        """Add a block (frames × channels, full scale) of the stream."""
        if block.ndim != 2 or not 0 <= self.channel < block.shape[1]:
            raise HorolabError(
                f"channel {self.channel} does not exist: the stream has "
                f"{block.shape[1] if block.ndim == 2 else 1} channel(s)"
            )
        x = np.asarray(block[:, self.channel], dtype=np.float32)
        while x.size:
            take = min(x.size, self._next - self.received)
            self._buf.append(x[:take])
            self.received += take
            x = x[take:]
            if self.received >= self._next:
                self._measure(final=False)
                self._next += self.update

    def finish(self) -> None:
        """Measure what is left after the last full update."""
        if self.received > self.reported_to:
            self._measure(final=True)

    def _analyse(self, x: np.ndarray, path: str):
        """One stretch, with what was learned if that still matches, else from scratch.

        With a model the stretch is high-passed once here (its three passes would each
        filter it again) and written filtered.
        """
        import soundfile as sf

        if self.model is not None:
            from .dsp import highpass_sos, zero_phase

            sos = highpass_sos(self.model.highpass_hz, self.fs)
            y = zero_phase(x.astype(np.float64), sos) if x.size > 1 else x
            sf.write(path, y.astype(np.float32), self.fs, subtype="FLOAT")
            try:
                result = self.analyse(path, model=self.model, prefiltered=True)
            except HorolabError:
                result = None
            if result is not None and _fits(result):
                self.model = result.model or self.model
                return result
            self.model = None
        sf.write(path, x, self.fs, subtype="FLOAT")
        self.relearned += 1
        result = self.analyse(path)
        self.model = result.model
        return result

    def _measure(self, final: bool) -> None:
        x = np.concatenate(self._buf) if self._buf else np.zeros(0, np.float32)
        start = self._buf_start
        lo_report = self.reported_to
        hi_report = self.received if final else self.received - self.overlap // 2
        path = Path(self._dir.name) / "stretch.wav"
        result, note = None, None
        try:
            result = self._analyse(x, str(path))
        except HorolabError as exc:
            note = str(exc)
        n_new = 0
        if result is not None:
            cols = result.beats.columns()
            t_abs = cols["time_s"] + start / self.fs
            mine = (t_abs >= lo_report / self.fs) & (t_abs < hi_report / self.fs)
            mine &= result.beats.accepted
            n_new = int(mine.sum())
            if self.on_beats is not None and n_new:
                own = {k: v[mine] for k, v in cols.items()}
                own["time_s"] = t_abs[mine]
                self.on_beats(own, result)
        self.beats += n_new
        self.reported_to = hi_report
        s = result.summary if result is not None else None
        a = result.amplitude if result is not None else None
        self.on_update(
            LiveUpdate(
                elapsed_s=self.received / self.fs,
                rate_s_per_day=_num(s.rate_s_per_day) if s else None,
                beat_error_ms=_num(s.beat_error_ms) if s else None,
                beats_per_hour=_num(s.beats_per_hour) if s else None,
                amplitude_deg=a.amplitude_deg if a else None,
                lift_time_ms=a.lift_time_ms if a else None,
                beats=self.beats,
                beats_in_update=n_new,
                note=note,
            )
        )
        # keep the overlap for the next stretch
        keep = min(self.overlap, x.size)
        self._buf = [x[x.size - keep :]] if keep else []
        self._buf_start = self.received - keep
