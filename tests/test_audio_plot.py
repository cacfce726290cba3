"""The listen plot: three labelled panels, drawn into a Figure, Axes, or a PNG file."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from horolab.audio import SynthSettings, iter_render, listen, plan, plot_listen, regular_ticks
from horolab.audio.wav import write_wav
from horolab.errors import HorolabError


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    path = tmp_path_factory.mktemp("plot") / "clock.wav"
    tt = regular_ticks(1.0, 30.0, rate_s_per_day=20.0, beat_error_ms=1.0, seed=1)
    p = plan(tt.time_s, tt.side, SynthSettings(knock_rate_hz=0.1), seed=2, duration_s=30.0)
    write_wav(path, iter_render(p), 44100)
    return listen(path, nominal_period_s=1.0)


def test_plot_into_a_new_figure_has_three_labelled_panels(result):
    fig = plot_listen(result)
    axes = fig.get_axes()
    assert len(axes) == 3
    for ax in axes:
        assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title()
        assert ax.get_legend() is not None
    assert "(s)" in axes[1].get_ylabel() and "(ms)" in axes[2].get_ylabel()
    assert fig.get_suptitle()


def test_plot_into_given_axes_and_to_a_png(result, tmp_path):
    fig = Figure()
    axes = fig.subplots(1, 3)
    assert plot_listen(result, list(axes)) is fig
    png = tmp_path / "plot.png"
    plot_listen(result, png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(HorolabError, match="--force"):
        plot_listen(result, png)
    plot_listen(result, png, force=True)
    with pytest.raises(HorolabError, match="three Axes"):
        plot_listen(result, list(axes)[:2])


def test_a_watch_with_resolved_sounds_gets_the_amplitude_panel(tmp_path):
    from horolab.audio.synth import BeatSounds

    path = tmp_path / "watch.wav"
    sounds = BeatSounds(amplitude_deg=260.0, lift_angle_deg=52.0, period_s=0.25)
    tt = regular_ticks(0.25, 12.0, seed=1)
    p = plan(tt.time_s, tt.side, SynthSettings(beat_sounds=sounds), seed=2, duration_s=12.0)
    write_wav(path, iter_render(p), 44100)
    r = listen(path, lift_angle_deg=52.0, progress=False)
    fig = plot_listen(r)
    axes = fig.get_axes()
    assert len(axes) == 4
    amp = axes[3]
    assert "amplitude (°)" == amp.get_ylabel() and amp.get_legend() is not None
    # the points are the beats' amplitudes
    ys = np.concatenate([ln.get_ydata() for ln in amp.get_lines()[:2]])
    ok = r.beats.accepted & np.isfinite(r.beats.amplitude_deg)
    assert ys.size == ok.sum()
    np.testing.assert_allclose(np.sort(ys), np.sort(r.beats.amplitude_deg[ok]))
    png = tmp_path / "watch.png"
    plot_listen(r, png)
    assert png.stat().st_size > 0
