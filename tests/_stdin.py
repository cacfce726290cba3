"""Standard input for the command line in tests: bytes fed as ``sys.stdin``."""

from __future__ import annotations

import io
import sys


def feed(monkeypatch, data: bytes) -> None:
    """Make ``data`` the process's standard input (text wrapper over the bytes)."""
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))
