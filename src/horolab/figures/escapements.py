"""Fig. 6: N against ΔS for the grasshopper and the chronometer escapement, same pendulum.

The fig5 pendulum with Q = 4000 and the paper's white noise. The chronometer
(docs/model.md, C4) impulses once per period, along the motion, while |α| < 0.05 rad; its
torques are chosen so that it supplies the same energy per period as the
grasshopper at each grid point (M_c·2δ = 4·M_F0·α_r), so the two curves span the same ΔS.
"""

from __future__ import annotations

import numpy as np

from .accuracy_vs_entropy import draw_curves, grasshopper_clocks
from .base import Context, FigureOutput, clock_with, tidy
from .common import fig5_config, new_figure, torque_grid_Nm
from .regions import curve, ratio_at_equal_entropy, regions

NAME = "escapements"
LABEL = "fig_6"
TITLE = "Grasshopper against chronometer escapement"
CAPTION = (
    "N = (T̄/σ_T)² against the entropy per period for the grasshopper and a chronometer "
    "escapement (one impulse per period at |α| < 0.05 rad) on the same pendulum (fig5, "
    "Q = 4000, white noise 0.1 Ncm per 20 µs). The chronometer's torque is set to supply "
    "the same energy per period as the grasshopper at each point."
)
Q = 4000.0
HALF_WIDTH_RAD = 0.05


def compute(ctx: Context) -> FigureOutput:
    torques = torque_grid_Nm(ctx, 8, 40)
    periods = ctx.pick(150, 2000)
    transient = ctx.pick(10, 20)
    alpha_r = fig5_config()["escapement"]["alpha_r_rad"]
    chrono_torques = 4 * torques * alpha_r / (2 * HALF_WIDTH_RAD)
    grass = ctx.run(grasshopper_clocks(torques, Q, transient), periods)
    chrono = ctx.run(
        [
            clock_with(
                fig5_config(),
                pendulum={"quality_factor": Q},
                escapement={
                    "kind": "chronometer",
                    "torque_Nm": float(t),
                    "half_width_rad": HALF_WIDTH_RAD,
                    "swings": "one",
                },
                integration={"transient_periods": transient},
            )
            for t in chrono_torques
        ],
        periods,
    )
    curves = {"grasshopper": curve(torques, grass), "chronometer": curve(chrono_torques, chrono)}
    info = {k: regions(v) for k, v in curves.items()}
    fig, axes = new_figure(height=5.2)
    draw_curves(axes[0, 0], curves, info, "Accuracy vs entropy: grasshopper and chronometer")
    numbers = dict(info)
    ratio = ratio_at_equal_entropy(
        curves["chronometer"], curves["grasshopper"], info["chronometer"], info["grasshopper"]
    )
    numbers["N_ratio_chronometer_over_grasshopper_at_equal_entropy"] = ratio
    g, c = info["grasshopper"], info["chronometer"]
    diff = abs(g["slope_loglog"] - c["slope_loglog"])
    numbers["slope_difference"] = diff
    numbers["slope_difference_sigma"] = diff / float(
        np.hypot(g["slope_loglog_stderr"], c["slope_loglog_stderr"])
    )
    series = {
        name: {
            "torque_Nm": cv.torque_Nm,
            "entropy_per_period_J_per_K": cv.entropy_J_per_K,
            "accuracy_N": cv.accuracy_N,
            "accuracy_N_stderr": cv.accuracy_N_stderr,
            "amplitude_rad": cv.amplitude_rad,
            "counts_time": cv.counting.astype(float),
        }
        for name, cv in curves.items()
    }
    settings = {
        "Q": Q,
        "grasshopper_torques_Nm": torques.tolist(),
        "chronometer_torques_Nm": chrono_torques.tolist(),
        "chronometer_half_width_rad": HALF_WIDTH_RAD,
        "periods_per_point": periods,
    }
    return FigureOutput(tidy(**series), numbers, fig, settings)
