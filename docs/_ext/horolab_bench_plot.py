"""Sphinx extension: the benchmarks page's plot, drawn at build time from BENCHMARKS.md.

``make bench`` writes BENCHMARKS.md; this reads its ensemble table (ns per clock-step
against the number of clocks) and draws ``docs/_generated/ns_per_clock_step.png``, so
the plot always shows the numbers of the page beside it and no image is committed.
"""

from __future__ import annotations

import re
from pathlib import Path

from sphinx.errors import ExtensionError
from sphinx.util import logging

logger = logging.getLogger(__name__)

SECTION = "### Ensemble kernel vs naive scalar loop"


def read_table(text: str, heading: str) -> list[dict[str, str]]:
    """The first Markdown table after ``heading``, as rows of {column: cell}."""
    start = text.find(heading)
    if start < 0:
        raise ExtensionError(f"BENCHMARKS.md has no section {heading!r}")
    lines = [ln.strip() for ln in text[start:].splitlines()[1:]]
    rows: list[list[str]] = []
    for ln in lines:
        if ln.startswith("|"):
            rows.append([c.strip() for c in ln.strip("|").split("|")])
        elif rows:
            break
    if len(rows) < 3:
        raise ExtensionError(f"BENCHMARKS.md: no table under {heading!r}")
    header, body = rows[0], rows[2:]
    return [dict(zip(header, r, strict=False)) for r in body]


def ensemble_points(rows: list[dict[str, str]]) -> dict[str, list[tuple[int, float]]]:
    """Series of (clocks, ns per clock-step per core), keyed by what ran."""
    series: dict[str, list[tuple[int, float]]] = {}
    for r in rows:
        what = re.sub(r",? (torques|noise drawn).*$", "", r["what"])
        what = re.sub(r", \d+ periods$", "", what)
        series.setdefault(what, []).append(
            (int(r["clocks"]), float(r["ns per clock-step per core"]))
        )
    return series


def draw(app) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    src = Path(app.srcdir)
    text = (src.parent / "BENCHMARKS.md").read_text()
    series = ensemble_points(read_table(text, SECTION))
    out = src / "_generated"
    out.mkdir(exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
    for what, pts in series.items():
        pts.sort()
        x, y = zip(*pts, strict=True)
        ax.plot(x, y, "o-" if len(pts) > 1 else "s", label=what)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("clocks in the ensemble")
    ax.set_ylabel("ns per clock-step per core")
    ax.set_title("Fixed 20 µs scheme, noise included (BENCHMARKS.md)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(out / "ns_per_clock_step.png", dpi=110)
    plt.close(fig)
    logger.info("horolab: drew the benchmarks plot")


def setup(app):
    app.connect("builder-inited", draw)
    return {"parallel_read_safe": True, "version": "1"}
