"""The twin: a fitted configuration simulated in full, in its stochastic steady state.

Each twin clock starts at rest at an amplitude drawn from the stationary law of the
linear-noise model, N(A*, s_a² / (1 − ρ²)): a clock of high Q whose amplitude
fluctuates takes ≈ Q/2π periods to reach that spread from a noiseless start, so a
start on the limit cycle would compare a drifting transient with the measurement.
The twins run as ensembles (the lane kernel) through any executor with a ``map``
method — local processes or a Dask cluster — in batches; the numbers do not depend
on how the batches are cut, since each twin has its own seed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..config import clock_from_config
from ..simulate import simulate, simulate_ensemble
from .lna import LinearPeriodModel
from .params import NOISE_STRENGTH_KEYS, with_values
from .statistics import period_statistics


def twin_configs(
    config: dict[str, Any], model: LinearPeriodModel, n: int, rng: np.random.Generator
) -> list[dict[str, Any]]:
    """``n`` configurations of the twin, each starting on the noisy steady state.

    The centre is the engine's own noiseless limit cycle (found by its return map),
    not the linear model's energy balance, which misses the escapement's change of the
    orbit at first order in M/(m g L A): a start off the engine's limit cycle by a few
    of the amplitude's standard deviations would relax for ≈ Q/2π periods in every twin.
    """
    from ..engine.driver import start_amplitude_rad

    clock = clock_from_config(config)
    centre = model.amplitude_rad
    if clock.integration.start == "limit-cycle":
        centre = start_amplitude_rad(clock)
    # a biased noise (the paper's literal Maxwell–Boltzmann torque) moves the centre of
    # the swing to sin α0 = ⟨M_N⟩/(m g L): a start at rest at +A would swing A − α0
    # about it, and relax back for Q/2π periods
    centre += math.asin(clock.noise.mean_torque_Nm() / clock.pendulum.gravity_torque_Nm)
    sd = model.amplitude_sd_rad
    threshold = clock.escapement.threshold_amplitude_rad()
    out = []
    for a in centre + sd * rng.standard_normal(n):
        start = max(float(a), threshold * (1 + 1e-6), 1e-6)
        cfg = with_values(config, {"integration.initial_amplitude_rad": start})
        cfg["integration"]["start"] = "amplitude"
        out.append(cfg)
    return out


def engine_period_s(config: dict[str, Any], amplitude_rad: float) -> float:
    """The engine's noiseless period of ``config`` at ``amplitude_rad``, s.

    The linear model's period (the exact free period plus Airy's first-order escapement
    error) misses the escapement's error at second order in the amplitude and the
    integrator's own; this is the fixed-step engine's, with the noise's strength
    scaled by 1e-12 (the same compiled kernel as the twins), over a few periods.
    """
    cfg = with_values(config, {"integration.initial_amplitude_rad": amplitude_rad})
    cfg["integration"]["start"] = "amplitude"
    cfg["integration"]["transient_periods"] = 1
    noise = cfg.get("noise", {})
    for key in NOISE_STRENGTH_KEYS.get(noise.get("kind", "none"), ()):
        if noise.get(key) is not None:
            noise[key] = noise[key] * (1e-12 if key != "intensity_N2m2s" else 1e-24)
    result = simulate(clock_from_config(cfg), periods=4, seed=0, progress=False)
    return float(np.mean(result.periods["period_s"]))


def run_twins(task: tuple) -> list[dict[str, Any]]:
    """Simulate one batch of twins; what every executor runs.

    ``task`` is ``(configs, periods, seeds, factors)``; returns, per twin, its
    ``statistics`` and ``periods_s`` (a list of floats).
    """
    configs, periods, seeds, factors = task
    clocks = [clock_from_config(c) for c in configs]
    results = simulate_ensemble(clocks, periods=periods, seeds=seeds, progress=False)
    rows = []
    for r in results:
        p = np.asarray(r.periods["period_s"], dtype=float)
        rows.append({"statistics": period_statistics(p, factors), "periods_s": p.tolist()})
    return rows


def simulate_twins(
    configs: list[dict[str, Any]],
    periods: int,
    seeds: list[np.random.SeedSequence],
    factors: tuple[int, ...],
    executor: Any | None,
    batches: int = 1,
) -> list[dict[str, Any]]:
    """Every twin of ``configs``, in ``batches`` tasks through ``executor`` (None: here)."""
    idx = np.array_split(np.arange(len(configs)), max(1, min(batches, len(configs))))
    tasks = [
        ([configs[i] for i in part], periods, [seeds[i] for i in part], factors)
        for part in idx
        if part.size
    ]
    mapper = map if executor is None else executor.map
    # executors yield tasks as they finish: put them back in order, so that statistics
    # over the twins do not depend (in their last bits) on which worker finished first
    done = sorted(mapper(_run_indexed, list(enumerate(tasks))), key=lambda r: r[0])
    return [row for _, rows in done for row in rows]


def _run_indexed(item: tuple[int, tuple]) -> tuple[int, list[dict[str, Any]]]:
    """``run_twins`` of one numbered task (picklable by reference for worker processes)."""
    index, task = item
    return index, run_twins(task)
