"""``horolab listen``: measure a clock from a recording of its ticking."""

from __future__ import annotations

import argparse
import math
import sys

from ..errors import HorolabError
from ..io import check_output, to_json, write_table
from .common import check_plot_path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "listen",
        help="measure a clock from a recording of its ticking",
        description=(
            "Find every beat in a recording (WAV, FLAC, ... at any sample rate) and report "
            "beats per hour, rate, beat error and the scatter of periods. The robust method "
            "(default) times each tick against a template to a fraction of a sample and "
            "skips knocks; the paper's method uses a fixed threshold and the ±5 % rule."
        ),
    )
    p.add_argument("recording", metavar="RECORDING", help="audio file")
    p.add_argument("--out", metavar="FILE", help="beat table (.csv or .parquet)")
    p.add_argument(
        "--periods-out",
        metavar="FILE",
        help="period table in the format of `horolab simulate --out` (.csv or .parquet)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="waveform, periods and paper strip")
    p.add_argument(
        "--nominal-period",
        type=float,
        metavar="S",
        help="the period (two beats) the rate refers to, s (default: nearest standard beat)",
    )
    p.add_argument(
        "--method",
        choices=("robust", "paper"),
        default="robust",
        help="detection method (default robust)",
    )
    p.add_argument(
        "--channel", type=int, default=0, metavar="N", help="channel to analyse, from 0 (default 0)"
    )
    p.add_argument("--start", type=float, metavar="S", help="analyse from this time, s")
    p.add_argument("--duration", type=float, metavar="S", help="analyse this long, s")
    p.add_argument(
        "--threshold",
        type=float,
        metavar="X",
        help="paper's method: fixed threshold (full scale) instead of the scan",
    )
    p.add_argument(
        "--highpass",
        type=float,
        metavar="HZ",
        help="robust method: high-pass cut-off, Hz (default 300; 0 = none)",
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show progress bars (default: on a terminal)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..audio import PaperSettings, RobustSettings, listen
    from .common import command_line

    if args.threshold is not None and args.method != "paper":
        raise HorolabError("--threshold applies to --method paper only")
    if args.highpass is not None and args.method != "robust":
        raise HorolabError("--highpass applies to --method robust only")
    if args.highpass is not None and not (math.isfinite(args.highpass) and args.highpass >= 0):
        raise HorolabError(f"--highpass {args.highpass} must be a number >= 0 (Hz)")
    for option, path in (("--out", args.out), ("--periods-out", args.periods_out)):
        if path:
            check_output(path, args.force, option, sidecar=True)
    if args.plot:
        check_plot_path(args.plot, args.force)
    if args.method == "paper":
        settings = PaperSettings(threshold=args.threshold)
    else:
        settings = RobustSettings()
        if args.highpass is not None:
            settings = replace(settings, highpass_hz=args.highpass)
    result = listen(
        args.recording,
        method=args.method,
        nominal_period_s=args.nominal_period,
        channel=args.channel,
        start_s=args.start,
        duration_s=args.duration,
        settings=settings,
        progress=args.progress,
    )
    meta = result.metadata(command_line())
    if args.out:
        write_table(args.out, result.beats.columns(), force=args.force, sidecar=meta)
    if args.periods_out:
        write_table(args.periods_out, result.periods.columns(), force=args.force, sidecar=meta)
    if args.plot:
        from ..audio.plot import plot_listen

        plot_listen(result, args.plot, force=args.force)
    if args.json:
        print(to_json(result.to_dict()))
    else:
        print(format_summary(result))
    s = result.summary
    if (
        s.nominal_source != "given"
        and math.isfinite(s.rate_s_per_day)
        and abs(s.rate_s_per_day) > 1000
    ):
        print(
            f"horolab: note: {s.beats_per_hour:.1f} beats/h is far from the nearest standard "
            f"beat ({s.nominal_beats_per_hour:g}/h); give --nominal-period for a meaningful "
            "rate",
            file=sys.stderr,
        )
    return 0


def format_summary(result) -> str:
    s = result.summary

    def f(x: float, spec: str, unit: str = "") -> str:
        if x is None or (isinstance(x, float) and not math.isfinite(x)):
            return "n/a"
        return f"{x:{spec}}{unit}"

    lines = [
        f"horolab listen — {result.info.path} (channel {result.channel}, "
        f"{result.info.sample_rate_hz} Hz, {result.duration_s:.1f} s), {s.method} method",
        f"  beats per hour       {f(s.beats_per_hour, '.2f')}"
        f"   (nominal {f(s.nominal_beats_per_hour, '.6g')}, {s.nominal_source})",
        f"  mean period          {f(s.mean_period_s, '.7f', ' s')} ± "
        f"{f(s.mean_period_uncertainty_s, '.2g', ' s')}   (nominal "
        f"{f(s.nominal_period_s, '.7g', ' s')})",
        f"  rate                 {f(s.rate_s_per_day, '+.2f', ' s/day')} ± "
        f"{f(s.rate_uncertainty_s_per_day, '.2g', ' s/day')}",
        f"  beat error           {f(s.beat_error_ms, '.3f', ' ms')} ± "
        f"{f(s.beat_error_uncertainty_ms, '.2g', ' ms')}",
        f"  σ of periods         {f(s.sigma_period_s * 1e3, '.4g', ' ms')}   "
        f"σ of beat intervals {f(s.sigma_beat_interval_s * 1e3, '.4g', ' ms')}",
        f"  beats                {s.beats_found} found, {s.beats_missed} missed, "
        f"{s.beats_rejected} rejected; {s.periods} periods"
        + (f" ({s.periods_rejected} discarded by the 5 % rule)" if s.method == "paper" else ""),
    ]
    if result.threshold is not None:
        lines.append(f"  threshold            {result.threshold:.4g} (full scale)")
    return "\n".join(lines)
