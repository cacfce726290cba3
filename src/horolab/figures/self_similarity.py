"""Fig. 7: E_T(t) of the measured clock, with a magnified part that looks like the whole.

The inset is one eighth of the record (the stretch with the largest excursion),
rescaled to the same box; the box-counting dimensions of the whole and of the part
measure how alike they are (for a self-affine curve they agree).
"""

from __future__ import annotations

import numpy as np

from ..analysis import box_counting, total_error
from .base import Context, FigureOutput, tidy
from .common import new_figure
from .measured import measured_record

NAME = "self-similarity"
LABEL = "fig_7"
TITLE = "Self-similarity of the total error"
#: Only the measured clock: made once, whatever --seeds says.
SEEDED = False
CAPTION = (
    "The total error E_T(t) of the measured clock; inset: one eighth of the record magnified "
    "to the full size. Box-counting dimensions of both are given."
)


def compute(ctx: Context) -> FigureOutput:
    meas = measured_record(ctx)
    te = total_error(meas.periods_s, start_s=meas.start_s)
    t, e = te.time_s, te.error_s
    n = t.size
    w = max(n // 8, 8)
    starts = np.arange(0, n - w + 1, max(w // 4, 1))
    spans = [np.ptp(e[s : s + w]) for s in starts]
    s0 = int(starts[int(np.argmax(spans))])
    ts, es = t[s0 : s0 + w], e[s0 : s0 + w]
    # the polyline cover: a short stretch has too few points for the points cover
    whole = box_counting(t, e, cover="segments")
    part = box_counting(ts, es, cover="segments")
    fig, axes = new_figure(height=5.0)
    ax = axes[0, 0]
    ax.plot(t / 60, e * 1e3, lw=0.8, color="C0")
    ax.axvspan(ts[0] / 60, ts[-1] / 60, color="C1", alpha=0.15, label="magnified in the inset")
    ax.set_xlabel("time t (min)")
    ax.set_ylabel("total error $E_T$ (ms)")
    ax.set_title(f"Total error of the measured clock ({meas.source})")
    ax.legend(loc="lower left", fontsize=8)
    ins = ax.inset_axes([0.6, 0.6, 0.37, 0.36])
    ins.plot(ts / 60, es * 1e3, lw=0.8, color="C1")
    ins.set_title(
        f"×{n // w} in time: D = {part.dimension:.2f} (whole: {whole.dimension:.2f})", fontsize=7
    )
    ins.tick_params(labelsize=6)
    numbers = {
        "dimension_whole": whole.dimension,
        "dimension_whole_stderr": whole.dimension_stderr,
        "dimension_part": part.dimension,
        "dimension_part_stderr": part.dimension_stderr,
        "dimension_difference_sigma": abs(whole.dimension - part.dimension)
        / float(np.hypot(whole.dimension_stderr, part.dimension_stderr)),
        "part_fraction": w / n,
        "part_start_s": float(ts[0]),
        "periods": int(meas.periods_s.size),
        "source": meas.source,
        "measured_real": meas.real,
    }
    series = tidy(whole={"time_s": t, "error_s": e}, part={"time_s": ts, "error_s": es})
    return FigureOutput(series, numbers, fig, {"cover": "segments", "part_fraction": w / n})
