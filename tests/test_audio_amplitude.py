"""Lift time and balance amplitude against synthetic watches with known truth (fixed seeds).

The criterion is that of issue 15: amplitude within 2 % of the truth at 20 dB SNR, for
watches of 18,000 to 36,000 beats per hour, amplitudes of 180° to 320° and lift angles of
44° to 58° (a few cases here; ``benchmarks/bench_audio.py`` covers the grid).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from horolab.audio import SynthSettings, iter_render, listen, plan, regular_ticks, write_wav
from horolab.audio.calibres import CALIBRES, calibre
from horolab.audio.lift import amplitude_from_lift, check_lift_angle, lift_from_amplitude
from horolab.audio.synth import BeatSounds, synthesize
from horolab.cli import main
from horolab.errors import HorolabError
from horolab.io import read_table

FS = 44100


def watch(path, bph, amplitude_deg, lift_deg, seconds=20.0, snr_db=20.0, seed=1):
    period = 7200.0 / bph
    sounds = BeatSounds(amplitude_deg=amplitude_deg, lift_angle_deg=lift_deg, period_s=period)
    tt = regular_ticks(period, seconds, rate_s_per_day=4.0, beat_error_ms=0.4, seed=seed)
    p = plan(
        tt.time_s,
        tt.side,
        SynthSettings(sample_rate_hz=FS, snr_db=snr_db, beat_sounds=sounds),
        seed=seed + 1,
        duration_s=seconds,
    )
    write_wav(path, iter_render(p, 8 * 65536), FS, "PCM_16")
    return sounds


# ---- the formula and the synthetic truth ----------------------------------------------


def test_lift_time_is_the_time_harmonic_motion_takes_through_the_lift_angle():
    # θ(t) = A·sin(2πt/T): solve θ = ±λ/2 numerically, independent of the closed form
    for a_deg, lam, period in ((180.0, 58.0, 0.4), (275.0, 52.0, 0.25), (320.0, 44.0, 0.2)):
        s = BeatSounds(amplitude_deg=a_deg, lift_angle_deg=lam, period_s=period)

        def theta(t, target, a=a_deg, per=period):
            return a * math.sin(2 * math.pi * t / per) - target

        t_plus = brentq(theta, 0.0, period / 4, args=(lam / 2,), xtol=1e-15)
        t_minus = brentq(theta, -period / 4, 0.0, args=(-lam / 2,), xtol=1e-15)
        assert s.lift_time_s == pytest.approx(t_plus - t_minus, rel=1e-12)
        assert lift_from_amplitude(a_deg, period, lam) == pytest.approx(s.lift_time_s, rel=1e-14)
        back = amplitude_from_lift(s.lift_time_s, period, lam)
        assert float(back) == pytest.approx(a_deg, rel=1e-12)


def test_amplitude_is_nan_outside_a_half_period():
    a = amplitude_from_lift(np.array([-1e-3, 0.0, 0.2, 0.3, np.nan]), 0.4, 52.0)
    assert np.all(np.isnan(a))


def test_beat_sounds_start_at_the_unlock_impulse_and_drop():
    s = BeatSounds(amplitude_deg=250.0, lift_angle_deg=50.0, period_s=0.25)
    st = SynthSettings(sample_rate_hz=FS, snr_db=None, amplitude_jitter=0.0, beat_sounds=s)
    t0 = 0.1 + 0.3 / FS
    x = synthesize(np.array([t0]), np.array([1]), st, seed=1, duration_s=0.2)
    n = np.arange(x.size) / FS
    for off, sound in zip(s.offsets_s, (s.unlock, s.impulse, s.drop), strict=True):
        start = t0 + off
        # each sound adds its own ringing from its start on: the beat minus the sounds
        # before it is silent before ``start`` and sounds within half a cycle after it
        earlier = sum(
            h * w.waveform(n - t0 - o)
            for o, h, w in zip(s.offsets_s, s.heights, (s.unlock, s.impulse, s.drop), strict=True)
            if o < off
        )
        rest = x - st.side_amplitudes[0] * earlier / max(s.heights)
        assert np.all(np.abs(rest[n < start]) < 1e-12)
        assert np.any(np.abs(rest[(n >= start) & (n < start + 0.5 / sound.frequency_hz)]) > 1e-3)
    assert s.offsets_s[2] == pytest.approx(s.lift_time_s)
    # the loudest sound has the tick's peak; samples miss it by at most half a sample
    # (a factor cos(πf/fs)·exp(−1/(2·fs·τ)) = 0.94 for the drop)
    peak = float(np.max(np.abs(x))) / st.side_amplitudes[0]
    assert 0.93 < peak <= 1.0 + 1e-12


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lift_angle_deg": 0.0}, "lift angle"),
        ({"lift_angle_deg": 130.0}, "lift angle"),
        ({"amplitude_deg": 20.0}, "balance amplitude"),
        ({"amplitude_deg": 400.0}, "balance amplitude"),
        ({"impulse_fraction": 1.0}, "impulse fraction"),
        ({"period_s": -1.0}, "balance period"),
    ],
)
def test_beat_sounds_refuse_impossible_watches(kwargs, message):
    with pytest.raises(HorolabError, match=message):
        BeatSounds(**kwargs)


# ---- amplitude measured against the truth ----------------------------------------------


@pytest.mark.parametrize(
    ("bph", "amplitude_deg", "lift_deg"),
    [(18000, 180.0, 58.0), (28800, 290.0, 52.0), (36000, 320.0, 44.0)],
)
def test_amplitude_within_two_percent_at_20_db(tmp_path, bph, amplitude_deg, lift_deg):
    path = tmp_path / "watch.wav"
    truth = watch(path, bph, amplitude_deg, lift_deg)
    r = listen(path, lift_angle_deg=lift_deg, progress=False)
    a = r.amplitude
    assert a.amplitude_reason is None
    assert a.amplitude_beats >= 0.95 * r.summary.beats_found
    assert abs(a.amplitude_deg / amplitude_deg - 1) < 0.02
    # lift time: within 4 standard errors of the mean, plus the onset's resolution on
    # a ×16 up-sampled template (1/16 sample, 1.4 µs at 44.1 kHz) for each of two sounds
    se_ms = a.lift_time_ms_sd / math.sqrt(a.amplitude_beats)
    assert abs(a.lift_time_ms - 1e3 * truth.lift_time_s) < 4 * se_ms + 2 * 1e3 / (16 * FS)
    # the per-beat values are what the summary averages
    ok = r.beats.accepted & np.isfinite(r.beats.amplitude_deg)
    assert np.mean(r.beats.amplitude_deg[ok]) == pytest.approx(a.amplitude_deg, rel=1e-12)


def test_one_sound_per_beat_gives_a_null_amplitude_with_the_reason(tmp_path):
    path = tmp_path / "clock.wav"
    tt = regular_ticks(0.25, 20.0, seed=1)
    p = plan(tt.time_s, tt.side, SynthSettings(sample_rate_hz=FS), seed=2, duration_s=20.0)
    write_wav(path, iter_render(p, 8 * 65536), FS, "PCM_16")
    r = listen(path, lift_angle_deg=52.0, progress=False)
    assert r.amplitude.amplitude_deg is None
    assert "cannot be separated" in r.amplitude.amplitude_reason
    assert np.all(np.isnan(r.beats.lift_time_s))


def test_without_a_lift_angle_only_the_lift_time(tmp_path):
    path = tmp_path / "watch.wav"
    truth = watch(path, 21600, 250.0, 53.0, seconds=15.0)
    r = listen(path, progress=False)
    assert r.amplitude.amplitude_deg is None and r.amplitude.lift_angle_deg is None
    assert "no lift angle" in r.amplitude.amplitude_reason
    assert r.amplitude.lift_time_ms == pytest.approx(1e3 * truth.lift_time_s, rel=0.005)
    assert r.beats.amplitude_deg is None


def test_calibre_table():
    for c in CALIBRES:
        assert 0 < c.lift_angle_deg <= 120 and c.source
        assert calibre(c.name) is c
    assert calibre("eta2824-2").lift_angle_deg == 50.0
    assert calibre("NH35A").name == "Seiko NH35"
    assert calibre("unitas 6497").lift_angle_deg == 44.0
    with pytest.raises(HorolabError, match="unknown calibre"):
        calibre("ETA 9999")
    for bad in (0, -5.0, 120.5, math.nan, math.inf, True, "52"):
        with pytest.raises(HorolabError, match="lift angle"):
            check_lift_angle(bad)
    assert check_lift_angle(120) == 120.0


# ---- the command line ----------------------------------------------------------------


@pytest.fixture(scope="module")
def seiko(tmp_path_factory):
    d = tmp_path_factory.mktemp("amp")
    rc = main(
        [
            "synth-audio",
            str(d / "nh35.wav"),
            "--bph",
            "21600",
            "--amplitude-deg",
            "240",
            "--lift-angle",
            "53",
            "--duration",
            "20",
            "--seed",
            "5",
        ]
    )
    assert rc == 0
    return d / "nh35.wav"


def test_listen_reports_amplitude_in_json_and_the_beats_table(capsys, seiko, tmp_path):
    capsys.readouterr()
    out = tmp_path / "beats.csv"
    assert main(["listen", str(seiko), "--calibre", "Seiko NH35", "--json", "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("amplitude_deg", "amplitude_deg_sd", "lift_time_ms", "lift_angle_deg"):
        assert key in d
    assert d["calibre"] == "Seiko NH35" and d["lift_angle_deg"] == 53.0
    assert abs(d["amplitude_deg"] / 240.0 - 1) < 0.02
    table = read_table(out)
    assert {"lift_time_ms", "amplitude_deg"} <= set(table)
    truth = json.loads(seiko.with_name("nh35.wav.json").read_text())
    lift_ms = 1e3 * truth["settings"]["beat_sounds"]["lift_time_s"]
    assert np.nanmedian(table["lift_time_ms"]) == pytest.approx(lift_ms, rel=0.005)


def test_listen_text_summary_shows_the_amplitude(capsys, seiko):
    capsys.readouterr()
    assert main(["listen", str(seiko), "--lift-angle", "53"]) == 0
    out = capsys.readouterr().out
    assert "amplitude" in out and "lift time" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--lift-angle", "-5"], "lift angle"),
        (["--lift-angle", "0"], "lift angle"),
        (["--lift-angle", "500"], "lift angle"),
        (["--lift-angle", "nan"], "lift angle"),
        (["--calibre", "Rolex 9999"], "unknown calibre"),
        (["--calibre", "ETA 2824", "--lift-angle", "50"], "not both"),
        (["--lift-angle", "50", "--no-lift"], "--no-lift"),
    ],
)
def test_bad_lift_options_give_one_line_and_status_2(capsys, seiko, argv, message):
    capsys.readouterr()
    rc = main(["listen", str(seiko), *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and message in err and "Traceback" not in err


def test_synth_audio_needs_both_amplitude_and_lift_angle(capsys, tmp_path):
    rc = main(["synth-audio", str(tmp_path / "x.wav"), "--amplitude-deg", "250"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "go together" in err
