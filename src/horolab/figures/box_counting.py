"""Fig. box: four steps of the box counting of E_T(t), occupied boxes marked.

The measured clock's total error (see :mod:`.measured`), scaled into the unit square
and covered by 2^k × 2^k boxes for four k; a box counts when it contains a point
(t_i, E_T,i), as the paper describes. The JSON has the counts at every level and the
dimension fitted over the chosen range, D = 2·Δlog M/Δlog N.
"""

from __future__ import annotations

from ..analysis import box_counting, total_error
from ..analysis.plots import plot_box_grid
from .base import Context, FigureOutput
from .common import new_figure
from .measured import measured_record

NAME = "box-counting"
LABEL = "fig_box"
TITLE = "Four steps of the box counting"
#: Only the measured clock: made once, whatever --seeds says.
SEEDED = False
CAPTION = (
    "Box counting of the total error E_T(t) of the measured clock: the curve in the unit "
    "square covered by 2^k × 2^k boxes for four k; occupied boxes (containing at least one "
    "point) are yellow. D is twice the slope of log M against log N."
)
LEVELS = (2, 3, 4, 5)


def compute(ctx: Context) -> FigureOutput:
    meas = measured_record(ctx)
    te = total_error(meas.periods_s, start_s=meas.start_s)
    t, e = te.time_s, te.error_s
    # fitted over the four levels shown (the paper's figure); the analysis default range
    # (points cover: stop where boxes would hold < 16 points on average) is given beside
    bc = box_counting(t, e, cover="points", k_min=LEVELS[0], k_max=LEVELS[-1])
    default = box_counting(t, e, cover="points")
    fig, axes = new_figure(ncols=2, nrows=2, width=10, height=9)
    for ax, k in zip(axes.flat, LEVELS, strict=True):
        plot_box_grid(bc, k, t, e, ax=ax)
        m = int(bc.n_occupied[k])
        ax.set_title(f"{2**k} × {2**k} = {4**k} boxes: M = {m} occupied")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("total error $E_T$ (s)")
    fig.suptitle(
        f"Box counting of E_T(t) ({meas.source}); D = {bc.dimension:.3f} ± "
        f"{bc.dimension_stderr:.3f} over k = {bc.k_min}…{bc.k_max}"
    )
    numbers = {
        "dimension": bc.dimension,
        "dimension_stderr": bc.dimension_stderr,
        "k_fitted": [int(bc.k_min), int(bc.k_max)],
        "levels_shown": list(LEVELS),
        "occupied": {int(k): int(m) for k, m in zip(bc.k, bc.n_occupied, strict=True)},
        "periods": int(meas.periods_s.size),
        "source": meas.source,
        "measured_real": meas.real,
        "dimension_default_range": default.dimension,
        "k_default_range": [int(default.k_min), int(default.k_max)],
        "dimension_segments_cover": box_counting(t, e, cover="segments").dimension,
    }
    table = {
        "k": bc.k.astype(float),
        "boxes_per_side": bc.boxes_per_side.astype(float),
        "boxes_total_N": bc.n_boxes.astype(float),
        "occupied_M": bc.n_occupied.astype(float),
        "fitted": ((bc.k >= bc.k_min) & (bc.k <= bc.k_max)).astype(float),
    }
    return FigureOutput(
        table, numbers, fig, {"cover": "points", "levels": list(LEVELS), "fit": "levels shown"}
    )
