"""The 'measured' clock of the figures: a real recording, or a synthetic one of the LEGO model.

With ``--recording FILE`` the periods come from that file (``horolab listen``, the
paper's fixed-threshold method). Without it, the LEGO preset is simulated, its ticks
rendered into a WAV (44.1 kHz, unequal left/right ticks, 20 dB SNR; cached) and that
recording analysed the same way — a stand-in for the paper's measurement, with a
known truth, and said so in every figure that uses it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeasuredRecord:
    periods_s: np.ndarray
    start_s: np.ndarray
    source: str
    listen: object | None = None
    wav_path: str | None = None
    truth_periods_s: np.ndarray | None = None
    real: bool = False


def measured_record(ctx) -> MeasuredRecord:
    """The measured record for ``ctx`` (see :func:`horolab.figures.recording.measured`)."""
    from . import recording

    return recording.measured(ctx)


def simulated_config(ctx) -> tuple[dict, str, dict | None]:
    """The model the figures' "simulated" panels run beside the measured clock.

    With a real recording (``--recording``) it is the twin fitted to that recording
    (:func:`horolab.fit.fit`: the LEGO model with its noise strength and Q fitted and
    its length brought to the measured mean period, made once per run); without one,
    the LEGO preset. Returns the configuration, a label, and the fitted parameters
    (None without a recording).
    """
    from .common import lego_config

    if ctx.recording is None:
        return lego_config(), "LEGO model", None
    if ctx._twin is None:
        from ..fit import fit

        meas = measured_record(ctx)
        result = fit(meas.periods_s, lego_config(), seed=ctx.seed, simulate_twin=False)
        params = {
            k: {key: v[key] for key in ("estimate", "ci_low", "ci_high", "constrained")}
            for k, v in result.parameters.items()
        }
        ctx._twin = (result.config, params)
    config, params = ctx._twin
    return config, "twin fitted to the recording", params
