"""Say so while numba compiles a kernel (the first use of a variant on a machine).

numba compiles a kernel the first time it is called with new argument types and
caches the machine code beside the source; later runs load it in milliseconds. A
first run can therefore sit for many seconds with nothing to show: :func:`notice`
installs a listener on numba's compile events that prints one line when a kernel
starts compiling and its time when it is done. Only compiles that miss the cache
raise the event, so a warm run prints nothing.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

_installed: list[_Notice] = []


class _Notice:
    """The listener: one line per compile started from Python (nested ones are quiet)."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.local = threading.local()

    def _depth(self) -> int:
        return getattr(self.local, "depth", 0)

    def on_start(self, event) -> None:
        depth = self._depth()
        self.local.depth = depth + 1
        if depth == 0:
            # a kernel compiled in a second process (horolab.engine.ahead): the time
            # since that process started
            since = event.data.get("ahead_since")
            self.local.t0 = time.perf_counter() if since is None else since
            name = getattr(event.data.get("dispatcher"), "__name__", "a kernel")
            where = "" if since is None else " in a second process"
            print(
                f"horolab: compiling {name}{where} (first use on this machine; cached "
                "afterwards) …",
                file=self.stream,
                flush=True,
            )

    def on_end(self, event) -> None:
        self.local.depth = self._depth() - 1
        if self.local.depth == 0:
            dt = time.perf_counter() - self.local.t0
            print(f"horolab: compiled in {dt:.1f} s", file=self.stream, flush=True)


def notice(stream: TextIO | None = None, enabled: bool | None = None) -> None:
    """Print a line on ``stream`` (stderr) whenever numba compiles a kernel from now on.

    ``enabled=None``: only when the stream is a terminal. Installing twice is a no-op.
    """
    stream = sys.stderr if stream is None else stream
    if enabled is None:
        enabled = stream.isatty()
    if not enabled or _installed:
        return
    import numba.core.event as ev

    listener = _Notice(stream)

    class _Listener(ev.Listener):
        def on_start(self, event):
            listener.on_start(event)

        def on_end(self, event):
            listener.on_end(event)

    ev.register("numba:compile", _Listener())
    _installed.append(listener)
