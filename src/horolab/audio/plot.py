"""The picture a horologist expects: waveform with ticks, period series, paper strip and,
when the sounds inside the beats were resolved, the amplitude (or lift time) against time.

Uses matplotlib's object interface (no pyplot state), so it works on any backend; a
file name renders with Agg.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import HorolabError
from ..io import check_writable

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .listen import ListenResult

SIDE_COLOURS = {1: "tab:blue", -1: "tab:orange"}
SIDE_NAMES = {1: "tick (+1, louder)", -1: "tock (−1)"}


def _residuals(result: ListenResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How far each beat is ahead of a perfect clock at the nominal beat, ms (the paper strip)."""
    b = result.beats
    m = b.accepted
    t, n, s = b.time_s[m], b.beat_number[m], b.side[m]
    if t.size == 0:
        return t, t, s
    beat = 0.5 * result.summary.nominal_period_s
    lead = (n - n[0]) * beat - (t - t[0])
    lead = lead - np.mean(lead)
    return t, lead * 1e3, s


def plot_listen(
    result: ListenResult,
    target: Figure | Sequence[Any] | str | os.PathLike[str] | None = None,
    title: str | None = None,
    force: bool = False,
) -> Figure:
    """Plot a :class:`~horolab.audio.listen.ListenResult`.

    Parameters
    ----------
    result : what :func:`horolab.audio.listen` returned.
    target : None (a new Figure), a matplotlib Figure (drawn into; cleared first), a
        sequence of three Axes (four for the amplitude panel), or a file name (.png,
        .pdf, .svg) to write. A new figure has the amplitude panel when the lift time
        was measured.
    title : figure title (default: file, method and the main numbers).
    force : overwrite an existing file.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    path = None
    axes = None
    a = result.amplitude
    has_lift = a is not None and a.lift_time_ms is not None
    panels = 4 if has_lift else 3
    size = (10, 12) if has_lift else (10, 9)
    if isinstance(target, (str, os.PathLike)):
        path = check_writable(target, force)
        fig = Figure(figsize=size, layout="constrained")
    elif target is None:
        fig = Figure(figsize=size, layout="constrained")
    elif isinstance(target, Figure):
        fig = target
        fig.clear()
    else:
        axes = list(target)
        if len(axes) not in (3, 4):
            raise HorolabError(
                "plot_listen needs three Axes (waveform, periods, paper strip) or four "
                "(and amplitude)"
            )
        fig = axes[0].figure
    if axes is None:
        axes = list(fig.subplots(panels, 1))
    ax_w, ax_p, ax_s = axes[:3]
    if len(axes) == 4:
        _amplitude_panel(axes[3], result)
    s = result.summary

    # 1. waveform with detected ticks
    ex = result.excerpt
    if ex is not None and ex.samples.size:
        step = max(1, ex.samples.size // 20000)
        tt = ex.time_s
        y = ex.samples
        if step > 1:  # min/max decimation keeps the ticks visible
            n = (y.size // step) * step
            yy = y[:n].reshape(-1, step)
            tt = np.repeat(tt[:n:step], 2)
            y = np.column_stack([yy.min(axis=1), yy.max(axis=1)]).ravel()
        ax_w.plot(
            tt,
            y,
            color="0.35",
            lw=0.6,
            label="signal" + (" (high-passed)" if result.method == "robust" else ""),
        )
        lo, hi = ex.start_s, ex.start_s + ex.samples.size / ex.sample_rate_hz
        b = result.beats
        shown = (b.time_s >= lo) & (b.time_s <= hi)
        # scale to the ticks, not to a knock
        near = np.zeros(ex.samples.size, dtype=bool)
        for tk in b.time_s[shown]:
            i = int((tk - lo) * ex.sample_rate_hz)
            near[max(i - 50, 0) : i + int(0.02 * ex.sample_rate_hz)] = True
        top = float(np.max(np.abs(ex.samples[near]))) if near.any() else 1.0
        top = top or 1.0
        ax_w.set_ylim(-1.3 * top, 1.3 * top)
        for side in (1, -1):
            m = shown & (b.side == side)
            if m.any():
                ax_w.plot(
                    b.time_s[m],
                    np.full(int(m.sum()), 1.15 * top),
                    "v",
                    ms=7,
                    color=SIDE_COLOURS[side],
                    label=SIDE_NAMES[side],
                )
                for tk in b.time_s[m]:
                    ax_w.axvline(tk, color=SIDE_COLOURS[side], lw=0.8, alpha=0.35, zorder=0)
        if result.threshold is not None:
            ax_w.axhline(
                result.threshold,
                color="tab:red",
                ls="--",
                lw=0.8,
                label=f"threshold {result.threshold:.3g}",
            )
        ax_w.legend(loc="upper right", fontsize=8)
    ax_w.set_xlabel("time (s)")
    ax_w.set_ylabel("signal (full scale)")
    ax_w.set_title("waveform and detected beats")

    # 2. period series
    p = result.periods
    if len(p):
        ax_p.plot(p.start_s, p.period_s, ".", ms=3, color="tab:blue", label="period (side +1)")
        ax_p.axhline(s.mean_period_s, color="tab:red", lw=1, label=f"mean {s.mean_period_s:.6f} s")
        ax_p.axhline(
            s.nominal_period_s, color="k", ls=":", lw=1, label=f"nominal {s.nominal_period_s:.6g} s"
        )
        ax_p.legend(loc="best", fontsize=8)
    ax_p.set_xlabel("time (s)")
    ax_p.set_ylabel("period (s)")
    ax_p.set_title(f"periods: σ = {_fmt(s.sigma_period_s * 1e3, 'ms', '.4g')}")

    # 3. paper strip
    t, r, sd = _residuals(result)
    for side in (1, -1):
        m = sd == side
        if m.any():
            ax_s.plot(t[m], r[m], ".", ms=3, color=SIDE_COLOURS[side], label=SIDE_NAMES[side])
    if t.size:
        ax_s.legend(loc="best", fontsize=8)
    ax_s.set_xlabel("time (s)")
    ax_s.set_ylabel("lead over a perfect clock (ms)")
    ax_s.set_title(
        f"paper strip: rising = gaining (rate {_fmt(s.rate_s_per_day, 's/day', '+.2f')}); "
        f"the lines are 2 × beat error apart ({_fmt(s.beat_error_ms, 'ms', '.3f')})"
    )
    if title is None:
        title = (
            f"{Path(result.info.path).name} — {result.method} method: "
            f"{s.beats_per_hour:.1f} beats/h, rate {_fmt(s.rate_s_per_day, 's/day', '+.2f')}, "
            f"beat error {_fmt(s.beat_error_ms, 'ms', '.3f')}; {s.beats_found} beats, "
            f"{s.beats_missed} missed, {s.beats_rejected} rejected"
        )
    fig.suptitle(title, fontsize=10)
    if path is not None:
        _save(fig, path)
    return fig


def _amplitude_panel(ax, result: ListenResult) -> None:
    """Amplitude (or, without a lift angle, lift time) of every beat against time."""
    b, a = result.beats, result.amplitude
    values = b.amplitude_deg if b.amplitude_deg is not None else b.lift_time_s
    is_amp = b.amplitude_deg is not None
    if values is not None:
        v = values if is_amp else 1e3 * values
        for side in (1, -1):
            m = b.accepted & (b.side == side) & np.isfinite(v)
            if m.any():
                ax.plot(
                    b.time_s[m], v[m], ".", ms=3, color=SIDE_COLOURS[side], label=SIDE_NAMES[side]
                )
        mean = None if a is None else (a.amplitude_deg if is_amp else a.lift_time_ms)
        if mean is not None:
            ax.axhline(
                mean,
                color="tab:red",
                lw=1,
                label=f"mean {mean:.1f}" if is_amp else f"mean {mean:.3f} ms",
            )
        if ax.get_lines():
            ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("time (s)")
    if is_amp:
        ax.set_ylabel("amplitude (°)")
        ax.set_title(f"amplitude from the lift time, lift angle {a.lift_angle_deg:g}°")
    else:
        ax.set_ylabel("lift time (ms)")
        reason = "" if a is None or a.amplitude_reason is None else f": {a.amplitude_reason}"
        ax.set_title(f"lift time (no amplitude{reason})")


def _fmt(x: float, unit: str, spec: str) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:{spec}} {unit}"


def _save(fig, path: Path) -> None:
    """Render with Agg and write atomically."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from ..io import atomic_write_bytes

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fmt = path.suffix.lstrip(".").lower() or "png"
    try:
        fig.savefig(buf, format=fmt, dpi=120)
    except ValueError as exc:
        raise HorolabError(f"{path}: cannot write a plot in this format ({exc})") from None
    atomic_write_bytes(path, buf.getvalue(), force=True)
