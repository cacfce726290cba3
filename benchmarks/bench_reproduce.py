"""Paper-grade `horolab reproduce all`: wall time of every figure (target: each < 1 hour).

Runs the paper-grade reproduction with one seed per figure (``--seeds 1``; the
default of 8 seeds costs about 8× for every figure with noise) into a fresh
temporary folder, so no
cached simulation is reused, and records each figure's time from its manifest. It
takes a quarter of an hour or more on 2 cores, so it is not part of ``make bench``:
run ``make bench-reproduce``. With ``HOROLAB_REPRODUCE_DIR`` set to a folder that a
fresh paper-grade ``horolab reproduce all --out DIR`` made, its manifest is read
instead of running again.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run() -> list[dict]:
    given = os.environ.get("HOROLAB_REPRODUCE_DIR")
    t0 = time.perf_counter()
    if given:
        out = Path(given)
        total = None
    else:
        out = Path(tempfile.mkdtemp(prefix="horolab-reproduce-")) / "out"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "horolab",
                "reproduce",
                "all",
                "--seeds",
                "1",
                "--out",
                str(out),
            ],
            check=True,
        )
        total = time.perf_counter() - t0
    manifest = json.loads((out / ".horolab-reproduce.json").read_text())
    rows = []
    for name, m in manifest["figures"].items():
        rows.append(
            {
                "figure": name,
                "label": m["label"],
                "seconds": m["seconds"],
                "simulations run": m["simulations_run"],
                "reused from other figures": m["simulations_cached"],
                "paper-grade": not m["quick"],
                "seeds": m.get("seeds", 1),
                "integration": "; ".join(m.get("integration", [])) or "no clock",
            }
        )
    seconds = sum(r["seconds"] for r in rows)
    notes = (
        f"Sum of the figures: {seconds:.0f} s ({seconds / 60:.1f} min)"
        + (f"; the whole command {total:.0f} s" if total else "")
        + ". Figures share simulations through the cache (e.g. escapements reuses the "
        "grasshopper runs of accuracy-vs-entropy), so a figure run alone can take longer "
        "than listed here. Target: every figure under an hour on this machine."
    )
    return [
        {
            "title": "horolab reproduce all (paper-grade), time per figure",
            "rows": rows,
            "notes": notes,
        }
    ]
