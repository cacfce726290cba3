"""``horolab fit``: the clock's digital twin, a model calibrated to a measured clock."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import HorolabError
from ..seeds import check_seed
from .common import add_clock_options, command_line, config_from_args

#: Suffixes read as recordings (through ``listen``'s robust method); anything else is a table.
AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".oga", ".aif", ".aiff", ".au", ".w64", ".caf", ".mp3")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fit",
        help="calibrate a clock model to a measured clock (its digital twin)",
        description=(
            "Fit a clock model to MEASURED: a period or tick-time table (as analyze reads) "
            "or a recording (as listen reads, robust method). The free parameters (default: "
            "the noise's strength and pendulum.quality_factor) are fitted by the (debiased) "
            "Whittle likelihood of the linear-noise period process and sampled with emcee; the "
            "length is brought to the measured mean period; the twin is then simulated in "
            "full and its statistics set beside the measured ones."
        ),
    )
    p.add_argument("measured", metavar="MEASURED", help="period/tick table or recording")
    add_clock_options(p)
    p.add_argument(
        "--free",
        action="append",
        default=[],
        metavar="SECTION.KEY[=LO:HI]",
        help="a parameter to fit, with its prior range (repeatable; default: noise strength and Q)",
    )
    p.add_argument(
        "--fixed-length",
        action="store_true",
        help="keep the configured pendulum length (default: match the measured mean period)",
    )
    p.add_argument(
        "--reference-period",
        type=float,
        metavar="S",
        help="nominal period for the rate in s/day, measured and twin (default: none)",
    )
    p.add_argument(
        "--input",
        choices=("auto", "periods", "ticks", "phase"),
        default="auto",
        help="what the table holds (as for analyze; phase: a clock logger's time-error log)",
    )
    p.add_argument(
        "--ticks-per-period", type=int, default=1, metavar="K", help="for tick times (default 1)"
    )
    p.add_argument("--seed", type=int, help="root seed of the sampler and the twins")
    p.add_argument("--twins", type=int, default=16, metavar="N", help="twin clocks simulated (16)")
    p.add_argument("--steps", type=int, default=600, metavar="N", help="emcee steps (600)")
    p.add_argument("--walkers", type=int, default=16, metavar="N", help="emcee walkers (16)")
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes for the twins (default: in this process, every core)",
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the twins on this Dask cluster")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--plot", metavar="DIR", help="write histogram, Allan deviation and posterior")
    p.add_argument("--out", metavar="TWIN.toml", help="write the twin's full configuration")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.set_defaults(func=run)


def _check_args(args: argparse.Namespace) -> None:
    from ..analysis._validate import PERIOD_RANGE_S
    from ..fit.api import SIZE_LIMITS
    from ..sweep.executors import available_cores
    from ..validate import count, in_range

    check_seed("--seed", args.seed)
    for name in ("twins", "steps", "walkers"):
        count(f"--{name}", getattr(args, name), *SIZE_LIMITS[name])
    count("--ticks-per-period", args.ticks_per_period, 1, 1_000_000)
    if args.workers is not None:  # more processes than cores only slow each other down
        count("--workers", args.workers, 1, 8 * available_cores())
    if args.workers is not None and args.scheduler:
        raise HorolabError("give either --workers or --scheduler, not both")
    if args.reference_period is not None:
        in_range("--reference-period", args.reference_period, *PERIOD_RANGE_S, unit="s")


def load_measured(args: argparse.Namespace):
    """The measured periods (s) and a description of where they came from."""
    path = Path(args.measured)
    if path.suffix.lower() in AUDIO_SUFFIXES:
        from ..audio.listen import listen

        heard = listen(path, method="robust", progress=False)
        return heard.periods.period_s, {"path": str(path), "kind": "recording (listen, robust)"}
    from ..analysis.loading import load_period_record

    rec = load_period_record(path, input=args.input, ticks_per_period=args.ticks_per_period)
    for note in rec.notes:
        print(f"horolab: note: {note}", file=sys.stderr)
    return rec.periods_s, {"path": str(path), "kind": rec.input}


def run(args: argparse.Namespace) -> int:
    from ..compile_notice import notice
    from ..config import config_to_toml
    from ..fit import fit
    from ..fit.api import check_periods
    from ..fit.format import format_fit
    from ..fit.params import free_parameters
    from ..io import atomic_write_text, check_output, to_json

    _check_args(args)
    notice()  # a line while a kernel compiles (a first run), on a terminal
    cfg = config_from_args(args)
    free_parameters(cfg, args.free or None)  # every key and range checked before the work
    if args.out:
        check_output("--out", args.out, args.force)
    if args.plot:
        from ..fit.plot import check_plot_dir

        check_plot_dir(args.plot, args.force)
    periods, source = load_measured(args)
    periods = check_periods(periods)
    executor = None
    if args.scheduler:
        from ..sweep import DaskExecutor

        executor = DaskExecutor(args.scheduler)
    elif args.workers:
        from ..sweep import LocalExecutor

        executor = LocalExecutor(args.workers)
    workers = executor.workers if executor is not None and hasattr(executor, "workers") else 1
    print("horolab: fitting (likelihood, sampler), then simulating the twins", file=sys.stderr)
    try:
        result = fit(
            periods,
            cfg,
            args.free or None,
            seed=args.seed,
            fixed_length=args.fixed_length,
            twins=args.twins,
            walkers=args.walkers,
            steps=args.steps,
            executor=executor,
            batches=max(1, int(workers)),
            reference_period_s=args.reference_period,
        )
    finally:
        if executor is not None:
            executor.close()
    report = {"measured": source, **result.to_dict(), "command": command_line()}
    if args.out:
        header = "horolab twin: the model fitted to " + source["path"] + "\n" + command_line()
        path = atomic_write_text(args.out, config_to_toml(result.config, header), force=args.force)
        print(f"horolab: wrote {path}", file=sys.stderr)
    if args.plot:
        from ..fit.plot import write_plots

        for path in write_plots(result, args.plot, force=args.force):
            print(f"horolab: wrote {path}", file=sys.stderr)
    print(to_json(report) if args.json else format_fit(result, source))
    return 0
