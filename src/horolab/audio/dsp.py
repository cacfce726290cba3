"""Signal-processing kernels for tick detection: pure functions over arrays, SI units.

Nothing here reads files or knows about clocks; :mod:`.detect_robust` puts the pieces
together. Each fast function has a slow, obviously correct twin in the tests.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np
from scipy import fft as sp_fft
from scipy import signal

#: Order of the Butterworth high-pass filter (applied forward and backward).
HIGHPASS_ORDER = 4


def highpass_sos(cutoff_hz: float, sample_rate_hz: float) -> np.ndarray | None:
    """Second-order sections of a Butterworth high-pass, or None when no filter is wanted."""
    if cutoff_hz <= 0:
        return None
    nyquist = 0.5 * sample_rate_hz
    wn = min(cutoff_hz / nyquist, 0.95)
    return signal.butter(HIGHPASS_ORDER, wn, btype="highpass", output="sos")


def highpass_settle_s(cutoff_hz: float) -> float:
    """Time after which the filter's response to an edge has decayed below 1e-7, s."""
    if cutoff_hz <= 0:
        return 0.0
    # slowest pole of a 4th-order Butterworth: damping 0.383 -> time constant 1/(0.383 w_c)
    tau = 1.0 / (0.3827 * 2.0 * np.pi * cutoff_hz)
    return 17.0 * tau


def zero_phase(x: np.ndarray, sos: np.ndarray | None) -> np.ndarray:
    """Filter ``x`` forward and backward (no delay); the identity when ``sos`` is None."""
    if sos is None or x.size == 0:
        return np.asarray(x, dtype=np.float64)
    padlen = min(x.size - 1, 3 * (2 * sos.shape[0] + 1))
    if padlen < 1:
        return np.asarray(x, dtype=np.float64)
    if np.ndim(x) == 1:  # scipy's numbers, from one numba pass (see :mod:`.iir`)
        from .iir import sosfiltfilt

        return sosfiltfilt(sos, x, padlen)
    return signal.sosfiltfilt(sos, x, padlen=padlen)


def zero_phase_blocks(
    blocks: Iterable[Any], sos: np.ndarray | None
) -> Iterator[tuple[Any, np.ndarray]]:
    """Each block of a pass (anything with a 1-D ``data``) and ``zero_phase(block.data, sos)``.

    Runs of blocks of one length are filtered :data:`.iir.LANES` at a time, side by
    side (:class:`.iir.Lanes`): the same numbers, about twice as fast, for that many
    blocks in memory at once. A filtered block is valid until the next group after its
    own is filtered — for the loop body that receives it, not to keep.
    """
    if sos is None or sos.shape[0] != 2:
        for b in blocks:
            yield b, zero_phase(b.data, sos)
        return
    from .iir import LANES, Lanes

    lanes: Lanes | None = None
    group: list[Any] = []

    def flush() -> Iterator[tuple[Any, np.ndarray]]:
        nonlocal lanes
        n = group[0].data.size
        padlen = min(n - 1, 3 * (2 * sos.shape[0] + 1))
        if len(group) == 1 or padlen < 1:
            ys = [zero_phase(b.data, sos) for b in group]
        else:
            if lanes is None or lanes.padlen != padlen:
                lanes = Lanes(sos, padlen)
            ys = list(lanes([b.data for b in group]))
        done = list(zip(group, ys, strict=True))
        group.clear()
        yield from done

    for b in blocks:
        if group and (b.data.size != group[0].data.size or len(group) == LANES):
            yield from flush()
        group.append(b)
    if group:
        yield from flush()


def frame_envelope(x: np.ndarray, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """RMS of ``x`` in consecutive frames of ``frame`` samples, and where each frame peaks.

    Returns ``(rms, offset)``: ``rms[k]`` is the RMS of ``x[k·frame : (k+1)·frame]``
    (a better detector than the peak at low signal-to-noise ratio: it averages the
    noise) and ``offset[k]`` the index of the largest ``|x|`` within the frame. A
    partial last frame is dropped.
    """
    n = x.size // frame
    if n == 0:
        return np.zeros(0, dtype=np.float32), np.zeros(0, dtype=np.int32)
    a = x[: n * frame].reshape(n, frame)
    rms = np.sqrt(np.einsum("ij,ij->i", a, a) / frame)
    off = np.argmax(np.abs(a), axis=1)
    return rms.astype(np.float32), off.astype(np.int32)


def fractional_shift(x: np.ndarray, shift: float) -> np.ndarray:
    """Delay ``x`` by ``shift`` samples (any real number) by a phase ramp in the spectrum.

    ``y[n] ≈ x[n - shift]``; the signal is treated as periodic, so pad it with zeros
    when its ends are not quiet.
    """
    n = x.size
    spec = np.fft.rfft(x)
    k = np.arange(spec.size)
    spec *= np.exp(-2j * np.pi * k * shift / n)
    if n % 2 == 0:  # the Nyquist bin of a real signal must stay real
        spec[-1] = spec[-1].real * np.cos(np.pi * shift)
    return np.fft.irfft(spec, n)


def sliding_correlation(windows: np.ndarray, template: np.ndarray) -> np.ndarray:
    """Cross-correlation of each row of ``windows`` with ``template`` at every full overlap.

    ``out[i, l] = Σ_j windows[i, l + j] · template[j]`` for ``l = 0 .. W - L``
    (``W`` the window length, ``L`` the template length), computed by FFT.
    """
    w = windows.shape[-1]
    L = template.size
    nfft = sp_fft.next_fast_len(w + L - 1, real=True)
    fw = sp_fft.rfft(windows, nfft, axis=-1)
    ft = sp_fft.rfft(template[::-1], nfft)
    full = sp_fft.irfft(fw * ft, nfft, axis=-1)
    return full[..., L - 1 : w]


def sliding_energy(windows: np.ndarray, length: int) -> np.ndarray:
    """``out[i, l] = Σ_j windows[i, l + j]²`` for ``j < length``, the energy under the template."""
    c = np.cumsum(windows * windows, axis=-1)
    c = np.concatenate([np.zeros(c.shape[:-1] + (1,)), c], axis=-1)
    return np.maximum(c[..., length:] - c[..., :-length], 0.0)


def peak_offset(y_minus: float, y0: float, y_plus: float) -> float:
    """Sub-sample position of a peak from three samples around it, in samples from the middle.

    Uses cosine interpolation, exact for a correlation that is locally a sinusoid (the
    usual case for a ringing tick), and falls back to a parabola where the three
    points do not fit a cosine. The result lies in [-0.5, 0.5].
    """
    if y0 <= 0:
        return _parabola(y_minus, y0, y_plus)
    c = (y_minus + y_plus) / (2.0 * y0)
    if -1.0 < c < 1.0:
        omega = np.arccos(c)
        s = np.sin(omega)
        if omega > 1e-3 and s > 1e-9:
            theta = np.arctan((y_minus - y_plus) / (2.0 * y0 * s))
            d = -theta / omega
            if abs(d) <= 0.5:
                return float(d)
    return _parabola(y_minus, y0, y_plus)


def interpolated_peaks(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Height and sub-sample offset of the peak around every interior sample of each row.

    The vectorised form of :func:`peak_offset` (cosine interpolation, a parabola where
    that does not fit), also giving the interpolated height. For a ringing tick sampled
    a few times per cycle, the *sampled* main peak of a correlation can be lower than a
    side peak one cycle away; comparing interpolated heights picks the right cycle.
    Returns arrays of shape ``y.shape[:-1] + (n - 2,)`` for samples ``1 … n - 2``.
    """
    ym, y0, yp = y[..., :-2], y[..., 1:-1], y[..., 2:]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = (ym + yp) / (2.0 * y0)
        use_cos = (y0 > 0) & (c > -1.0) & (c < 1.0)
        omega = np.arccos(np.where(use_cos, c, 0.0))
        s = np.sin(omega)
        use_cos &= (omega > 1e-3) & (s > 1e-9)
        theta = np.arctan((ym - yp) / (2.0 * y0 * np.where(use_cos, s, 1.0)))
        d_cos = -theta / np.where(use_cos, omega, 1.0)
        h_cos = y0 / np.cos(theta)
        use_cos &= np.abs(d_cos) <= 0.5
        den = ym - 2.0 * y0 + yp
        d_par = np.where(den < 0, np.clip(0.5 * (ym - yp) / den, -0.5, 0.5), 0.0)
        h_par = y0 - 0.25 * (ym - yp) * d_par
    d = np.where(use_cos, d_cos, d_par)
    h = np.where(use_cos, h_cos, h_par)
    return h, d


def _parabola(y_minus: float, y0: float, y_plus: float) -> float:
    den = y_minus - 2.0 * y0 + y_plus
    if den >= 0:
        return 0.0
    return float(np.clip(0.5 * (y_minus - y_plus) / den, -0.5, 0.5))


def robust_sigma(x: np.ndarray) -> float:
    """Standard deviation from the median absolute deviation (1.4826·MAD); 0 for no data."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(x - np.median(x))))
