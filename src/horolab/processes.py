"""Processes: how many cores this one may use, and children that end with their parent."""

from __future__ import annotations

import os
import sys
import threading


def available_cores() -> int:
    """Cores this process may use (its CPU affinity where the system reports it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


#: How often the watchdog of :func:`exit_with_parent` looks for its parent, s.
WATCHDOG_INTERVAL_S = 0.5
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def exit_with_parent(parent_pid: int, interval_s: float = WATCHDOG_INTERVAL_S) -> None:
    """Make this process end when the process ``parent_pid`` (its parent) ends.

    Two mechanisms, so that a worker left behind is impossible whatever kills the
    parent: on Linux the kernel sends this process SIGKILL when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread polls
    ``os.getppid()`` every ``interval_s`` and exits the process once it no longer
    names ``parent_pid`` (the orphan has been handed to another process). The
    thread needs the interpreter lock, so it is the fallback, not the first line.
    The parent must already be running this process's creation in its main thread
    (Linux ties the signal to the creating thread); :class:`LocalExecutor` does.
    """
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl: the thread
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            threading.Event().wait(interval_s)

    threading.Thread(target=watch, name="horolab-parent-watchdog", daemon=True).start()
