"""``horolab warm-up``: compile every numba kernel once, with progress."""

from __future__ import annotations

import argparse
import time


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "warm-up",
        help="compile every kernel once (e.g. for a cluster image)",
        description=(
            "Compile every numba kernel horolab uses (each escapement family and noise "
            "kind of the fixed scheme, the event scheme, the gas) by tiny runs. The "
            "compiled code is cached beside the installed package, so that no later "
            "command on this machine waits for the compiler. Already cached kernels "
            "only load (a second warm-up takes seconds)."
        ),
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..warm_up import warm_up

    t0 = time.perf_counter()
    print("horolab warm-up: compiling every kernel (cached for later runs)", flush=True)
    for i, n, label, seconds in warm_up():
        print(f"  [{i:2d}/{n}] {label:<58s} {seconds:6.1f} s", flush=True)
    print(f"done in {time.perf_counter() - t0:.1f} s", flush=True)
    return 0
