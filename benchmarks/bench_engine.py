"""Fixed-step engine: the lane kernel for one clock against the naive plain-Python reference.

Both integrate the fig5 clock (white noise, grasshopper). The reference gets its
noise pre-drawn from the clock's stream; the kernel draws the same stream in place,
so its time includes the noise. JIT compilation (or loading it from numba's cache)
is timed apart from the runs.
"""

from __future__ import annotations

import time

import numpy as np

from horolab import clock_from_config, load_preset, simulate
from horolab.engine import kernel as K
from horolab.engine import lanes as L
from horolab.engine.driver import draw_raw
from horolab.engine.ensemble import pack_lanes
from horolab.engine.reference import reference_run
from horolab.engine.rng import seed_state


def _lanes_call(clock, n_clocks: int, steps: int) -> None:
    kn = clock.noise.kernel_noise(clock.integration.dt_s)
    streams = [seed_state(np.random.default_rng(i)) for i in range(n_clocks)]
    S, RS, table = pack_lanes([clock] * n_clocks, [0.17] * n_clocks, streams)
    n_chunks = S.shape[0] // (L.ROWS * L.WIDTH)
    lanes = n_chunks * L.WIDTH
    cross = np.empty((lanes, steps // 40000 + 16, K.C_COLS))
    ticks = np.empty((lanes, steps // 10000 + 64, 2))
    nc = np.zeros(lanes, dtype=np.int64)
    nt = np.zeros(lanes, dtype=np.int64)
    code = int(clock.escapement.kernel_params()[0])
    widths = np.array([min(L.WIDTH, n_clocks - c * L.WIDTH) for c in range(n_chunks)])
    args = (code, kn.code, kn.raw, widths, 0, n_chunks, 0, steps)
    done = L.integrate_lanes(*args, S, RS, table, cross, ticks, nc, nt)
    assert done == steps


def run() -> list[dict]:
    clock = clock_from_config(load_preset("fig5"))
    kn = clock.noise.kernel_noise(clock.integration.dt_s)

    t0 = time.perf_counter()
    _lanes_call(clock, 1, 10)
    first_call = time.perf_counter() - t0

    n_kernel = 20_000_000
    t0 = time.perf_counter()
    _lanes_call(clock, 1, n_kernel)
    t_kernel = time.perf_counter() - t0

    stream = seed_state(np.random.default_rng(0))
    block = np.empty(1 << 18)
    draw_raw(stream, kn, 2, out=block)
    t0 = time.perf_counter()
    for _ in range(n_kernel // block.size):
        draw_raw(stream, kn, block.size, out=block)
    t_noise = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(n_kernel // block.size):
        rng.standard_normal(out=block)
    t_numpy = time.perf_counter() - t0

    n_ref = 20_000
    raw = draw_raw(seed_state(np.random.default_rng(1)), kn, n_ref)
    t0 = time.perf_counter()
    reference_run(clock, raw, 0.17, 1.0)
    t_ref = time.perf_counter() - t0

    periods = 500
    t0 = time.perf_counter()
    simulate(clock, periods=5, seed=2)  # every kernel simulate() uses, compiled or loaded
    t_sim_jit = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = simulate(clock, periods=periods, seed=1)
    t_sim = time.perf_counter() - t0
    steps_sim = r.raw.steps

    ns_kernel = t_kernel / n_kernel * 1e9
    ns_ref = t_ref / n_ref * 1e9
    n_draws = (n_kernel // block.size) * block.size
    rows = [
        {
            "what": "naive Python reference, noise pre-drawn (baseline)",
            "steps": n_ref,
            "ns/step": ns_ref,
            "Msteps/s": 1e3 / ns_ref,
            "speed-up": 1.0,
        },
        {
            "what": "lane kernel, one clock, noise drawn in the kernel",
            "steps": n_kernel,
            "ns/step": ns_kernel,
            "Msteps/s": 1e3 / ns_kernel,
            "speed-up": ns_ref / ns_kernel,
        },
        {
            "what": "the clock's stream alone (xoshiro256++ + ziggurat), into blocks",
            "steps": n_draws,
            "ns/step": t_noise / n_draws * 1e9,
            "Msteps/s": n_draws / t_noise / 1e6,
            "speed-up": "",
        },
        {
            "what": "numpy standard_normal alone, for comparison",
            "steps": n_draws,
            "ns/step": t_numpy / n_draws * 1e9,
            "Msteps/s": n_draws / t_numpy / 1e6,
            "speed-up": "",
        },
        {
            "what": f"simulate() fig5, {periods} periods, noise included",
            "steps": steps_sim,
            "ns/step": t_sim / steps_sim * 1e9,
            "Msteps/s": steps_sim / t_sim / 1e6,
            "speed-up": ns_ref / (t_sim / steps_sim * 1e9),
        },
    ]
    notes = (
        f"First kernel call (JIT compilation or load from numba's cache): {first_call:.2f} s; "
        f"simulate()'s first call (its other kernels: the limit-cycle search): "
        f"{t_sim_jit:.2f} s; neither included above. "
        "fig5 preset: grasshopper, white noise 0.1 Ncm, Δt = 20 µs; "
        f"a 10⁴-period run (≈10⁹ steps) takes ≈ {1e9 * t_sim / steps_sim:.0f} s "
        "at the simulate() rate. One clock runs the lane kernel's scalar loop; ensembles "
        "(next section) fill SIMD lanes."
    )
    return [
        {
            "title": "Fixed-step kernel vs naive reference (steps per second)",
            "rows": rows,
            "notes": notes,
        }
    ]
