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
