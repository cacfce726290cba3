"""Threads for compiled kernels that release the GIL: one per group of lanes.

Both lane kernels (:mod:`horolab.engine.lanes`, :mod:`horolab.engine.lanes_events`)
split an ensemble into groups of chunks, one per core, and run each group's kernel on
a thread of its own: the kernels are compiled ``nogil``, so the threads run in
parallel. (numba's ``parallel=True`` would do the same inside one compiled function,
at several times the compile time of each kernel variant.)
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

#: the threads, and how many there are
_POOL: tuple[ThreadPoolExecutor, int] | None = None


def _pool(n: int) -> ThreadPoolExecutor:
    """At least ``n`` threads, made on first use and again if more are wanted."""
    global _POOL
    if _POOL is None or _POOL[1] < n:
        if _POOL is not None:
            _POOL[0].shutdown()
        _POOL = (ThreadPoolExecutor(max_workers=n), n)
    return _POOL[0]


def on_threads(fn: Callable[[int], None], items: list[int]) -> None:
    """``fn(item)`` for every item, each on a thread of its own (in this thread if there
    is one): for work in compiled code that releases the GIL, as the groups' kernels
    and the drawing of their raw numbers."""
    if len(items) == 1:
        fn(items[0])
    elif items:
        list(_pool(len(items)).map(fn, items))
