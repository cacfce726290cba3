"""Plots of a fit: measured against twin, and the posterior of the free parameters."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from ..io import atomic_write_bytes, check_output, check_output_dir
from .api import FitResult
from .statistics import overlapping_adev

#: The files ``--plot DIR`` writes.
PLOT_FILES = {
    "histogram": "fit_histogram.png",
    "adev": "fit_adev.png",
    "posterior": "fit_posterior.png",
}


def check_plot_dir(path: str | os.PathLike[str], force: bool) -> Path:
    """Fail before the fit, not after it, if the plots could not be written."""
    d = check_output_dir("--plot", path)
    if d.is_dir():
        for name in PLOT_FILES.values():
            check_output("--plot", d / name, force)
    return d


def _save(fig, path: Path, force: bool) -> Path:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue(), force=force)


def write_plots(
    result: FitResult, folder: str | os.PathLike[str], force: bool = False
) -> list[Path]:
    """Write the period histogram, the Allan deviation and the posterior into ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    out = []
    p = result.measured_periods_s
    twins = result.twin_periods_s

    fig, ax = plt.subplots(figsize=(6, 4))
    bins = np.histogram_bin_edges(np.concatenate([p, *twins]) if twins else p, bins=40)
    ax.hist(p, bins=bins, density=True, histtype="step", lw=2, color="k", label="measured")
    if twins:
        ax.hist(
            np.concatenate(twins),
            bins=bins,
            density=True,
            alpha=0.4,
            color="C0",
            label=f"twin ({len(twins)} clocks)",
        )
    ax.set_xlabel("period (s)")
    ax.set_ylabel("density (1/s)")
    ax.legend()
    ax.set_title("Period histogram: measured and twin")
    out.append(_save(fig, d / PLOT_FILES["histogram"], force))

    fig, ax = plt.subplots(figsize=(6, 4))
    factors = tuple(int(m) for m in 2 ** np.arange(0, int(np.log2(max(p.size // 8, 2))) + 1))
    tau = np.array(factors) * p.mean()
    ax.loglog(tau, overlapping_adev(p, factors), "ko-", label="measured")
    if twins:
        curves = np.array([overlapping_adev(t, factors) for t in twins])
        lo, hi = np.nanquantile(curves, [0.05, 0.95], axis=0)
        ax.fill_between(tau, lo, hi, color="C0", alpha=0.3, label="twin 5-95 %")
        ax.loglog(tau, np.nanmedian(curves, axis=0), "C0-", label="twin median")
    ax.set_xlabel("averaging time τ (s)")
    ax.set_ylabel("Allan deviation of the rate")
    ax.legend()
    ax.set_title("Allan deviation: measured and twin")
    out.append(_save(fig, d / PLOT_FILES["adev"], force))

    labels = list(result.method["free"])
    samples = result.samples
    if samples.shape[1] >= 2:
        import corner

        fig = corner.corner(
            samples,
            labels=labels,
            quantiles=[0.05, 0.5, 0.95],
            show_titles=True,
            title_fmt=".3g",
            axes_scale=[
                "log" if result.parameters[k]["scale"] == "log" else "linear" for k in labels
            ],
        )
    else:
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.hist(samples[:, 0], bins=50, density=True, color="C0")
        for key in ("ci_low", "estimate", "ci_high"):
            ax.axvline(
                result.parameters[labels[0]][key], color="k", ls="--" if key != "estimate" else "-"
            )
        ax.set_xlabel(labels[0])
        ax.set_ylabel("posterior density")
    out.append(_save(fig, d / PLOT_FILES["posterior"], force))
    return out
