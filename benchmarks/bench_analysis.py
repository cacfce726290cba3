"""Timekeeping statistics: analyze_periods on 10^4..10^6 periods, and its parts at 10^6.

The box count of segments, DFA and R/S run numba kernels (cached beside the source
after their first compile); the first call (imports, numba's start and kernel loading)
is timed apart from the steady state (median of 3 runs). The baseline is one plain numpy
pass over the same series (mean, std, cumsum), measured in the same run.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _time(fn, repeat: int = 3) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def run() -> list[dict]:
    from horolab import analysis as A
    from horolab.io import write_table

    rng = np.random.default_rng(0)
    big = 1.8 + 0.009 * A.fractional_gaussian_noise(10**6, 0.7, rng)

    def baseline(p):
        return lambda: (p.mean(), p.std(), np.cumsum(p - p.mean()))

    t0 = time.perf_counter()
    A.analyze_periods(big[: 10**4])
    first = time.perf_counter() - t0
    rows = []
    for n in (10**4, 10**5, 10**6):
        p = big[:n]
        t = _time(lambda p=p: A.analyze_periods(p))
        b = _time(baseline(p), repeat=5)
        rows.append({"periods": n, "analyze_periods_s": t, "numpy_pass_s": b, "ratio": t / b})
    sections = [
        {
            "title": "analyze_periods (all statistics, 16 surrogates per Hurst uncertainty)",
            "rows": rows,
            "notes": f"First call at 10^4 periods (imports and warm-up included): {first:.2f} s. "
            "Series: fractional Gaussian noise, H = 0.7, 1.8 s +- 9 ms.",
        }
    ]
    te = A.total_error(big)
    parts = [
        (
            "period statistics + histogram + tails + ACF",
            lambda: (
                A.period_statistics(big),
                A.period_histogram(big),
                A.tail_excess(big),
                A.autocorrelation(big),
            ),
        ),
        (
            "accuracy + accumulated error + rate",
            lambda: (A.accuracy(big), A.accumulated_error(big), A.rate(big)),
        ),
        ("total error", lambda: A.total_error(big)),
        ("box counting (segments)", lambda: A.box_counting(te.time_s, te.error_s)),
        ("box counting (points)", lambda: A.box_counting(te.time_s, te.error_s, cover="points")),
        ("D vs length (19 lengths, windows)", lambda: A.dimension_vs_length(te.time_s, te.error_s)),
        ("Higuchi", lambda: A.higuchi_dimension(te.error_s)),
        ("DFA1", lambda: A.hurst_dfa(big)),
        ("R/S", lambda: A.hurst_rs(big)),
        ("surrogate spread (16 x 2^15)", lambda: A.surrogate_spread(A.hurst_dfa(big))),
        ("ADEV + MDEV + TDEV with CIs", lambda: A.clock_stability(big)),
    ]
    b = _time(baseline(big), repeat=5)
    part_rows = []
    for name, fn in parts:
        t = _time(fn)
        part_rows.append({"part": name, "seconds": t, "ratio_to_numpy_pass": t / b})
    sections.append({"title": "Parts at 10^6 periods", "rows": part_rows})
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "periods.csv"
        write_table(path, {"period_s": big})
        env = dict(os.environ)
        cmd = [sys.executable, "-m", "horolab", "analyze", str(path), "--json"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        cli = time.perf_counter() - t0
        t0 = time.perf_counter()
        subprocess.run(cmd + ["--plot", str(Path(d) / "plots")], check=True, capture_output=True)
        cli_plot = time.perf_counter() - t0
    sections.append(
        {
            "title": "horolab analyze on a 10^6-row CSV (process start, CSV parsing included)",
            "rows": [
                {"command": "analyze --json", "seconds": cli},
                {"command": "analyze --json --plot DIR", "seconds": cli_plot},
            ],
        }
    )
    return sections
