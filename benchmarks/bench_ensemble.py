"""Fast and at scale: the ensemble kernel, the Δt-invariant integrator, and peers.

* ns per clock-step of the ensemble kernel (64 clocks, fig5 clock, white noise,
  20 µs, noise included) against a naive scalar numba loop that draws its noise per
  step with numpy's random (numba's np.random), in the same run;
* the Δt-invariant integrator (RK4 with events, 2 ms) against the fixed 20 µs
  scheme for the same period statistics;
* general-purpose peers on the same model: scipy's solve_ivp with events
  (noiseless) and sdeint (noisy).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

import numba
import numpy as np
from numba import njit

from horolab import (
    Clock,
    GrasshopperEscapement,
    Integration,
    NoNoise,
    Pendulum,
    WhiteNoise,
    simulate,
)
from horolab.model.clock import steady_amplitude_rad
from horolab.simulate import simulate_ensemble
from rounds import ROUNDS, best_of_rounds


@njit(cache=True)
def naive_loop(n, k, c, inv_i, dt, m0, alpha_r, sigma, a, w):
    """Scalar Verlet with the relay, noise drawn per step (numba's np.random)."""
    s = -1.0
    crossings = 0
    for _ in range(n):
        xi = sigma * np.random.standard_normal()  # noqa: NPY002 (numba: per-step draw)
        wh = w + 0.5 * dt * (-k * math.sin(a) - c * w + (m0 * s + xi) * inv_i)
        a1 = a + dt * wh
        if s > 0 and a1 >= alpha_r:
            s = -1.0
        elif s < 0 and a1 <= -alpha_r:
            s = 1.0
        w = (wh + 0.5 * dt * (-k * math.sin(a1) + (m0 * s + xi) * inv_i)) / (1 + 0.5 * c * dt)
        if a < 0 <= a1:
            crossings += 1
        a = a1
    return crossings


def fig5(
    q=4000.0, torque=0.002, dt=2e-5, scheme="verlet", noise=None, transient=20, start="limit-cycle"
):
    return Clock(
        Pendulum(quality_factor=q),
        GrasshopperEscapement(torque, 0.05),
        noise if noise is not None else WhiteNoise(std_Nm=1e-3),
        Integration(dt_s=dt, transient_periods=transient, scheme=scheme, start=start),
    )


def _kernel_only(clock, m: int, steps: int, repeats: int = 5) -> float:
    """Wall seconds of the lane kernel alone for m copies of ``clock`` (own streams):
    the best of ``repeats`` runs of ``steps`` steps, one after the other."""
    from horolab.engine import kernel as K
    from horolab.engine import lanes as L
    from horolab.engine.ensemble import lane_layout, pack_lanes
    from horolab.engine.rng import seed_state

    groups = max(1, min(m, numba.get_num_threads()))
    widths, lanes = lane_layout(m, groups)
    streams = [seed_state(np.random.default_rng(i)) for i in range(m)]
    S, RS, table = pack_lanes([clock] * m, [0.17] * m, streams, lanes)
    n_chunks = len(widths)
    bounds = np.array([g * n_chunks // groups for g in range(groups + 1)], dtype=np.int64)
    n_lanes = n_chunks * L.WIDTH
    cross = np.empty((n_lanes, steps // 40000 + 16, K.C_COLS))
    ticks = np.empty((n_lanes, steps // 10000 + 64, 2))
    nc = np.zeros(n_lanes, dtype=np.int64)
    nt = np.zeros(n_lanes, dtype=np.int64)
    kn = clock.noise.kernel_noise(clock.integration.dt_s)
    done = np.zeros(groups, dtype=np.int64)
    active = np.ones(groups, dtype=np.bool_)
    args = (bounds, active, 1, kn.code, kn.raw, widths, done)
    L.integrate_groups(*args, 16, S, RS, table, cross, ticks, nc, nt)
    best = math.inf
    for _ in range(repeats):  # the best of a few: this machine's speed wanders (core 2 most)
        nc[:] = 0
        nt[:] = 0
        t0 = time.perf_counter()
        L.integrate_groups(*args, steps, S, RS, table, cross, ticks, nc, nt)
        best = min(best, time.perf_counter() - t0)
    return best


#: Clocks per run of the lane kernel alone (the rows of the ensemble-size plot).
ENSEMBLE_SIZES = (4, 8, 16, 32, 64, 128, 256)


#: the end-to-end sweep of the ensemble section (the fig5 preset: 20 transient periods)
SWEEP_100 = (
    "horolab sweep --preset fig5 --grid escapement.torque_Nm=0.002:0.006:64 --periods 100 "
    "--seed 1 --json"
).split()


def _sweep_task(tmp: str) -> Callable[[], float]:
    """A task timing the whole ``horolab sweep`` process of SWEEP_100, run in ``tmp``:
    ns per clock-step, the clock-steps its points need counted from a warm-up run's
    table."""
    import json
    import subprocess
    import sys

    from bench_startup import _env, _time

    argv = [sys.executable, "-m", "horolab", *SWEEP_100[1:]]
    out = subprocess.run(
        argv, env=_env(), cwd=tmp, check=True, capture_output=True, text=True
    ).stdout
    clock = fig5()
    per = clock.integration.transient_periods + 100
    steps = sum(r["mean_period_s"] * per / clock.integration.dt_s for r in json.loads(out)["runs"])
    return lambda: _time(argv, _env(), repeats=1, cwd=tmp) / steps * 1e9


def _on_threads(n_threads: int, task: Callable[[], float]) -> Callable[[], float]:
    """``task`` run with numba's thread count (the groups of the lane kernel) set to
    ``n_threads``."""

    def run() -> float:
        threads = numba.get_num_threads()
        numba.set_num_threads(n_threads)
        try:
            return task()
        finally:
            numba.set_num_threads(threads)

    return run


def ensemble_section() -> dict:
    import tempfile

    clock = fig5()
    p = clock.pendulum
    k, c, inv_i = p.gravity_torque_Nm / p.inertia, p.damping_Nms / p.inertia, 1 / p.inertia
    t0 = time.perf_counter()
    naive_loop(10, k, c, inv_i, 2e-5, 0.002, 0.05, 1e-3, 0.17, 0.0)
    jit_naive = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_ensemble([fig5(transient=0)] * 2, periods=2, seeds=[0, 1])
    jit_ens = time.perf_counter() - t0
    cores = os.cpu_count() or 1

    def naive() -> float:
        n = 5_000_000
        t0 = time.perf_counter()
        naive_loop(n, k, c, inv_i, 2e-5, 0.002, 0.05, 1e-3, 0.17, 0.0)
        return (time.perf_counter() - t0) / n * 1e9

    steady = fig5(start="steady")
    simulate(steady, periods=5, seed=0)

    def one_clock() -> float:
        t0 = time.perf_counter()
        r = simulate(steady, periods=100, seed=0)
        return (time.perf_counter() - t0) / r.raw.steps * 1e9

    tasks: dict[str, Callable[[], float]] = {"naive": naive, "one": one_clock}
    # all threads, then one: the time one core spends per clock-step when it does not
    # share the machine with a second busy core
    threads = numba.get_num_threads()
    kernel_rows = (
        ("lane kernel alone, noise drawn in place", threads, 2_000_000),
        ("lane kernel alone, one thread", 1, 1_000_000),
    )
    for label, n_threads, steps64 in kernel_rows:
        # ensemble sizes from one chunk's share to many chunks: the docs plot the cost
        # per clock-step against them (the same clock-steps at every size)
        for m in ENSEMBLE_SIZES:
            steps = steps64 * 64 // m

            def kernel(m=m, steps=steps) -> float:
                return _kernel_only(steady, m, steps, repeats=1) / (m * steps) * 1e9

            tasks[f"{label}|{m}"] = _on_threads(n_threads, kernel)
    ensembles = ((64, 50), (256, 15))
    for m, periods in ensembles:
        # start "steady": the limit-cycle search (a few one-period runs per clock) is
        # set-up, not integration
        clocks = [
            fig5(torque=0.001 + 0.009 * i / (m - 1), transient=0, start="steady") for i in range(m)
        ]

        def ensemble(clocks=clocks, m=m, periods=periods) -> float:
            steady_amplitude_rad.cache_clear()  # each run with its set-up
            t0 = time.perf_counter()
            res = simulate_ensemble(
                clocks, periods=periods, seeds=np.random.SeedSequence(1).spawn(m)
            )
            return (time.perf_counter() - t0) / sum(x.raw.steps for x in res) * 1e9

        tasks[f"ensemble|{m}"] = ensemble
    with tempfile.TemporaryDirectory() as tmp:
        tasks["sweep"] = _sweep_task(tmp)
        best = best_of_rounds(tasks)
    ns_naive = best["naive"]

    def row(what, clocks, ns_wall, per_core=True):
        return {
            "what": what,
            "clocks": clocks,
            "ns per clock-step (wall)": ns_wall,
            "ns per clock-step per core": ns_wall * (cores if per_core else 1),
            "speed-up": ns_naive / ns_wall,
        }

    rows = [
        row("naive scalar numba loop, np.random per step (baseline)", 1, ns_naive, False),
        row("simulate(): one clock (scalar loop of the lane kernel)", 1, best["one"], False),
    ]
    for label, n_threads, _ in kernel_rows:
        for m in ENSEMBLE_SIZES:
            rows.append(row(label, m, best[f"{label}|{m}"], per_core=n_threads > 1))
    for m, periods in ensembles:
        label = f"simulate_ensemble(), torques 0.1–1 Ncm, {periods} periods"
        rows.append(row(label, m, best[f"ensemble|{m}"]))
    rows.append(
        row(
            "horolab sweep, 64 torques × 100 periods: whole process, set-up included",
            64,
            best["sweep"],
        )
    )
    notes = (
        f"JIT (or cache load): naive loop {jit_naive:.2f} s, ensemble kernel {jit_ens:.2f} s, not "
        f"included. {cores} cores; per core = wall × {cores}, except in the one-thread rows "
        "(their wall time is one core's). The ensemble rows count only "
        "the steps each clock needs (up to its last recorded crossing): the steps its lanes "
        "take past that, waiting for the slowest clock, and the set-up (amplitudes, the "
        "period tables) are in the wall time. The sweep row is the command "
        f"`{' '.join(SWEEP_100)}` as a user runs it (after a first, warm, run; "
        "process start, imports, limit-cycle searches and output included), its clock-steps "
        "counted as (100 + 20 transient) periods of each point at its mean period. Targets, "
        "for AVX2 as for AVX-512: ≤ 3 ns per clock-step per core with noise (64 clocks and "
        "more), ≥ 20× the naive loop, and the whole sweep ≥ 20× the naive loop. Each row "
        f"is the best of {ROUNDS} rounds spread over the section, every row timed once per "
        "round, the baseline too (benchmarks/rounds.py: this machine's speed wanders for "
        "minutes at a time)."
    )
    return {
        "title": "Ensemble kernel vs naive scalar loop (fixed 20 µs scheme, noise included)",
        "rows": rows,
        "notes": notes,
    }


#: The AVX2 build on any x86-64 host: Haswell's instruction set, AVX-512 switched off.
AVX2_FEATURES = (
    "+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+f16c,+fma,+fxsr,+lzcnt,+mmx,+movbe,"
    "+popcnt,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+xsave,"
    "-avx512f,-avx512dq,-avx512cd,-avx512bw,-avx512vl"
)
_ISA_SCRIPT = """
import sys, time, numba
sys.path.insert(0, {here!r})
import bench_ensemble as B
numba.set_num_threads(1)
clock = B.fig5(start="steady")
t0 = time.perf_counter()
B._kernel_only(clock, 64, 1000, repeats=1)
jit = time.perf_counter() - t0
ns = B._kernel_only(clock, 64, 1_000_000) / (64 * 1_000_000) * 1e9
print(jit, ns)
"""


def isa_section() -> dict:
    """The lane kernel compiled for the host and for AVX2 alone, one thread each."""
    import subprocess
    import sys

    from llvmlite import binding

    here = os.path.dirname(os.path.abspath(__file__))
    host = binding.get_host_cpu_name()
    avx512 = bool(binding.get_host_cpu_features().get("avx512f", False))
    builds = [
        (f"host build (LLVM CPU {host}, {'AVX-512' if avx512 else 'AVX2'})", {}),
        (
            "AVX2 build (NUMBA_CPU_NAME=haswell, AVX-512 off)",
            {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": AVX2_FEATURES},
        ),
    ]
    jit: dict[str, float] = {}

    def build(label: str, env: dict[str, str]) -> Callable[[], float]:
        def run() -> float:
            out = subprocess.run(
                [sys.executable, "-c", _ISA_SCRIPT.format(here=here)],
                env=dict(os.environ, **env),
                capture_output=True,
                text=True,
                check=True,
            ).stdout.split()
            jit.setdefault(label, float(out[-2]))  # the first run's: compilation, or a load
            return float(out[-1])

        return run

    best = best_of_rounds({label: build(label, env) for label, env in builds})
    rows = [
        {
            "build": label,
            "ns per clock-step, one thread (64 clocks)": best[label],
            "JIT or cache load (s)": jit[label],
        }
        for label, _ in builds
    ]
    return {
        "title": "Instruction sets: the lane kernel built for the host and for AVX2",
        "rows": rows,
        "notes": "Fixed 20 µs scheme, fig5 clock, white noise, 64 clocks, one thread, each "
        "build in its own process (numba caches each CPU's code apart). On an AVX-512 host "
        "the second row is the AVX2 figure; on an AVX2 host it is the generic Haswell "
        f"tuning against the host's own. Best of {ROUNDS} rounds, the builds in turn in "
        "each (JIT: the first round's). Target: ≤ 3 ns per clock-step per core.",
    }


def invariant_section() -> dict:
    sigma, dt_paper = 1e-3, 2e-5
    q = sigma**2 * dt_paper
    fixed = Clock(
        Pendulum(quality_factor=100.0),
        GrasshopperEscapement(0.01, 0.05),
        WhiteNoise(std_Nm=sigma),
        Integration(dt_s=dt_paper, transient_periods=50),
    )
    rows = []
    base = None
    for name, clock in [
        ("fixed Verlet, 20 µs, σ = 0.1 Ncm (baseline)", fixed),
        (
            "RK4 + events, 2 ms, q = σ²·20 µs",
            Clock(
                fixed.pendulum,
                fixed.escapement,
                WhiteNoise(intensity_N2m2s=q),
                Integration(dt_s=2e-3, transient_periods=50, scheme="rk4-events"),
            ),
        ),
        (
            "RK4 + events, 5 ms, q = σ²·20 µs",
            Clock(
                fixed.pendulum,
                fixed.escapement,
                WhiteNoise(intensity_N2m2s=q),
                Integration(dt_s=5e-3, transient_periods=50, scheme="rk4-events"),
            ),
        ),
    ]:
        simulate(clock, periods=3, seed=0)
        t0 = time.perf_counter()
        runs = [simulate(clock, periods=250, seed=100 + s).summary for s in range(4)]
        wall = time.perf_counter() - t0
        stds = np.array([r["std_period_s"] for r in runs])
        means = np.array([r["mean_period_s"] for r in runs])
        base = base or wall
        rows.append(
            {
                "scheme": name,
                "seconds": wall,
                "speed-up": base / wall,
                "σ_T (µs)": stds.mean() * 1e6,
                "± (µs)": stds.std(ddof=1) / 2 * 1e6,
                "mean T − 1.9942 s (µs)": (means.mean() - 1.9942) * 1e6,
                "± mean (µs)": means.std(ddof=1) / 2 * 1e6,
            }
        )
    notes = (
        "4 seeds × 250 periods each, Q = 100, M_F0 = 1 Ncm, α_r = 0.05 rad; ± are standard "
        "errors from the spread over seeds. Target: ≥ 20× fewer seconds for the same period "
        "statistics."
    )
    return {
        "title": "Δt-invariant integrator vs the fixed 20 µs scheme",
        "rows": rows,
        "notes": notes,
    }


_EVENT_JIT_SCRIPT = """
import sys, time
sys.path.insert(0, {here!r})
import numpy as np
import bench_ensemble as B
from horolab.engine.ensemble import run_ensemble
from horolab.model import WhiteNoise
clock = B.fig5(dt=5e-3, scheme="rk4-events", noise=WhiteNoise(intensity_N2m2s=2e-11),
               transient=0, start="amplitude")
run_ensemble([clock], 2, [np.random.default_rng(0)])  # the single-clock loop and set-up
t0 = time.perf_counter()
run_ensemble([clock] * 2, 2, [np.random.default_rng(0), np.random.default_rng(1)])
print(time.perf_counter() - t0)
"""


def _event_lanes_compile_s() -> float:
    """Seconds to compile the event lane kernel of the relay, in a fresh process with an
    empty numba cache (everything else it needs compiled first, apart)."""
    import subprocess
    import sys
    import tempfile

    here = os.path.dirname(os.path.abspath(__file__))
    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run(
            [sys.executable, "-c", _EVENT_JIT_SCRIPT.format(here=here)],
            env=dict(os.environ, NUMBA_CACHE_DIR=cache),
            capture_output=True,
            text=True,
            check=True,
        )
    return float(out.stdout.split()[-1])


def event_lanes_section() -> dict:
    """The Δt-invariant scheme's lane kernel against its single-clock loop: 64 clocks of
    the Fig. 5 pendulum at 5 ms, the same streams, bit-identical results checked."""
    from horolab.engine import ensemble as EN
    from horolab.engine.rng import seed_state

    m, periods = 64, 300
    clocks = [
        fig5(
            q=4000.0,
            torque=0.001 + 0.009 * i / (m - 1),
            dt=5e-3,
            scheme="rk4-events",
            noise=WhiteNoise(intensity_N2m2s=1e-3**2 * 2e-5),
            transient=0,
            start="steady",
        )
        for i in range(m)
    ]
    seeds = np.random.SeedSequence(3).spawn(m)

    def lanes():
        return EN.run_ensemble(clocks, periods, [np.random.default_rng(s) for s in seeds])

    def single():
        streams = [seed_state(np.random.default_rng(s)) for s in seeds]
        return EN._run_events(clocks, np.full(m, periods), streams, 1 << 16, None)

    EN.run_ensemble(clocks[:2], 2, [np.random.default_rng(0), np.random.default_rng(1)])
    jit = _event_lanes_compile_s()
    threads = numba.get_num_threads()
    cores = os.cpu_count() or 1
    rows, base, same = [], None, None
    try:
        for label, run, n_threads in (
            ("single-clock loop, the clocks in turn, one thread (baseline)", single, 1),
            ("lane kernel, one thread", lanes, 1),
            (f"lane kernel, {threads} threads", lanes, threads),
        ):
            numba.set_num_threads(n_threads)
            wall, cpu = math.inf, math.inf
            for _ in range(3):  # the best of three
                t0, c0 = time.perf_counter(), time.process_time()
                res = run()
                wall = min(wall, time.perf_counter() - t0)
                cpu = min(cpu, time.process_time() - c0)
            # the steps each clock needs, to its last crossing (both paths count alike)
            steps = sum(int(r.crossings[-1, 0] / 5e-3) + 1 for r in res)
            if base is None:
                base, ref = wall, res
            else:
                same = sum(
                    np.array_equal(a.crossings, b.crossings) and np.array_equal(a.ticks, b.ticks)
                    for a, b in zip(ref, res, strict=True)
                )
            rows.append(
                {
                    "what": label,
                    "ns per clock-step (wall)": wall / steps * 1e9,
                    "ns per clock-step per core": wall
                    / steps
                    * 1e9
                    * (cores if n_threads > 1 else 1),
                    "CPU s": cpu,
                    "speed-up (wall)": base / wall,
                }
            )
    finally:
        numba.set_num_threads(threads)
    notes = (
        f"{m} clocks (Q = 4000, torques 0.1-1 Ncm, α_r = 0.05 rad, Δt = 5 ms, white noise of "
        f"intensity σ²·20 µs with σ = 0.1 Ncm), {periods} periods each from the limit cycle; "
        "each run includes its set-up and the raw numbers' drawing (on the groups' threads). The "
        "clock-steps counted are those each clock needs (to its last recorded crossing). "
        f"Compiling the relay's lane kernel (fresh cache, one process apart): {jit:.1f} s, "
        "not included; each escapement code has one, made on first use. Results of the lane "
        f"kernel equal the single-clock loop's bit for bit for {same} of {m} clocks."
    )
    return {
        "title": "Δt-invariant scheme: lane kernel vs single-clock loop",
        "rows": rows,
        "notes": notes,
    }


def _batch_stats(periods: np.ndarray, batches: int = 10) -> tuple[float, float, float, float]:
    """σ_T, its standard error, the mean period and its standard error, the errors from
    the spread over ``batches`` consecutive batches (the periods are correlated)."""
    p = np.asarray(periods, dtype=float)
    parts = np.array_split(p, batches)
    sd_b = np.array([x.std(ddof=1) for x in parts])
    mean_b = np.array([x.mean() for x in parts])
    root = math.sqrt(batches)
    return p.std(ddof=1), sd_b.std(ddof=1) / root, p.mean(), mean_b.std(ddof=1) / root


def _theory_errors(clock: Clock, n: int) -> tuple[float, float] | None:
    """Standard errors of one run's σ_T and mean period over ``n`` periods, from the
    linear-noise model's autocovariance γ (:mod:`horolab.fit.lna`), or None where it
    has no steady swing or does not hold. With the amplitude remembered for Q/2π
    periods, batches of a 2,000-period run are not independent, and their spread
    understates both errors.

    var(s²) ≈ (2/n) Σ_h (1 − |h|/n) γ(h)², so SE(s) ≈ √var(s²) / (2 s); the mean's
    is √(S(0)/n).
    """
    from horolab.errors import HorolabError
    from horolab.fit.lna import linear_period_model, validity

    try:
        model = linear_period_model(clock)
    except HorolabError:
        return None
    if validity(model, clock.escapement.threshold_amplitude_rad()):
        return None  # near its threshold the swing may stop: the model does not hold
    g = model.autocovariance_exact(n)
    h = np.arange(1, n)
    var_s2 = 2.0 * (g[0] ** 2 + 2.0 * np.sum(g[1:] ** 2 * (1.0 - h / n))) / n
    return math.sqrt(var_s2) / (2.0 * math.sqrt(g[0])), model.mean_period_se_s(n)


def fig5_grid_section() -> dict:
    """The paper's Fig. 5 grid (2 Q × 40 torques × 2,000 periods) in both schemes."""
    from horolab.config import apply_set, clock_from_config, load_preset

    periods, dt_events, sigma, dt_paper = 2000, 5e-3, 1e-3, 2e-5
    torques = np.geomspace(0.004, 1.0, 40) * 1e-2
    seeds = list(range(80))

    def grid(scheme: str) -> list[Clock]:
        base = load_preset("fig5")
        if scheme == "rk4-events":
            base = apply_set(base, "integration.scheme=rk4-events")
            base = apply_set(base, f"integration.dt_s={dt_events!r}")
            base["noise"] = {"kind": "white", "intensity_N2m2s": sigma**2 * dt_paper}
        return [
            clock_from_config(
                apply_set(
                    apply_set(base, f"pendulum.quality_factor={q!r}"),
                    f"escapement.torque_Nm={float(t)!r}",
                )
            )
            for q in (1000.0, 4000.0)
            for t in torques
        ]

    from horolab.engine import ensemble as EN

    out = {}
    fixed_clocks = grid("verlet")
    event_clocks = grid("rk4-events")
    lanes = EN._run_event_lanes
    for scheme, clocks in (
        ("verlet", fixed_clocks),
        ("rk4-events", event_clocks),
        ("single-clock loop", event_clocks),
    ):
        if scheme == "single-clock loop":
            # the scheme as it ran before its lane kernel: each clock by its own loop
            EN._run_event_lanes = EN._run_events
        try:
            simulate_ensemble(clocks[:2], periods=2, seeds=[0, 1], progress=False)  # JIT apart
            t0 = time.perf_counter()
            c0 = time.process_time()
            runs = simulate_ensemble(clocks, periods=periods, seeds=seeds, progress=False)
            out[scheme] = (time.perf_counter() - t0, time.process_time() - c0, runs)
        finally:
            EN._run_event_lanes = lanes
    same = sum(
        np.array_equal(a.periods["period_s"], b.periods["period_s"])
        for a, b in zip(out["rk4-events"][2], out["single-clock loop"][2], strict=True)
    )
    z_sd, z_mean, skipped, by_theory = [], [], 0, 0
    for clock, a, b in zip(fixed_clocks, out["verlet"][2], out["rk4-events"][2], strict=True):
        pa, pb = np.asarray(a.periods["period_s"]), np.asarray(b.periods["period_s"])
        if pa.size < periods // 2 or pb.size < periods // 2:
            skipped += 1  # region 1: the clock stops (in both schemes, or it is counted)
            continue
        sa, sea, ma, sema = _batch_stats(pa)
        sb, seb, mb, semb = _batch_stats(pb)
        se = _theory_errors(clock, pa.size)
        if se is not None:  # one run's errors, the same law for both schemes
            by_theory += 1
            sea = seb = se[0]
            sema = semb = se[1]
        z_sd.append((sb - sa) / math.hypot(sea, seb))
        z_mean.append((mb - ma) / math.hypot(sema, semb))
    z_sd, z_mean = np.array(z_sd), np.array(z_mean)
    wall_v, cpu_v = out["verlet"][:2]
    rows = [
        {
            "scheme": "fixed Verlet, 20 µs, σ = 0.1 Ncm per step (baseline)",
            "wall s": wall_v,
            "CPU s": cpu_v,
            "speed-up (wall)": 1.0,
        },
        {
            "scheme": f"RK4 + events, {dt_events * 1e3:g} ms, q = σ²·20 µs (target < 5 s)",
            "wall s": out["rk4-events"][0],
            "CPU s": out["rk4-events"][1],
            "speed-up (wall)": wall_v / out["rk4-events"][0],
        },
        {
            "scheme": "the same, each clock by the single-clock loop, one thread",
            "wall s": out["single-clock loop"][0],
            "CPU s": out["single-clock loop"][1],
            "speed-up (wall)": wall_v / out["single-clock loop"][0],
        },
    ]
    match = [
        {
            "statistic": name,
            "points compared": z.size,
            "share |z| < 2": float(np.mean(np.abs(z) < 2)),
            "mean z": float(z.mean()),
            "sd of z": float(z.std(ddof=1)),
            "max |z|": float(np.abs(z).max()),
        }
        for name, z in (("σ_T", z_sd), ("mean period", z_mean))
    ]
    return {
        "title": "Fig. 5 grid (2 Q × 40 torques × 2,000 periods): Δt-invariant vs fixed scheme",
        "rows": rows,
        "notes": (
            "Both schemes run the 80 clocks of the paper's Fig. 5 grid (fig5 preset, torques "
            "0.004-1 Ncm, Q = 1000 and 4000, 20 transient periods) as one ensemble on all "
            "cores, compilation apart. Below, per point, z = (events - fixed) / the combined "
            "standard error of the two runs: for the points with a steady swing "
            f"({by_theory} of 80), each run's errors from the linear-noise model's "
            "autocovariance (an independent law: the amplitude is remembered for Q/2π "
            "periods, so the spread of batches understates them); elsewhere (the clock "
            "barely kept going, region 1) from 10 batches of 200 periods. Points where a "
            f"clock stops are left out ({skipped} of 80). If the schemes agree, z has mean "
            "0, sd 1 and |z| < 2 in about 95 % of points. The Δt-invariant rows run the "
            "scheme's lane kernel, and the last row each clock by its single-clock loop: "
            f"the period tables of the two are identical for {same} of 80 clocks."
        ),
        "extra": match,
    }


def peers_section() -> dict:
    from scipy.integrate import solve_ivp

    clock = fig5(noise=NoNoise(), q=400.0, torque=0.01)
    p = clock.pendulum
    k, c, inv_i = p.gravity_torque_Nm / p.inertia, p.damping_Nms / p.inertia, 1 / p.inertia
    m0, ar = 0.01, 0.05
    periods = 20
    ref = simulate(
        Clock(
            clock.pendulum,
            clock.escapement,
            NoNoise(),
            Integration(dt_s=2.5e-4, transient_periods=0, scheme="rk4-events"),
        ),
        periods=periods,
        seed=0,
    )
    a_start = ref.raw.initial_amplitude_rad
    t_end = float(ref.raw.crossings[-1, 0])

    def run_ivp(rtol):
        t, y, s = 0.0, np.array([a_start, 0.0]), -1.0
        crossings = []
        while t < t_end:

            def rhs(_t, z, s=s):
                return [z[1], -k * np.sin(z[0]) - c * z[1] + m0 * s * inv_i]

            def switch(_t, z, s=s):
                return z[0] - ar * (1 if s > 0 else -1)

            switch.terminal = True

            def zero(_t, z):
                return z[0]

            zero.direction = 1
            sol = solve_ivp(
                rhs,
                (t, t_end),
                y,
                rtol=rtol,
                atol=rtol * 1e-3,
                method="DOP853",
                events=[switch, zero],
            )
            crossings.extend(sol.t_events[1].tolist())
            t, y = sol.t[-1], sol.y[:, -1]
            if sol.status == 1 and len(sol.t_events[0]):
                s = -s
        return np.array(crossings)

    rows = []
    t0 = time.perf_counter()
    simulate(
        Clock(
            clock.pendulum,
            clock.escapement,
            NoNoise(),
            Integration(dt_s=2e-3, transient_periods=0, scheme="rk4-events"),
        ),
        periods=periods,
        seed=0,
    )
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    ours = simulate(
        Clock(
            clock.pendulum,
            clock.escapement,
            NoNoise(),
            Integration(dt_s=2e-3, transient_periods=0, scheme="rk4-events"),
        ),
        periods=periods,
        seed=0,
    )
    t_ours = time.perf_counter() - t0
    err_ours = np.max(np.abs(ours.raw.crossings[:, 0] - ref.raw.crossings[:, 0]))
    rows.append(
        {
            "case": "noiseless, 20 periods",
            "tool": "horolab rk4-events, Δt = 2 ms",
            "seconds": t_ours,
            "max crossing-time error (s)": err_ours,
            "ratio": 1.0,
        }
    )
    for rtol in (1e-8, 1e-11):
        t0 = time.perf_counter()
        cr = run_ivp(rtol)
        t_ivp = time.perf_counter() - t0
        n = min(len(cr), len(ref.raw.crossings))
        err = np.max(np.abs(cr[:n] - ref.raw.crossings[:n, 0]))
        rows.append(
            {
                "case": "noiseless, 20 periods",
                "tool": f"scipy solve_ivp DOP853 + events, rtol {rtol:g}",
                "seconds": t_ivp,
                "max crossing-time error (s)": err,
                "ratio": t_ivp / t_ours,
            }
        )
    # noisy: sdeint's Itô integrator on the same SDE, a few periods at 1 ms
    try:
        import sdeint
    except ImportError:
        sdeint = None
    if sdeint is not None:
        q = 1e-6 * 2e-5
        dt = 1e-3
        tspan = np.arange(0.0, 2 * 2.0, dt)

        def f(z, _t):
            s = -np.sign(z[0] - ar * np.sign(z[1])) if z[1] != 0 else 1.0
            return np.array([z[1], -k * np.sin(z[0]) - c * z[1] + m0 * s * inv_i])

        def g(_z, _t):
            return np.array([[0.0], [math.sqrt(q) * inv_i]])

        t0 = time.perf_counter()
        sdeint.itoEuler(
            f,
            g,
            np.array([a_start, 0.0]),
            tspan,
            dW=np.random.default_rng(0).normal(0, math.sqrt(dt), (len(tspan) - 1, 1)),
        )
        t_sde = time.perf_counter() - t0
        steps = len(tspan)
        noisy = Clock(
            clock.pendulum,
            clock.escapement,
            WhiteNoise(intensity_N2m2s=q),
            Integration(dt_s=dt, transient_periods=0, scheme="rk4-events"),
        )
        simulate(noisy, periods=2, seed=0)
        t0 = time.perf_counter()
        rr = simulate(noisy, periods=200, seed=0)
        t_h = time.perf_counter() - t0
        rows.append(
            {
                "case": "white noise, per step at 1 ms",
                "tool": "horolab rk4-events",
                "seconds": t_h / rr.raw.steps * 1e6,
                "max crossing-time error (s)": "",
                "ratio": 1.0,
            }
        )
        rows.append(
            {
                "case": "white noise, per step at 1 ms",
                "tool": "sdeint itoEuler (memoryless driving form)",
                "seconds": t_sde / steps * 1e6,
                "max crossing-time error (s)": "",
                "ratio": (t_sde / steps) / (t_h / rr.raw.steps),
            }
        )
    notes = (
        "Noiseless rows: wall seconds for 20 periods of the fig5 pendulum with Q = 400, "
        "M_F0 = 1 Ncm; errors against horolab rk4-events at 0.25 ms. Noisy rows: µs per "
        "integration step (sdeint has no events: the relay is replaced by the memoryless "
        "formula, and it records no periods)."
    )
    return {"title": "Peers on the same model", "rows": rows, "notes": notes}


def run() -> list[dict]:
    grid = fig5_grid_section()
    match = grid.pop("extra")
    return [
        ensemble_section(),
        isa_section(),
        invariant_section(),
        event_lanes_section(),
        grid,
        {"title": "Fig. 5 grid: per-point agreement of the two schemes", "rows": match},
        peers_section(),
    ]
