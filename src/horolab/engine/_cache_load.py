"""numba's cache loads, without its registry refresh: start-up time, not code, changes.

Before it loads a compiled function from the on-disk cache, numba (0.59–0.68 at least)
refreshes its target context (``Cache.load_overload`` calls
``target_context.refresh()``). The first refresh in a process imports and installs
every typing and lowering registry numba has, cffi's C parser among them where cffi
is installed: 0.13–0.2 s of every command that runs a kernel, on a 2-core machine. A
cache load needs none of it: it types and lowers nothing, it links machine code.

:func:`install` makes a cache load initialise only what that machine code calls into,
numba's runtime (NRT), and leaves the refresh to the first compilation, which does it
itself (``numba.core.compiler.compile_extra``): a cache miss compiles exactly as
before, and the machine code loaded is the same. Nothing is changed if numba's cache
does not look as expected.
"""

from __future__ import annotations

import functools


@functools.cache
def install() -> None:
    """Load cached functions without the registry refresh (once per process)."""
    try:
        from numba.core.caching import Cache
        from numba.core.runtime import rtsys
    except ImportError:  # pragma: no cover - another numba layout
        return
    needed = ("load_overload", "_load_overload", "_guard_against_spurious_io_errors")
    if not all(hasattr(Cache, name) for name in needed) or not hasattr(rtsys, "initialize"):
        return  # pragma: no cover - another numba layout

    def load_overload(self, sig, target_context):
        # (numba's own, less its first line: target_context.refresh())
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    load_overload.__doc__ = Cache.load_overload.__doc__
    Cache.load_overload = load_overload
