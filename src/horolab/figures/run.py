"""Run figures: compute, write, and keep a manifest of what was made."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from .._version import __version__
from ..errors import HorolabError
from ..io import write_json
from . import available, figure_module
from .base import Context, FigureOutput, write_outputs

MANIFEST = ".horolab-reproduce.json"


def prepare_out_dir(out_dir: Path, force: bool) -> None:
    """Create ``out_dir``; refuse a non-empty folder that horolab did not make, unless force."""
    if out_dir.exists() and not out_dir.is_dir():
        raise HorolabError(f"{out_dir} exists and is not a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not (out_dir / MANIFEST).exists():
        if not force:
            raise HorolabError(
                f"{out_dir} is not empty and was not made by horolab reproduce; "
                "pass --force to write into it"
            )
    out_dir.mkdir(parents=True, exist_ok=True)


def compute_seeds(module, ctx: Context) -> list[FigureOutput]:
    """The figure's outputs for seed indices 0 … ``ctx.seeds − 1``.

    Under the paper-grade default (no ``--seeds``), a figure whose statistic needs more
    seeds for a verdict that does not flip with the root seed asks for them
    (``PAPER_SEEDS``).

    A figure without randomness of its own (``SEEDED = False``: noiseless, or only the
    measured clock) is made once. A module with ``combine(outputs)`` draws its figure
    from every seed (say, error bars from the spread over seeds); otherwise the figure
    of seed index 0 is kept.
    """
    import matplotlib.pyplot as plt

    n = ctx.seeds if getattr(module, "SEEDED", True) else 1
    if ctx.default_seeds and not ctx.quick and n > 1:
        n = max(n, getattr(module, "PAPER_SEEDS", n))
    outputs = []
    try:
        for i in range(n):
            ctx.replicate = i
            outputs.append(module.compute(ctx))
    finally:
        ctx.replicate = 0
    for o in outputs[1:]:
        plt.close(o.figure)
    if n > 1 and hasattr(module, "combine"):
        combined = module.combine(outputs)
        if combined is not outputs[0]:
            plt.close(outputs[0].figure)
        outputs[0] = combined
    return outputs


def scheme_names(schemes: set[tuple[str, float]]) -> list[str]:
    """How a figure's clocks were integrated, e.g. ``["fixed-step Verlet, Δt = 20 µs"]``
    (steps of a millisecond or more in ms); empty for a figure that runs no clock (the
    gas, the recording's own analysis)."""
    names = {"verlet": "fixed-step Verlet", "rk4-events": "RK4 with events (Δt-invariant)"}

    def step(dt: float) -> str:
        return f"{dt * 1e3:g} ms" if dt >= 1e-3 else f"{dt * 1e6:g} µs"

    return [f"{names.get(s, s)}, Δt = {step(dt)}" for s, dt in sorted(schemes)]


def reproduce(names: list[str], ctx: Context, force: bool = False, log=print) -> dict[str, Any]:
    """Make the figures ``names`` (``["all"]`` for every one) into ``ctx.out_dir``."""
    have = available()
    if names == ["all"] or "all" in names:
        names = have
    for name in names:
        if name not in have:
            raise HorolabError(f"figure {name!r} does not exist; figures: all, {', '.join(have)}")
    prepare_out_dir(ctx.out_dir, force)
    manifest_path = ctx.out_dir / MANIFEST
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    manifest.setdefault("figures", {})
    for name in names:
        module = figure_module(name)
        t0 = time.perf_counter()
        run0, cached0 = ctx.simulations_run, ctx.simulations_cached
        ctx.schemes.clear()
        outputs = compute_seeds(module, ctx)
        output = outputs[0]
        seconds = time.perf_counter() - t0
        meta = {
            "label": module.LABEL,
            "title": module.TITLE,
            "caption": module.CAPTION,
            "quick": ctx.quick,
            "seed": ctx.seed,
            "seeds": len(outputs),
            "horolab_version": __version__,
            "seconds": round(seconds, 2),
            "simulations_run": ctx.simulations_run - run0,
            "simulations_cached": ctx.simulations_cached - cached0,
            "integration": scheme_names(ctx.schemes),
        }
        if len(outputs) > 1:
            meta["numbers_by_seed"] = [o.numbers for o in outputs]
        files = write_outputs(name, ctx.out_dir, output, meta)
        meta.pop("numbers_by_seed", None)
        manifest["figures"][name] = {**meta, "files": {k: Path(v).name for k, v in files.items()}}
        write_json(manifest_path, manifest, force=True)
        log(
            f"{name} ({module.LABEL}): {seconds:.1f} s, {meta['simulations_run']} simulations "
            f"run, {meta['simulations_cached']} reused -> {Path(files['png']).parent}"
        )
    return manifest
