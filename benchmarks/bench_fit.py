"""``horolab fit``: speed, calibration of its intervals on full simulations, model choice.

1. Speed: a 2,000-period fit of the paper's Fig. 5 clock with two free parameters
   (noise strength and Q) and 16 twins, the first call's JIT (or cache load) of the
   twins' kernel timed apart. Target: under 2 minutes.
2. Coverage: clocks simulated in full by the engine with known parameters (white and
   Maxwell–Boltzmann noise, Q = 1000 and 4000), only their periods kept, each fitted
   back; how often each 90 % interval holds the truth (± its binomial standard error),
   and the goodness-of-fit p-values against the uniform law (KS).
3. Model choice: the Q = 4000 clocks of each noise fitted with both noise models; how
   often the larger maximum likelihood picks the noise that made the data.
4. The twin's statistics against the measured ones, in units of the twins' spread.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy import stats

from horolab.config import apply_set, clock_from_config, load_preset
from horolab.fit import fit, linear_period_model
from horolab.fit.statistics import adev_factors
from horolab.fit.twin import run_twins, twin_configs
from horolab.simulate import simulate_ensemble

CLOCKS = 40  # per case
PERIODS = 1500
STEPS = 300


def _config(noise: str, q: float) -> dict:
    cfg = apply_set(load_preset("fig5"), f"pendulum.quality_factor={q}")
    if noise == "maxwell-boltzmann":
        cfg = apply_set(cfg, "noise.kind=maxwell-boltzmann")
        # the paper's literal (biased) torque, scaled to the white noise's 0.1 Ncm per step
        unit = clock_from_config(apply_set(cfg, "noise.amplitude_Nm=1.0")).noise
        cfg = apply_set(cfg, f"noise.amplitude_Nm={1e-3 / unit.std_torque_Nm(2e-5)!r}")
    return cfg


def _truth(cfg: dict) -> dict[str, float]:
    key = "noise.std_Nm" if cfg["noise"]["kind"] == "white" else "noise.amplitude_Nm"
    return {
        key: cfg["noise"][key.split(".")[1]],
        "pendulum.quality_factor": cfg["pendulum"]["quality_factor"],
    }


def _measure(cfg: dict, n: int, seed: int) -> list[np.ndarray]:
    """n clocks in their stochastic steady state (as a clock that has run for a while
    is measured): each starts at an amplitude drawn from the stationary law around the
    engine's limit cycle, as the twins do."""
    model = linear_period_model(clock_from_config(cfg))
    configs = twin_configs(cfg, model, n, np.random.default_rng(seed))
    clocks = [clock_from_config(c) for c in configs]
    seeds = np.random.SeedSequence(seed).spawn(n)
    results = simulate_ensemble(clocks, periods=PERIODS, seeds=seeds, progress=False)
    return [np.asarray(r.periods["period_s"]) for r in results]


def _speed() -> tuple[list[dict], dict]:
    cfg = _config("white", 4000.0)
    t0 = time.perf_counter()
    run_twins(([cfg], 3, [np.random.SeedSequence(0)], (1, 2, 4)))
    jit = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_twins(([cfg], 3, [np.random.SeedSequence(1)], (1, 2, 4)))
    warm = time.perf_counter() - t0
    measured = _measure(cfg, 1, 2024)[0]
    p2000 = np.concatenate([measured, _measure(cfg, 1, 2025)[0]])[:2000]
    t0 = time.perf_counter()
    r = fit(p2000, _config("white", 1000.0), seed=1, twins=16)
    total = time.perf_counter() - t0
    rows = [
        {"what": "first twin call (JIT or cache load)", "s": jit, "warm call s": warm},
        {
            "what": "2,000-period fit, 2 free, 16 twins (target < 120 s)",
            "s": total,
            "warm call s": "",
        },
    ]
    for k, v in r.timings_s.items():
        rows.append({"what": f"  of which: {k}", "s": v, "warm call s": ""})
    return rows, r.to_dict()


def _coverage() -> tuple[list[dict], list[dict], dict]:
    rows, pvals, data = [], [], {}
    for case, (noise, q) in enumerate(
        [
            ("white", 4000.0),
            ("white", 1000.0),
            ("maxwell-boltzmann", 4000.0),
            ("maxwell-boltzmann", 1000.0),
        ]
    ):
        cfg = _config(noise, q)
        truth = _truth(cfg)
        series = _measure(cfg, CLOCKS, 7000 + case)
        data[(noise, q)] = series
        hits = dict.fromkeys(truth, 0)
        constrained = dict.fromkeys(truth, 0)
        widths = {k: [] for k in truth}
        t0 = time.perf_counter()
        for i, p in enumerate(series):
            r = fit(p, cfg, seed=i, steps=STEPS, simulate_twin=False)
            pvals.append(r.goodness_of_fit["p_value"])
            for key, value in truth.items():
                par = r.parameters[key]
                hits[key] += par["ci_low"] <= value <= par["ci_high"]
                constrained[key] += par["constrained"]
                widths[key].append(par["ci_high"] / par["ci_low"])
        per_fit = (time.perf_counter() - t0) / CLOCKS
        for key in truth:
            c = hits[key] / CLOCKS
            rows.append(
                {
                    "noise": noise,
                    "Q": q,
                    "parameter": key,
                    "coverage of 90 % interval": f"{c:.2f} ± {math.sqrt(0.09 / CLOCKS):.2f}",
                    "constrained": f"{constrained[key]}/{CLOCKS}",
                    "median interval (high/low)": float(np.median(widths[key])),
                    "s per fit": per_fit,
                }
            )
    ks = stats.kstest(pvals, "uniform")
    gof = [
        {
            "fits": len(pvals),
            "KS statistic vs uniform": ks.statistic,
            "KS p-value": ks.pvalue,
            "share p < 0.1": float(np.mean(np.array(pvals) < 0.1)),
        }
    ]
    return rows, gof, data


def _model_choice(data: dict) -> list[dict]:
    rows = []
    for noise in ("white", "maxwell-boltzmann"):
        other = "maxwell-boltzmann" if noise == "white" else "white"
        right = 0
        diffs = []
        for i, p in enumerate(data[(noise, 4000.0)]):
            ll = {}
            for model in (noise, other):
                ll[model] = fit(
                    p, _config(model, 4000.0), seed=i, steps=60, simulate_twin=False, gof_replicas=0
                ).loglike_max
            right += ll[noise] > ll[other]
            diffs.append(ll[noise] - ll[other])
        rows.append(
            {
                "data made with": noise,
                "picked right": f"{right}/{CLOCKS}",
                "median log-likelihood gain of the right model": float(np.median(diffs)),
            }
        )
    return rows


def run() -> list[dict]:
    speed_rows, speed_fit = _speed()
    cov_rows, gof_rows, data = _coverage()
    choice_rows = _model_choice(data)
    twin_rows = []
    for row in speed_fit["statistics"]:
        z = (row["measured"] - row["twin"]) / row["twin_sd"] if row["twin_sd"] else float("nan")
        twin_rows.append(
            {
                "statistic": row["name"],
                "measured": row["measured"],
                "twin mean": row["twin"],
                "twin sd": row["twin_sd"],
                "z": z,
            }
        )
    est = {k: v["estimate"] for k, v in speed_fit["parameters"].items()}
    return [
        {
            "title": "fit: speed (Fig. 5 clock, 2,000 periods, noise strength and Q free)",
            "rows": speed_rows,
            "notes": f"Estimates: {est}; truth: std 1e-3 N m, Q 4000 (fit started from Q = 1000). "
            f"Factors of the Allan deviation: {adev_factors(2000)} periods.",
        },
        {
            "title": "fit: coverage of the 90 % intervals on clocks simulated in full",
            "rows": cov_rows,
            "notes": f"{CLOCKS} clocks per case, {PERIODS} periods each, simulated by the engine "
            "(fixed 20 µs scheme) and fitted by the linear-noise likelihood "
            f"({STEPS} emcee steps, 16 walkers). The ± is the binomial standard error "
            "of a 90 % coverage.",
        },
        {"title": "fit: goodness-of-fit p-values on clocks the model generated", "rows": gof_rows},
        {
            "title": "fit: white against Maxwell-Boltzmann noise (Q = 4000 clocks)",
            "rows": choice_rows,
            "notes": "Both noises given the same per-step variance: over the 10^5 steps of a "
            "period their kicks add up to the same Gaussian, so the period series "
            "cannot tell them apart, and the choice is a coin toss.",
        },
        {"title": "fit: the twin's statistics against the measured clock", "rows": twin_rows},
    ]
