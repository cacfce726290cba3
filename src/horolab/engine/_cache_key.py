"""numba's cache keys, with the engine's sources in them: no kernel loads stale.

numba keys a cached function by its own bytecode and closure, and drops a file's whole
index when that file changes; it does not see the functions a kernel inlines from other
files, nor the global arrays it reads. A lane kernel in ``lanes.py`` cached before
``ziggurat.py`` changed its table would load with the old table, and draw other normals
than a kernel compiled after the change.

:func:`install` adds to the cache key of every function of ``horolab.engine`` a hash of
the sources of ``horolab.engine`` and ``horolab.model`` (whose codes and constants the
kernels read): after an edit to any of them, or an update of horolab, the kernels
compile again rather than load old machine code. Nothing is changed if numba's cache
does not look as expected.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

#: the subpackages whose sources the engine's compiled code depends on
_SOURCES = ("engine", "model")


@functools.cache
def sources_hash() -> str:
    """SHA-256 of the names and contents of the ``.py`` files of ``horolab.engine`` and
    ``horolab.model``."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for sub in _SOURCES:
        for path in sorted((root / sub).glob("*.py")):
            h.update(f"{sub}/{path.name}\0".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


@functools.cache
def install() -> None:
    """Key the engine's cached functions by :func:`sources_hash` too (once per process)."""
    try:
        from numba.core.caching import Cache
    except ImportError:  # pragma: no cover - another numba layout
        return
    original = getattr(Cache, "_index_key", None)
    if original is None:  # pragma: no cover - another numba layout
        return

    @functools.wraps(original)
    def _index_key(self, sig, codegen):
        key = original(self, sig, codegen)
        module = getattr(getattr(self, "_py_func", None), "__module__", None) or ""
        if module.startswith("horolab.engine"):
            return (*key, sources_hash())
        return key

    Cache._index_key = _index_key
