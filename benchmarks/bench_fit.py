"""``horolab fit``: speed, calibration of its intervals on full simulations, model choice.

1. Speed: a 2,000-period fit of the paper's Fig. 5 clock with two free parameters
   (noise strength and Q) and 16 twins, the first call's JIT (or cache load) of the
   twins' kernel timed apart. Target: under 2 minutes.
2. Calibration and coverage: clocks simulated in full by the engine with known
   parameters (white and Maxwell–Boltzmann noise, Q = 1000 and 4000), only their
   periods kept, each fitted back. On one set of seeds, the widening of the posterior's
   5–95 % interval that makes it hold the truth in 90 % of fits (the library's
   ``INTERVAL_WIDENING`` is set from it); on another, how often the posterior's and the
   widened interval hold the truth (± binomial standard errors), and the
   goodness-of-fit p-values against the uniform law (KS).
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
from horolab.fit.api import CI_LEVEL, INTERVAL_WIDENING
from horolab.fit.statistics import adev_factors
from horolab.fit.twin import run_twins, twin_configs
from horolab.simulate import simulate_ensemble

CLOCKS = 40  # per case, for the goodness of fit and the model choice
CALIBRATION_CLOCKS = 100  # per case: the widening of the intervals is measured on these
COVERAGE_CLOCKS = 60  # per case, other seeds: the coverage of the widened intervals
PERIODS = 1500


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


CASES = [
    ("white", 4000.0),
    ("white", 1000.0),
    ("maxwell-boltzmann", 4000.0),
    ("maxwell-boltzmann", 1000.0),
]


def _fit_one(item: tuple) -> tuple[dict[str, float], float | None]:
    """One fit of a simulated clock (a worker process's task): for each parameter, where
    the truth lies against the posterior (:func:`_reach`), and the goodness-of-fit
    p-value (for the first :data:`CLOCKS` of a case only)."""
    cfg, p, seed, with_gof, truth = item
    r = fit(p, cfg, seed=seed, simulate_twin=False, gof_replicas=199 if with_gof else 0)
    return {k: _reach(r.parameters[k], v) for k, v in truth.items()}, r.goodness_of_fit["p_value"]


def _reach(par: dict, truth: float) -> dict[str, float]:
    """The widening that just reaches the truth: t = (u − m) / (q95 − m) above the
    median m, (m − u) / (m − q05) below, on the prior's (log) scale; an interval widened
    by k holds the truth when t ≤ k. With the posterior's log-width, for the widths."""
    u, m = math.log(truth), math.log(par["estimate"])
    lo, hi = math.log(par["posterior_q05"]), math.log(par["posterior_q95"])
    return {"t": (u - m) / (hi - m) if u > m else (m - u) / (m - lo), "lo": m - lo, "hi": hi - m}


def _fits(seed_base: int, clocks: int, gof: bool) -> dict[tuple[str, float], dict]:
    """Each case's clocks (seeds ``seed_base + case``), simulated and fitted back."""
    from concurrent.futures import ProcessPoolExecutor

    out = {}
    for case, (noise, q) in enumerate(CASES):
        cfg = _config(noise, q)
        truth = _truth(cfg)
        series = _measure(cfg, clocks, seed_base + case)
        t0 = time.perf_counter()
        tasks = [(cfg, p, i, gof and i < CLOCKS, truth) for i, p in enumerate(series)]
        with ProcessPoolExecutor(2) as pool:
            results = list(pool.map(_fit_one, tasks))
        out[(noise, q)] = {
            "series": series,
            "reach": [r for r, _ in results],
            "pvalues": [pv for _, pv in results if pv is not None],
            "s_per_fit": (time.perf_counter() - t0) / clocks,
        }
    return out


def _widening(calibration: dict) -> float:
    """The factor whose widened intervals hold the truth in 90 % of the calibration
    fits (all cases and parameters pooled), rounded up to 0.01."""
    t = [r[k]["t"] for case in calibration.values() for r in case["reach"] for k in r]
    return math.ceil(100.0 * float(np.quantile(t, CI_LEVEL))) / 100.0


def _coverage(validation: dict, k: float) -> tuple[list[dict], list[dict]]:
    rows, pooled, pvals = [], {}, []
    for (noise, q), case in validation.items():
        pvals += case["pvalues"]
        n = len(case["reach"])
        for key in case["reach"][0]:
            reach = [r[key] for r in case["reach"]]
            hits = {w: [r["t"] <= w for r in reach] for w in (1.0, k)}
            kind = "pendulum.quality_factor" if key.startswith("pendulum") else "noise strength"
            for w, h in hits.items():
                pooled.setdefault((kind, w), []).extend(h)
            se = math.sqrt(0.09 / n)
            rows.append(
                {
                    "noise": noise,
                    "Q": q,
                    "parameter": key,
                    "coverage, posterior 5-95 %": f"{np.mean(hits[1.0]):.3f} ± {se:.3f}",
                    f"coverage, widened {k:g}x (the fit's interval)": f"{np.mean(hits[k]):.3f} "
                    f"± {se:.3f}",
                    "median interval (high/low)": float(
                        np.median([math.exp(k * (r["lo"] + r["hi"])) for r in reach])
                    ),
                    "s per fit (2 processes)": case["s_per_fit"],
                }
            )
    for kind in ("noise strength", "pendulum.quality_factor"):
        h1, hk = pooled[(kind, 1.0)], pooled[(kind, k)]
        se = math.sqrt(0.09 / len(hk))
        rows.append(
            {
                "noise": "all four",
                "Q": "",
                "parameter": kind,
                "coverage, posterior 5-95 %": f"{np.mean(h1):.3f} ± {se:.3f}",
                f"coverage, widened {k:g}x (the fit's interval)": f"{np.mean(hk):.3f} ± {se:.3f}",
                "median interval (high/low)": "",
                "s per fit (2 processes)": "",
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
    return rows, gof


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
    calibration = _fits(7000, CALIBRATION_CLOCKS, gof=False)
    k = _widening(calibration)
    validation = _fits(9000, COVERAGE_CLOCKS, gof=True)
    cov_rows, gof_rows = _coverage(validation, k)
    cal_rows = [
        {
            "set": "calibration (seeds 7000 + case)",
            "clocks": CALIBRATION_CLOCKS * len(CASES),
            "widening for 90 % (pooled, rounded up to 0.01)": k,
            "the library's INTERVAL_WIDENING when this ran": INTERVAL_WIDENING,
            "coverage at 1x": float(
                np.mean(
                    [r[p]["t"] <= 1.0 for c in calibration.values() for r in c["reach"] for p in r]
                )
            ),
        }
    ]
    choice_rows = _model_choice({key: c["series"][:CLOCKS] for key, c in validation.items()})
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
            "title": "fit: calibration of the intervals on clocks simulated in full",
            "rows": cal_rows,
            "notes": f"{CALIBRATION_CLOCKS} clocks per case (the four cases below), "
            f"{PERIODS} periods each, simulated by the engine (fixed 20 µs scheme) in their "
            "stochastic steady state and fitted back (default sampler: 600 emcee steps, 16 "
            "walkers). For each fit and parameter, t = how far the posterior's 5-95 % "
            "interval must be widened about its median (on the log scale) to reach the "
            "truth; the widening is the 90 % quantile of t. The library's constant should "
            "equal it (set from this measurement).",
        },
        {
            "title": "fit: coverage of the 90 % intervals on other simulated clocks",
            "rows": cov_rows,
            "notes": f"{COVERAGE_CLOCKS} clocks per case, other seeds (9000 + case) than the "
            "calibration's, same simulation and fit. The ± is the binomial standard error "
            "of a 90 % coverage; the noise strength's and Q's hits are strongly correlated "
            "(the posterior is a ridge), so the two pooled rows are not independent.",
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
