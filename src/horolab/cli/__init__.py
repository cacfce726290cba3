"""The ``horolab`` command: one subcommand per job.

Each subcommand lives in its own module here with two functions,
``register(subparsers)`` (adds its parser and sets ``func``) and the ``func`` it
sets, ``run(args) -> int``. User errors (:class:`~horolab.errors.HorolabError`)
print one line and give exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from ..errors import HorolabError

#: Subcommand modules, in the order ``horolab --help`` lists them.
SUBCOMMANDS = (
    "simulate",
    "analyze",
    "listen",
    "synth_audio",
    "gas",
    "sweep",
    "reproduce",
    "report",
    "fit",
    "warm_up",
)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        raise HorolabError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="horolab",
        description="Simulate, measure and understand how mechanical clocks keep time.",
    )
    from .._version import __version__

    parser.add_argument("--version", action="version", version=f"horolab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                continue  # subcommand not built yet
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``horolab`` command line; returns the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if getattr(args, "func", None) is None:
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except HorolabError as exc:
        # one line, whatever the message quotes (a file name or a CSV field may hold one)
        message = " ".join(str(exc).splitlines())
        print(f"horolab: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("horolab: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        # the system refused a read or a write after the checks passed (a full disk, a
        # file removed meanwhile): one line and status 1; the outputs are written
        # atomically, so no file of the user's is left half-written or replaced
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"horolab: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
