"""``horolab warm-up``: compile every numba kernel once, with progress."""

from __future__ import annotations

import argparse
import time

from ..processes import available_cores
from ..validate import count


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "warm-up",
        help="compile every kernel once (e.g. for a cluster image)",
        description=(
            "Compile every numba kernel horolab uses (each escapement family and noise "
            "kind of the fixed scheme, the event scheme, the gas) by tiny runs. The "
            "compiled code is cached beside the installed package, so that no later "
            "command on this machine waits for the compiler. Already cached kernels "
            "only load (a second warm-up takes seconds). On a machine with several "
            "cores the steps run in worker processes, one per core, and then once more "
            "in this process as a check that every kernel loads from the cache."
        ),
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes (default: one per core; 1: every step in this process)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..warm_up import Check, steps, warm_up

    if args.workers is not None:
        count("--workers", args.workers, 1, 8 * available_cores())
    t0 = time.perf_counter()
    width = max(len(step.label) for step in steps())
    print("horolab warm-up: compiling every kernel (cached for later runs)", flush=True)
    for item in warm_up(args.workers):
        if isinstance(item, Check):
            line = "every kernel loads from the cache"
            if item.compiled:
                line = f"compiled again here (lost from numba's index): {'; '.join(item.compiled)}"
            print(f"  check ({item.seconds:.1f} s): {line}", flush=True)
            continue
        i, n, label, seconds = item
        print(f"  [{i:2d}/{n}] {label:<{width}s} {seconds:6.1f} s", flush=True)
    print(f"done in {time.perf_counter() - t0:.1f} s", flush=True)
    return 0
