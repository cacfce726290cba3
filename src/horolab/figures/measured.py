"""The 'measured' clock of the figures: a real recording, or a synthetic one of the LEGO model.

With ``--recording FILE`` the periods come from that file (``horolab listen``, the
paper's fixed-threshold method). Without it, the LEGO preset is simulated, its ticks
rendered into a WAV (44.1 kHz, unequal left/right ticks, 20 dB SNR; cached) and that
recording analysed the same way — a stand-in for the paper's measurement, with a
known truth, and said so in every figure that uses it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..audio import SynthSettings, listen, plan, write_wav
from ..audio.synth import iter_render
from .base import Context, clock_with
from .common import lego_config

#: The nominal period of the LEGO clock (s), and how its synthetic recording is rendered.
NOMINAL_PERIOD_S = 1.8
SYNTH = SynthSettings(sample_rate_hz=44100, snr_db=20.0, right_left_ratio=1.6)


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
    """The measured record for ``ctx`` (see :func:`measured`)."""
    return measured(ctx)


def simulated_config(ctx) -> tuple[dict, str, dict | None]:
    """The model the figures' "simulated" panels run beside the measured clock.

    With a real recording (``--recording``) it is the twin fitted to that recording
    (:func:`horolab.fit.fit`: the LEGO model with its noise strength and Q fitted and
    its length brought to the measured mean period, made once per run); without one,
    the LEGO preset. Returns the configuration, a label, and the fitted parameters
    (None without a recording).
    """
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


def _synthetic(ctx: Context) -> tuple[Path, object]:
    periods = ctx.pick(150, 2000)
    run = ctx.run_one(clock_with(lego_config()), periods)
    t = np.asarray(run.ticks["time_s"], dtype=float)
    side = np.asarray(run.ticks["side"], dtype=np.int64)
    t0 = t[0] - 0.5
    key = hashlib.sha256(f"{run.seed}{periods}{SYNTH}{t.size}{t[-1]!r}".encode()).hexdigest()[:24]
    path = ctx.cache_dir / f"recording-{key}.wav"
    if not path.is_file():
        ctx.cache_dir.mkdir(parents=True, exist_ok=True)
        p = plan(t - t0, side, SYNTH, seed=np.random.SeedSequence(ctx.seed, spawn_key=(2,)))
        write_wav(path, iter_render(p), SYNTH.sample_rate_hz, force=True)
    return path, run


def measured(ctx: Context) -> MeasuredRecord:
    """The measured clock (cached on ``ctx`` for the rest of the run)."""
    cached = getattr(ctx, "_measured", None)
    if cached is not None:
        return cached
    truth = None
    if ctx.recording is not None:
        path = ctx.recording
        source = f"recording {path.name}, paper's method"
    else:
        path, run = _synthetic(ctx)
        truth = np.asarray(run.periods["period_s"])
        source = "synthetic recording of the LEGO model, paper's method"
    res = listen(path, method="paper", nominal_period_s=NOMINAL_PERIOD_S, progress=False)
    rec = MeasuredRecord(
        periods_s=np.asarray(res.periods.period_s, dtype=float),
        start_s=np.asarray(res.periods.start_s, dtype=float),
        source=source,
        listen=res,
        wav_path=str(path),
        truth_periods_s=truth,
        real=ctx.recording is not None,
    )
    ctx._measured = rec
    return rec
