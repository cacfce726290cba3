"""The signal-processing kernels of horolab.audio against slow, obviously correct versions."""

from __future__ import annotations

import numpy as np
import pytest

from horolab.audio.beat_rate import sparse_autocorrelation
from horolab.audio.detect_paper import _Grouper, peaks_above
from horolab.audio.dsp import (
    fractional_shift,
    frame_envelope,
    interpolated_peaks,
    peak_offset,
    sliding_correlation,
    sliding_energy,
)
from horolab.audio.template import align, onset_index


def test_sliding_correlation_matches_direct_sum():
    rng = np.random.default_rng(1)
    windows = rng.standard_normal((5, 97))
    template = rng.standard_normal(31)
    got = sliding_correlation(windows, template)
    want = np.array(
        [[np.dot(w[k : k + 31], template) for k in range(97 - 31 + 1)] for w in windows]
    )
    np.testing.assert_allclose(got, want, atol=1e-10)


def test_sliding_energy_matches_direct_sum():
    rng = np.random.default_rng(2)
    windows = rng.standard_normal((3, 50))
    got = sliding_energy(windows, 7)
    want = np.array([[np.sum(w[k : k + 7] ** 2) for k in range(50 - 7 + 1)] for w in windows])
    np.testing.assert_allclose(got, want, atol=1e-10)


def test_frame_envelope_is_rms_and_argmax_per_frame():
    rng = np.random.default_rng(3)
    x = rng.standard_normal(1003)
    rms, off = frame_envelope(x, 10)
    assert rms.size == 100
    for k in (0, 37, 99):
        seg = x[10 * k : 10 * k + 10]
        assert rms[k] == pytest.approx(np.sqrt(np.mean(seg**2)), rel=1e-6)
        assert off[k] == np.argmax(np.abs(seg))


@pytest.mark.parametrize("shift", [0.3, -0.45, 2.7])
def test_fractional_shift_delays_a_bandlimited_signal(shift):
    n = 512
    t = np.arange(n)
    f = 7 / n  # an exact harmonic: periodic, so the FFT shift is exact
    x = np.sin(2 * np.pi * f * t) + 0.5 * np.cos(2 * np.pi * 3 * f * t)
    y = fractional_shift(x, shift)
    want = np.sin(2 * np.pi * f * (t - shift)) + 0.5 * np.cos(2 * np.pi * 3 * f * (t - shift))
    np.testing.assert_allclose(y, want, atol=1e-9)


@pytest.mark.parametrize("d", [-0.49, -0.2, 0.0, 0.13, 0.4])
@pytest.mark.parametrize("omega", [0.3, 0.9, 1.6])
def test_peak_offset_is_exact_for_a_cosine(d, omega):
    y = [np.cos(omega * (k - d)) for k in (-1, 0, 1)]
    assert peak_offset(*y) == pytest.approx(d, abs=1e-9)


def test_peak_offset_of_a_parabolic_peak_is_close():
    y = [-((k - 0.2) ** 2) + 5 for k in (-1, 0, 1)]
    assert peak_offset(*y) == pytest.approx(0.2, abs=0.01)


def test_peak_offset_falls_back_to_a_parabola_for_negative_peaks():
    assert peak_offset(-5.0, -1.0, -3.0) == pytest.approx(1 / 6, abs=1e-12)


def test_sparse_autocorrelation_matches_dense():
    rng = np.random.default_rng(4)
    frames = np.sort(rng.choice(5000, 300, replace=False))
    w = rng.uniform(1, 3, 300)
    train = np.zeros(5000)
    train[frames] = w
    dense = np.correlate(train, train, mode="full")[4999 : 4999 + 801]
    np.testing.assert_allclose(sparse_autocorrelation(frames, w, 800), dense, atol=1e-9)


@pytest.mark.parametrize("block", [1, 37, 1000, 100000])
def test_streaming_peak_grouping_matches_whole_array(block):
    rng = np.random.default_rng(5)
    x = rng.standard_normal(20000)
    x[rng.choice(20000, 40)] += 6.0
    holdoff = 25
    want_pos, want_h = peaks_above(x, 2.5, holdoff)
    g = _Grouper(2.5, holdoff)
    for a in range(0, x.size, block):
        seg = x[a : a + block]
        sel = np.flatnonzero(seg >= 2.5)
        g.feed(sel + a, seg[sel])
    pos, h = g.finish()
    np.testing.assert_array_equal(pos, want_pos)
    np.testing.assert_allclose(h, want_h)


def _tick(n, onset, f=0.07, tau=40.0):
    t = np.arange(n) - onset
    return np.where(t >= 0, np.exp(-t / tau) * np.sin(2 * np.pi * f * np.maximum(t, 0)), 0.0)


def test_onset_of_a_clean_tick_is_found_to_a_fraction_of_a_sample():
    for onset in (60.0, 60.3, 60.71):
        x = _tick(400, onset)
        assert onset_index(x, quiet_samples=40) == pytest.approx(onset, abs=0.15)


def test_onset_ignores_a_dc_offset_and_slow_hum():
    x = _tick(400, 80.4) + 0.3 + 0.05 * np.sin(2 * np.pi * np.arange(400) / 900)
    assert onset_index(x, quiet_samples=50) == pytest.approx(80.4, abs=0.3)


def test_alignment_recovers_sub_sample_shifts_and_the_shape():
    rng = np.random.default_rng(6)
    slack, length = 20, 200
    true_shift = rng.uniform(-8, 8, 40)
    rows = np.array([_tick(length + 2 * slack, slack + 30 + s) for s in true_shift])
    rows += 0.02 * rng.standard_normal(rows.shape)
    al = align(rows, slack, length)
    rel = al.shift - true_shift  # a common offset is arbitrary (the first reference)
    assert np.std(rel) < 0.05
    assert al.template.size == length
    assert np.median(al.ncc) > 0.95


def test_interpolated_peaks_match_the_scalar_rule_and_give_heights():
    rng = np.random.default_rng(7)
    y = rng.standard_normal((4, 60)).cumsum(axis=1)
    h, d = interpolated_peaks(y)
    for i in range(4):
        for k in range(1, 59):
            if y[i, k] >= y[i, k - 1] and y[i, k] >= y[i, k + 1]:
                assert d[i, k - 1] == pytest.approx(peak_offset(*y[i, k - 1 : k + 2]), abs=1e-9)
    omega, true_d, amp = 0.8, 0.31, 2.5
    row = amp * np.cos(omega * (np.arange(20) - 10 - true_d))
    h, d = interpolated_peaks(row[None, :])
    assert d[0, 9] == pytest.approx(true_d, abs=1e-9)
    assert h[0, 9] == pytest.approx(amp, rel=1e-9)


@pytest.mark.parametrize("n", [2, 3, 15, 16, 101, 44100])
@pytest.mark.parametrize(("cutoff_hz", "fs"), [(300.0, 44100), (300.0, 8000), (3000.0, 48000)])
def test_zero_phase_is_scipys_sosfiltfilt_bit_for_bit(n, cutoff_hz, fs):
    from scipy import signal

    from horolab.audio.dsp import highpass_sos, zero_phase

    sos = highpass_sos(cutoff_hz, fs)
    x = np.random.default_rng(n).standard_normal(n) * 0.1
    padlen = min(n - 1, 3 * (2 * sos.shape[0] + 1))
    # the numba kernel repeats scipy's arithmetic in scipy's order: equal, not close
    assert np.array_equal(zero_phase(x, sos), signal.sosfiltfilt(sos, x, padlen=padlen))


def test_sosfiltfilt_kernel_handles_any_number_of_sections():
    from scipy import signal

    from horolab.audio.iir import sosfiltfilt

    sos = signal.butter(8, 0.05, btype="highpass", output="sos")
    x = np.random.default_rng(2).standard_normal(5000)
    assert np.array_equal(sosfiltfilt(sos, x, 40), signal.sosfiltfilt(sos, x, padlen=40))


@pytest.mark.parametrize("subtype", ["PCM_16", "PCM_24", "FLOAT"])
def test_read_from_gives_libsndfiles_float32_samples(tmp_path, subtype):
    import soundfile as sf

    from horolab.audio.read import read_from

    x = np.random.default_rng(3).uniform(-1, 1, (3000, 2)) * 0.9
    path = tmp_path / "x.wav"
    sf.write(path, x, 8000, subtype=subtype)
    with sf.SoundFile(path) as fh:
        got = read_from(fh, 1, 100, 2900)
        fh.seek(100)
        want = fh.read(2800, dtype="float32", always_2d=True)[:, 1].astype(np.float64)
    assert got.dtype == np.float64 and np.array_equal(got, want)


def test_tracker_median_is_numpys():
    from horolab.audio.track import _median

    rng = np.random.default_rng(4)
    for n in range(1, 10):
        v = list(rng.uniform(0, 1, n))
        assert _median(v) == float(np.median(v))


def test_blocks_filtered_side_by_side_are_scipys_bit_for_bit():
    from types import SimpleNamespace

    from scipy import signal

    from horolab.audio.dsp import highpass_sos, zero_phase_blocks

    rng = np.random.default_rng(6)
    sos = highpass_sos(300.0, 44100)
    # runs of equal lengths longer and shorter than a group, then odd ones out
    sizes = [5000] * 11 + [300] + [16] * 3 + [2, 3, 100, 100]
    blocks = [SimpleNamespace(data=rng.standard_normal(n)) for n in sizes]
    seen = 0
    for b, y in zero_phase_blocks(iter(blocks), sos):
        padlen = min(b.data.size - 1, 15)
        assert np.array_equal(y, signal.sosfiltfilt(sos, b.data, padlen=padlen))
        seen += 1
    assert seen == len(blocks)
