"""Sphinx extension: one page per ``horolab`` subcommand, written at build time.

The pages are generated from the real argparse parser (:func:`horolab.cli.build_parser`),
so a subcommand added to the CLI gets its page, with every option, without any edit
here. What argparse cannot know (the output files and their columns, the JSON keys,
the exit codes) is written by hand in ``docs/cli_notes/<command>.md`` and included.
The generated folder ``docs/commands/`` is not committed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)


def subcommands() -> list[tuple[str, str]]:
    """(name, one-line help) of every subcommand, in the order ``horolab --help`` lists."""
    from horolab.cli import build_parser

    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            return [(name, helps.get(name, "")) for name in action.choices]
    return []


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def _page(name: str, help_line: str, notes: Path) -> str:
    lines = [
        f"(cli-{name})=",
        f"# `horolab {name}`",
        "",
        f"{help_line[:1].upper()}{help_line[1:]}." if help_line else "",
        "",
        "## Options",
        "",
        "```{eval-rst}",
        ".. argparse::",
        "   :module: horolab.cli",
        "   :func: build_parser",
        "   :prog: horolab",
        f"   :path: {name}",
        "   :nodefault:",
        "```",
        "",
    ]
    if notes.is_file():
        lines += [f"```{{include}} ../cli_notes/{notes.name}", "```", ""]
    else:
        lines += [
            "```{note}",
            f"The output files, JSON keys and exit codes of `horolab {name}` are not",
            f"described here yet (add `docs/cli_notes/{name}.md`); the common rules of",
            "{ref}`cli-exit-codes` hold.",
            "```",
            "",
        ]
    return "\n".join(lines)


def generate(app) -> None:
    """Write ``docs/commands/``: an index and one page per subcommand."""
    src = Path(app.srcdir)
    out = src / "commands"
    out.mkdir(exist_ok=True)
    notes_dir = src / "cli_notes"
    cmds = subcommands()
    for name, help_line in cmds:
        _write_if_changed(out / f"{name}.md", _page(name, help_line, notes_dir / f"{name}.md"))
    for stale in out.glob("*.md"):
        if stale.stem not in {n for n, _ in cmds} | {"index"}:
            stale.unlink()
    index = [
        "# Command line",
        "",
        "```{include} ../cli_notes/_common.md",
        "```",
        "",
        "| command | what it does |",
        "|---|---|",
        *[f"| {{ref}}`horolab {n} <cli-{n}>` | {h} |" for n, h in cmds],
        "",
        "```{toctree}",
        ":hidden:",
        "",
        *cmds_names(cmds),
        "```",
        "",
    ]
    _write_if_changed(out / "index.md", "\n".join(index))
    logger.info(f"horolab: wrote {len(cmds)} command pages")


def cmds_names(cmds: list[tuple[str, str]]) -> list[str]:
    return [n for n, _ in cmds]


#: What ``make demo`` runs; its output is shown on the getting-started page.
DEMO = ("simulate", "--preset", "fig5", "--periods", "200", "--seed", "1")


def run_demo(app) -> None:
    """Run the demo command and keep its output for the getting-started page."""
    import subprocess
    import sys

    out = Path(app.srcdir) / "_generated"
    out.mkdir(exist_ok=True)
    done = subprocess.run(
        [sys.executable, "-m", "horolab", *DEMO], capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"horolab {' '.join(DEMO)} exited {done.returncode}: {done.stderr}")
    text = f"$ horolab {' '.join(DEMO)}\n{done.stdout}"
    _write_if_changed(out / "demo.txt", text)
    help_text = subprocess.run(
        [sys.executable, "-m", "horolab", "--help"], capture_output=True, text=True, check=True
    ).stdout
    _write_if_changed(out / "help.txt", f"$ horolab --help\n{help_text}")


def setup(app):
    app.connect("builder-inited", generate)
    app.connect("builder-inited", run_demo)
    return {"parallel_read_safe": True, "version": "1"}
