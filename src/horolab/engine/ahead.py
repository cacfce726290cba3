"""Compile a kernel in a second process while this one compiles the one it needs first.

A first run on a machine (an empty numba cache) compiles two kernels one after the
other: the event scheme of the limit-cycle search (:mod:`horolab.engine.limit_cycle`),
then the fixed scheme's loop for the clocks (the single-clock loop or the lanes).
numba compiles on one core. On a machine with two or more, :func:`start` has a child
process compile the second kernel meanwhile, by a tiny run of its own that writes it
to numba's cache; :meth:`Ahead.wait`, called before this process first calls it,
waits for the child, and the call then loads the kernel from the cache. The work can
be shared finer: the lanes' kernel compiles its event pass last (a function of its
own, a third of its time), so this process compiles that one first, and the child's
kernel loads it (:func:`horolab.engine.lanes.compile_event_pass`). On the 2-core
machine of BENCHMARKS.md the first ``horolab sweep`` of 64 points compiles in 13 s
where one process took 22–25, and the first ``horolab simulate`` in 7 s where it took 12.

Nothing is started unless both kernels are missing from the cache (a warm run starts
no process), nor in a process that :mod:`multiprocessing` started (a sweep's or a
cluster's workers, which compile side by side already); ``HOROLAB_COMPILE_AHEAD=0``
turns it off. The child ends with this process, whatever ends it
(:func:`horolab.processes.exit_with_parent`). A child that fails only costs the time
it ran: this process then compiles the kernel itself, as it would have.

While this process waits, listeners of numba's compile events see the wait as the
kernel's compilation; the first-run notice (:mod:`horolab.compile_notice`) says it
runs in a second process and times it from the child's start.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..processes import available_cores as _cores
from ..processes import exit_with_parent

#: the environment variable that turns compiling ahead off ("0")
ENV = "HOROLAB_COMPILE_AHEAD"
#: the longest wait for a child (s); after it, this process compiles the kernel itself
WAIT_S = 600.0


def cached_signatures(dispatcher: Any) -> list | None:
    """The signatures of ``dispatcher`` (a ``cache=True`` function) whose machine code
    numba's cache holds for this machine and these sources; None where it cannot tell
    (no cache, an unreadable index, another numba layout)."""
    cache = getattr(dispatcher, "_cache", None)
    index = getattr(cache, "_cache_file", None)
    if index is None or not hasattr(cache, "_index_key"):
        return None
    try:
        key = cache._index_key(None, dispatcher.targetctx.codegen())
        return [k[0] for k in index._load_index() if k[1:] == key[1:]]
    except Exception:  # noqa: BLE001 - an unreadable index: let numba decide
        return None


def is_cached(dispatcher: Any) -> bool:
    """Whether numba's cache holds machine code of ``dispatcher`` for this machine and
    these sources, for any signature (:func:`cached_signatures`). True where it cannot
    tell: then nothing is compiled ahead."""
    sigs = cached_signatures(dispatcher)
    return sigs is None or bool(sigs)


def enabled() -> bool:
    """Whether this process may compile ahead: two cores or more, not turned off, not a
    worker process of :mod:`multiprocessing`."""
    return (
        os.environ.get(ENV, "1") != "0"
        and _cores() >= 2
        and multiprocessing.parent_process() is None
    )


@dataclass
class Ahead:
    """A child process compiling ``kernel`` (:func:`start`)."""

    kernel: Any
    process: subprocess.Popen
    #: when the child started (``time.perf_counter()``)
    since: float = field(default_factory=time.perf_counter)

    def wait(self) -> bool:
        """Wait for the child (at most ``WAIT_S``); whether it compiled the kernel."""
        import numba.core.event as ev

        data = {"dispatcher": self.kernel, "args": (), "return_type": None}
        data["ahead_since"] = self.since  # for the first-run notice: since when
        with ev.trigger_event("numba:compile", data=data):
            try:
                self.process.wait(WAIT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode == 0


def start(kernel: Any, first: Any, run: Callable[..., Any], *args: Any) -> Ahead | None:
    """Have a child process compile ``kernel`` by calling ``run(*args)`` (a module-level
    function and picklable arguments, a tiny run that calls it), if this process is
    about to compile ``first`` before it; None where nothing was started.

    Parameters
    ----------
    kernel : the numba dispatcher the child compiles (and this process then loads).
    first : the dispatcher this process compiles meanwhile.
    run, args : what the child runs.
    """
    if not enabled() or is_cached(first) or is_cached(kernel):
        return None
    env = dict(os.environ)
    env[ENV] = "0"  # the child compiles one kernel, and starts nothing
    # the child imports horolab from where this process did
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
    try:
        process = subprocess.Popen(
            [sys.executable, "-m", __name__, str(os.getpid())],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
    except OSError:
        return None
    try:
        with process.stdin:  # type: ignore[union-attr]
            pickle.dump((run, args), process.stdin)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        process.kill()  # nothing to run: this process compiles the kernel itself
        process.wait()
        return None
    return Ahead(kernel, process)


def _main() -> None:
    """The child: the run :func:`start` sent on standard input; it ends with its parent
    (the process id its command line names)."""
    exit_with_parent(int(sys.argv[1]))
    run, args = pickle.load(sys.stdin.buffer)  # noqa: S301 - sent by this package's parent
    run(*args)


if __name__ == "__main__":
    _main()
