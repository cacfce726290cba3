"""The template of each side's tick, built from the recording itself.

Clean ticks of one side (coarse positions from the tracker) are cut from the
high-passed signal, aligned to each other by cross-correlation to a fraction of a
sample, and averaged: noise falls as 1/√(number of ticks) while the tick's shape
stays. The template's *onset* — where the tick sound starts — is the reference every
measured beat time refers to: the first point where the template's magnitude reaches
a small fraction of its peak (or rises clearly above its own residual noise),
extrapolated back along the rising edge to where it would start from zero.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import signal

from .dsp import fractional_shift, interpolated_peaks, sliding_correlation, sliding_energy

#: Up-sampling factor used to locate the onset of a template.
ONSET_UPSAMPLE = 16


@dataclass(frozen=True)
class GateSettings:
    """How a sound is timed against its template and accepted: the part of the settings
    the beats (:class:`~horolab.audio.detect_robust.RobustSettings`) and the lift
    (:class:`~horolab.audio.lift.LiftSettings`) share.

    Attributes
    ----------
    onset_levels : the onset is where the line through the crossings of these fractions
        of the peak on the sound's first rising edge reaches zero.
    min_quality_fraction, min_quality : the gate — normalised correlation must reach
        ``max(min_quality, min_quality_fraction · template quality)``.
    amplitude_range : the gate — matched amplitude relative to the template.
    """

    onset_levels: tuple[float, float] = (0.2, 0.4)
    min_quality_fraction: float = 0.6
    min_quality: float = 0.2
    amplitude_range: tuple[float, float] = (0.25, 4.0)

    def to_dict(self) -> dict[str, Any]:
        """All the settings, by name."""
        return asdict(self)


@dataclass(frozen=True)
class Template:
    """The averaged tick of one side.

    Attributes
    ----------
    side : +1 or −1.
    samples : the template, high-passed signal units.
    reference : index in ``samples`` of the coarse tick position it was aligned on.
    onset : index (fractional) where the tick sound starts; beat times refer to it.
    quality : median normalised correlation of the ticks it was built from.
    ticks : number of ticks averaged.
    envelope_amplitude : median envelope amplitude of those ticks.
    """

    side: int
    samples: np.ndarray
    reference: int
    onset: float
    quality: float
    ticks: int
    envelope_amplitude: float

    @property
    def norm(self) -> float:
        return float(np.sqrt(np.sum(self.samples**2)))

    def to_dict(self) -> dict:
        return {
            "side": self.side,
            "length_samples": int(self.samples.size),
            "onset_samples": self.onset - self.reference,
            "quality": self.quality,
            "ticks": self.ticks,
            "envelope_amplitude": self.envelope_amplitude,
        }


def dominant_frequency(segments: np.ndarray, sample_rate_hz: float = 1.0) -> float:
    """Peak of the mean power spectrum of the rows (alignment does not matter), Hz."""
    spec = np.mean(np.abs(np.fft.rfft(segments, axis=1)) ** 2, axis=0)
    spec[0] = 0.0
    k = int(np.argmax(spec))
    return k * sample_rate_hz / segments.shape[1]


def _lags(corr: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row, the best peak within [lo, hi] (interior only) and its sub-sample offset.

    Peaks are compared by their interpolated height, so a ringing tick is not matched
    one cycle off because its true peak fell between two samples.
    """
    n = corr.shape[1]
    height, offset = interpolated_peaks(corr)
    cols = np.arange(1, n - 1)[None, :]
    inner = corr[:, 1:-1]
    localmax = (inner >= corr[:, :-2]) & (inner >= corr[:, 2:])
    allowed = (cols >= lo[:, None]) & (cols <= hi[:, None]) & localmax
    masked = np.where(allowed, height, -np.inf)
    k = np.argmax(masked, axis=1)
    none = ~np.isfinite(masked[np.arange(corr.shape[0]), k])
    k[none] = np.argmax(inner[none], axis=1)
    return k + 1, offset[np.arange(corr.shape[0]), k]


@dataclass(frozen=True)
class Alignment:
    """Result of :func:`align`.

    Attributes
    ----------
    template : the average of the aligned rows.
    shift : each row's offset from ``slack``, samples (fractional).
    ncc : each row's normalised correlation with the template.
    used : rows that went into the average.
    """

    template: np.ndarray
    shift: np.ndarray
    ncc: np.ndarray
    used: np.ndarray

    def apply_rows(self, rows: np.ndarray, slack: int) -> np.ndarray:
        """The used rows of ``rows`` (e.g. the unfiltered signal), shifted like the template."""
        n = self.template.size
        return np.array(
            [
                fractional_shift(rows[i], -self.shift[i])[slack : slack + n]
                for i in np.flatnonzero(self.used)
            ]
        )

    def apply(self, rows: np.ndarray, slack: int) -> np.ndarray:
        """Average other rows (e.g. the unfiltered signal) with the same shifts."""
        return self.apply_rows(rows, slack).mean(axis=0)

    def to_template(
        self,
        segments: np.ndarray,
        slack: int,
        reference: int,
        onset: float,
        envelope_amplitude: float,
    ) -> Template:
        """The :class:`Template` of this average, its quality the median normalised
        correlation of the aligned ``segments`` (those :func:`align` was given) with it.

        Parameters
        ----------
        segments : the rows that were aligned.
        slack : the slack they were aligned with, samples.
        reference, onset, envelope_amplitude : as in :class:`Template`.
        """
        tmpl = self.template
        rows = self.apply_rows(segments, slack)
        num = rows @ tmpl
        den = np.linalg.norm(tmpl) * np.sqrt(np.maximum(np.sum(rows**2, axis=1), 1e-300))
        return Template(
            side=0,
            samples=tmpl,
            reference=reference,
            onset=onset,
            quality=float(np.median(num / den)),
            ticks=int(segments.shape[0]),
            envelope_amplitude=envelope_amplitude,
        )


def align(segments: np.ndarray, slack: int, length: int, iterations: int = 3) -> Alignment:
    """Align the rows of ``segments`` to their common shape and average them.

    Each row holds ``length + 2·slack`` samples: the tick, expected at offset ``slack``,
    with ``slack`` samples of room on both sides. The first reference is one clear
    tick (the row at the 75th percentile of energy), not the average at the coarse
    positions: that average mixes ticks one cycle apart, and alignment would keep
    the mixture. Every row is then aligned on the waveform to the reference (to a
    fraction of a sample), the aligned rows are averaged into the next reference, and
    so on. Rows that correlate poorly (less than half the median) are left out of the
    average. Returns an :class:`Alignment`.
    """
    k = segments.shape[0]
    width = 2 * slack + 1
    core = segments[:, slack : slack + length]
    energy0 = np.sum(core**2, axis=1)
    first = int(np.argsort(energy0)[int(0.75 * (k - 1))])
    ref = core[first].copy()
    ncc = np.zeros(k)
    use = np.ones(k, dtype=bool)
    shifts = np.zeros(k)
    lo, hi = np.zeros(k, dtype=int), np.full(k, width - 1)
    for _ in range(iterations + 1):
        corr = sliding_correlation(segments, ref)
        energy = sliding_energy(segments, length)
        lag, frac = _lags(corr, lo, hi)
        rn = float(np.sqrt(np.sum(ref**2))) or 1.0
        shifts = lag + frac - slack
        aligned = np.empty((k, length))
        for i in range(k):
            li = int(lag[i])
            aligned[i] = fractional_shift(segments[i], -shifts[i])[slack : slack + length]
            ncc[i] = corr[i, li] / (rn * np.sqrt(max(energy[i, li], 1e-300)))
        use = ncc >= 0.5 * float(np.median(ncc))
        if use.sum() < 2:
            use[:] = True
        ref = aligned[use].mean(axis=0)
    return Alignment(template=ref, shift=np.asarray(shifts, float), ncc=ncc, used=use)


def onset_index(
    template: np.ndarray,
    levels: tuple[float, float] = (0.2, 0.4),
    quiet_samples: int = 0,
    noise_factor: float = 5.0,
) -> float:
    """Where the tick in ``template`` starts, in (fractional) samples.

    The convention of pulse timing: the straight line through the points where the
    tick's first rising edge crosses ``levels`` (fractions of the peak magnitude) is
    extrapolated back to zero — the "virtual start" of the pulse, free of the rounding
    that sampling gives the first microseconds of an abrupt tick.

    ``template`` should be the *unfiltered* average tick (a zero-phase filter would
    smear a little of the tick to before its start). A straight line fitted to its
    first ``quiet_samples`` samples (before the tick: DC, hum) is removed first, and
    the lower level is raised to ``noise_factor`` times the RMS left there if that is
    higher. The search runs on the template up-sampled ×16.
    """
    x = np.asarray(template, dtype=np.float64)
    noise = 0.0
    if quiet_samples >= 4:
        n = np.arange(x.size)
        coef = np.polyfit(n[:quiet_samples], x[:quiet_samples], 1)
        x = x - np.polyval(coef, n)
        noise = float(np.sqrt(np.mean(x[:quiet_samples] ** 2)))
    up = signal.resample_poly(x, ONSET_UPSAMPLE, 1)
    mag = np.abs(up)
    ipk = int(np.argmax(mag))
    peak = float(mag[ipk])
    if peak <= 0:
        return 0.0
    lo_level = min(max(levels[0] * peak, noise_factor * noise), 0.5 * peak)
    hi_level = min(max(levels[1] * peak, 2.0 * lo_level), 0.9 * peak)
    start = quiet_samples * ONSET_UPSAMPLE if quiet_samples * ONSET_UPSAMPLE < ipk else 0
    above = start + np.flatnonzero(mag[start : ipk + 1] >= lo_level)
    i = int(above[0])
    if i == 0:
        return 0.0
    t1 = _crossing(mag, i, lo_level)
    # follow the same rising edge up to the higher level
    j = i
    while j < ipk and mag[j] < hi_level and mag[j + 1] >= mag[j]:
        j += 1
    if mag[j] >= hi_level and j > i:
        t2 = _crossing(mag, j, hi_level)
        t0 = t1 - lo_level * (t2 - t1) / (hi_level - lo_level)
        t0 = max(t0, t1 - 2.0 * ONSET_UPSAMPLE)
    else:
        t0 = t1
    return max(t0, 0.0) / ONSET_UPSAMPLE


def _crossing(mag: np.ndarray, i: int, level: float) -> float:
    """Fractional index where ``mag`` rises through ``level`` between ``i - 1`` and ``i``."""
    y0, y1 = float(mag[i - 1]), float(mag[i])
    return (i - 1) + (level - y0) / (y1 - y0) if y1 > y0 else float(i)
