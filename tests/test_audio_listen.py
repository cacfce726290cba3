"""horolab.audio.listen on synthetic recordings with known truth (fixed seeds).

The criteria are those of issue 4: beat times within 20 µs RMS at 20 dB SNR and
44.1 kHz; rate within 0.3 s/day and beat error within 0.05 ms on a 10-minute
recording; the right beat from 0.1 s to 3 s; no wrong beats from knocks or dropped
ticks; the paper's method as the paper describes it, and measurably worse.
"""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from horolab.audio import (
    PaperSettings,
    SynthSettings,
    iter_render,
    listen,
    plan,
    regular_ticks,
    write_wav,
)
from horolab.errors import HorolabError


def render(
    path,
    period_s,
    duration_s,
    seed,
    fs=44100,
    rate=0.0,
    beat_error_ms=0.0,
    jitter_s=5e-5,
    fmt_subtype="PCM_16",
    **settings,
):
    tt = regular_ticks(
        period_s,
        duration_s,
        rate_s_per_day=rate,
        beat_error_ms=beat_error_ms,
        jitter_s=jitter_s,
        seed=seed,
    )
    p = plan(
        tt.time_s,
        tt.side,
        SynthSettings(sample_rate_hz=fs, **settings),
        seed=seed + 1,
        duration_s=duration_s,
    )
    write_wav(path, iter_render(p, 8 * 65536), fs, fmt_subtype)
    return p


def match(result, p, tol_s=1e-3):
    """Errors of the accepted beats against the nearest true, sounding tick, and side agreement."""
    true_t = p.tick_time_s[~p.dropped]
    true_s = p.tick_side[~p.dropped]
    b = result.beats
    t = b.time_s[b.accepted]
    i = np.clip(np.searchsorted(true_t, t), 1, true_t.size - 1)
    j = np.where(np.abs(true_t[i] - t) < np.abs(true_t[i - 1] - t), i, i - 1)
    err = t - true_t[j]
    wrong = np.abs(err) > tol_s
    side_ok = true_s[j] == b.side[b.accepted]
    return err, wrong, side_ok


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.fixture(scope="module")
def ten_minutes(tmp_path_factory):
    path = tmp_path_factory.mktemp("audio") / "ten.wav"
    p = render(path, 1.8, 600.0, seed=10, rate=6.0, beat_error_ms=0.6, snr_db=20.0)
    return path, p


@pytest.fixture(scope="module")
def ten_minutes_robust(ten_minutes):
    return listen(ten_minutes[0], nominal_period_s=1.8)


@pytest.fixture(scope="module")
def ten_minutes_paper(ten_minutes):
    return listen(ten_minutes[0], method="paper", nominal_period_s=1.8)


def test_beat_times_are_sub_sample_at_20_db(ten_minutes, ten_minutes_robust):
    err, wrong, side_ok = match(ten_minutes_robust, ten_minutes[1])
    assert not wrong.any()
    assert side_ok.all()
    assert rms(err) < 20e-6  # one sample is 22.7 µs
    assert abs(np.mean(err)) < 10e-6


def test_rate_and_beat_error_on_ten_minutes(ten_minutes_robust):
    s = ten_minutes_robust.summary
    assert s.rate_s_per_day == pytest.approx(6.0, abs=0.3)
    assert s.beat_error_ms == pytest.approx(0.6, abs=0.05)
    assert s.beat_error_signed_ms > 0  # right ticks (louder, +1) are late
    assert s.beats_missed == 0 and s.beats_rejected == 0
    assert s.beats_found == ten_minutes_robust.beats.time_s.size
    assert s.beats_per_hour == pytest.approx(4000 * (1 + 6 / 86400), rel=1e-5)


def test_robust_method_beats_the_paper_method(ten_minutes, ten_minutes_robust, ten_minutes_paper):
    err_r, _, _ = match(ten_minutes_robust, ten_minutes[1])
    err_p, _, _ = match(ten_minutes_paper, ten_minutes[1], tol_s=0.1)
    assert rms(err_p) > 5 * rms(err_r)
    # the true σ of periods is √2 × 50 µs of jitter; timing noise only adds to it
    true_sigma = np.sqrt(2) * 5e-5
    sr = ten_minutes_robust.summary.sigma_period_s
    sp = ten_minutes_paper.summary.sigma_period_s
    assert abs(sr - true_sigma) < abs(sp - true_sigma)
    be_r = abs(ten_minutes_robust.summary.beat_error_ms - 0.6)
    be_p = abs(ten_minutes_paper.summary.beat_error_ms - 0.6)
    assert be_r < be_p


@pytest.mark.parametrize(
    ("period_s", "duration_s", "fs", "ext"),
    [(0.2, 30.0, 44100, "wav"), (0.9, 40.0, 48000, "flac"), (6.0, 90.0, 22050, "wav")],
    ids=["0.1 s beat", "0.45 s beat", "3 s beat"],
)
def test_beat_is_found_from_0_1_to_3_seconds(tmp_path, period_s, duration_s, fs, ext):
    path = tmp_path / f"clock.{ext}"
    p = render(
        path, period_s, duration_s, seed=20, fs=fs, rate=-4.0, beat_error_ms=0.3, snr_db=20.0
    )
    r = listen(path)
    truth_bph = 7200 / period_s * (1 - 4 / 86400)
    assert r.summary.beats_per_hour == pytest.approx(truth_bph, rel=2e-5)
    err, wrong, side_ok = match(r, p)
    assert not wrong.any() and side_ok.all()
    assert rms(err) < 20e-6 * 44100 / fs
    assert r.summary.beats_missed == 0
    assert r.summary.beats_found >= p.tick_time_s.size - 2
    assert r.summary.nominal_source == "nearest standard beat"


@pytest.mark.parametrize("lead", ["digital silence", "a quiet room"])
def test_a_watch_heard_after_seconds_of_quiet_is_measured(tmp_path, lead):
    # the quiet lowers the candidate threshold until each beat's later sounds count; their
    # lag to the next beat once passed for the other side of a beat half as long
    from horolab.audio.synth import BeatSounds

    wav = tmp_path / "w.wav"
    sounds = BeatSounds(amplitude_deg=260.0, lift_angle_deg=50.0, period_s=1 / 3)
    tt = regular_ticks(1 / 3, 20.0, seed=3)
    pl = plan(tt.time_s, tt.side, SynthSettings(snr_db=20.0, beat_sounds=sounds), seed=4)
    write_wav(wav, iter_render(pl, 8 * 65536), 44100, "FLOAT")
    x, fs = sf.read(wav, dtype="float32")
    rng = np.random.default_rng(5)
    quiet = np.zeros(6 * fs) if lead == "digital silence" else 1e-3 * rng.standard_normal(6 * fs)
    sf.write(wav, np.concatenate([quiet.astype(np.float32), x]), fs, subtype="FLOAT")
    r = listen(wav, lift_angle_deg=50.0, progress=False)
    assert r.summary.beats_per_hour == pytest.approx(21600, rel=1e-4)
    assert r.summary.beats_found >= tt.time_s.size - 3
    assert abs(r.amplitude.amplitude_deg / 260.0 - 1) < 0.02


@pytest.fixture(scope="module")
def knocks(tmp_path_factory):
    path = tmp_path_factory.mktemp("audio") / "knocks.wav"
    p = render(
        path,
        1.2,
        240.0,
        seed=30,
        rate=3.0,
        beat_error_ms=1.0,
        snr_db=20.0,
        knock_rate_hz=0.25,
        burst_rate_hz=0.02,
        drop_probability=0.05,
    )
    return path, p


def test_knocks_and_dropped_ticks_give_no_wrong_beats(knocks):
    path, p = knocks
    assert p.knock_time_s.size > 30 and p.dropped.sum() > 10
    r = listen(path, nominal_period_s=1.2)
    err, wrong, side_ok = match(r, p, tol_s=1e-4)
    assert not wrong.any()
    assert side_ok.all()
    s = r.summary
    first, last = r.beats.time_s[0], r.beats.time_s[-1]
    inside = (p.tick_time_s >= first) & (p.tick_time_s <= last)
    dropped = int((p.dropped & inside).sum())
    # every dropped tick is counted as missed; a few ticks buried under knocks may be too
    assert dropped <= s.beats_missed <= dropped + 12
    assert s.beats_found + s.beats_missed + s.beats_rejected == int(inside.sum())
    assert s.rate_s_per_day == pytest.approx(3.0, abs=1.0)
    assert s.beat_error_ms == pytest.approx(1.0, abs=0.05)
    # the paper's method on the same recording takes knocks for ticks
    rp = listen(path, method="paper", nominal_period_s=1.2)
    _, wrong_p, _ = match(rp, p, tol_s=1e-3)
    assert wrong_p.sum() > 0


@pytest.fixture(scope="module")
def lego(tmp_path_factory):
    """Like the paper's recording: 1.8 s nominal, mean slightly above, σ_T ≈ 9 ms."""
    path = tmp_path_factory.mktemp("audio") / "lego.wav"
    p = render(
        path,
        1.8,
        480.0,
        seed=40,
        rate=-60.0,
        jitter_s=0.009 / np.sqrt(2),
        snr_db=20.0,
        right_left_ratio=1.8,
    )
    return path, p


def test_paper_method_measures_the_true_periods_of_a_paper_like_recording(lego):
    """A detector test, not a test of the paper's numbers: on a synthetic recording like the
    paper's (1.8 s nominal, σ_T ≈ 9 ms, unequal ticks) the paper's method must find the
    true ticks, and its mean and σ of periods must be those of the true periods it timed.

    The bounds follow from the timing errors e of the periods (measured − true, from the
    known tick times): |mean(T + e) − mean(T)| ≤ rms(e) and |σ(T + e) − σ(T)| ≤ σ(e).
    """
    path, p = lego
    r = listen(path, method="paper", nominal_period_s=1.8)
    s = r.summary
    assert s.periods >= 120
    true_t = p.tick_time_s[~p.dropped]

    def nearest(t):
        i = np.clip(np.searchsorted(true_t, t), 1, true_t.size - 1)
        return np.where(np.abs(true_t[i] - t) < np.abs(true_t[i - 1] - t), i, i - 1)

    per = r.periods.period_s
    start = r.periods.start_s
    i0, i1 = nearest(start), nearest(start + per)
    assert np.all(i1 - i0 == 2)  # each period spans two beats: one true same-side interval
    true_per = true_t[i1] - true_t[i0]
    err = per - true_per
    # timing to the highest sample of a 3 kHz ringing tick: within a cycle or two
    assert rms(err) < 1e-3
    assert abs(s.mean_period_s - true_per.mean()) <= rms(err)
    assert abs(s.sigma_period_s - true_per.std(ddof=1)) <= err.std(ddof=1) * (1 + 1e-9)
    # and the true periods themselves are what the recording was made with: σ_T = 9 ms
    n = true_per.size
    assert true_per.std(ddof=1) == pytest.approx(0.009, rel=4 / np.sqrt(2 * n))
    # the threshold lies between the background and the quieter ticks' peaks
    noise = p.settings.noise_rms
    quiet_peak = p.settings.side_amplitudes[1]
    assert r.threshold is not None and 3 * noise < r.threshold < quiet_peak
    assert r.diagnostics["threshold_scan"]  # the compromise is recorded
    # every period kept is within 5 % of the mean; columns as `horolab simulate --out`
    per = r.periods.period_s
    assert np.all(np.abs(per - per.mean()) <= 0.05 * per.mean() * 1.001)
    assert list(r.periods.columns())[:2] == ["start_s", "period_s"]
    np.testing.assert_allclose(np.diff(r.periods.start_s)[:5], per[:5], rtol=1e-12)
    # a fixed threshold at the chosen level gives the same peaks
    r2 = listen(
        path, method="paper", nominal_period_s=1.8, settings=PaperSettings(threshold=r.threshold)
    )
    np.testing.assert_array_equal(r2.beats.time_s, r.beats.time_s)


def test_robust_method_on_the_paper_clock(lego):
    path, p = lego
    r = listen(path, nominal_period_s=1.8)
    err, wrong, side_ok = match(r, p)
    assert not wrong.any() and side_ok.all()
    assert rms(err) < 20e-6
    assert r.summary.sigma_period_s == pytest.approx(0.009, rel=4 / np.sqrt(2 * r.summary.periods))


def test_channel_and_time_range(tmp_path):
    mono = tmp_path / "mono.wav"
    p = render(mono, 1.0, 30.0, seed=50, snr_db=25.0, fmt_subtype="FLOAT")
    x, fs = sf.read(mono)
    rng = np.random.default_rng(0)
    stereo = np.column_stack([0.01 * rng.standard_normal(x.size), x])
    path = tmp_path / "stereo.wav"
    sf.write(path, stereo, fs, subtype="FLOAT")
    r = listen(path, channel=1, start_s=5.0, duration_s=20.0)
    err, wrong, _ = match(r, p)
    assert not wrong.any() and rms(err) < 20e-6
    assert 4.9 < r.beats.time_s[0] < 6.1 and r.beats.time_s[-1] < 25.0
    assert r.start_s == 5.0 and r.duration_s == pytest.approx(20.0)
    with pytest.raises(HorolabError, match="channel 2 does not exist"):
        listen(path, channel=2)
    with pytest.raises(HorolabError, match="no detectable beat"):
        listen(path, channel=0)
    with pytest.raises(HorolabError, match="past the end"):
        listen(path, channel=1, start_s=40.0)
