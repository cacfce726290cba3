"""numba's BLAS probe, without running scipy.linalg: start-up time, not code, changes.

At its first compilation or cache load in a process, numba (0.59–0.68 at least) checks
that a BLAS exists by importing ``scipy.linalg.cython_blas``
(``numba.np.linalg.ensure_blas``). That runs the whole of ``scipy.linalg`` and what it
imports, numpy's f2py among them: 0.3–0.5 s of every command's start-up on a 2-core
machine, for kernels that call no BLAS.

:func:`install` registers ``scipy.linalg`` and its ``cython_blas`` as lazy modules
(:class:`importlib.util.LazyLoader`, the standard library's lazy import): the probe's
import finds both without running them, and the first use of either's attributes
(numba compiling an ``np.dot``, a user's ``scipy.linalg.solve``) runs it as a plain
import would have. Nothing is changed where scipy.linalg is already imported or cannot
be found.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from types import ModuleType

#: the modules made lazy, parent first
LAZY = ("scipy.linalg", "scipy.linalg.cython_blas")


def _lazy(spec) -> ModuleType:
    """A module of ``spec`` registered in sys.modules that runs on first attribute use."""
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def install() -> None:
    """Make scipy.linalg and scipy.linalg.cython_blas lazy (once per process)."""
    if any(name in sys.modules for name in LAZY):
        return
    try:
        parent = importlib.util.find_spec(LAZY[0])
        if parent is None or parent.loader is None or not parent.submodule_search_locations:
            return
        # the child's spec from the parent's path: find_spec(child) would run the parent
        child = importlib.machinery.PathFinder.find_spec(
            LAZY[1], list(parent.submodule_search_locations)
        )
        if child is None or child.loader is None:
            return
    except (ImportError, ValueError):  # pragma: no cover - no scipy: numba's own error
        return
    linalg = _lazy(parent)
    blas = _lazy(child)
    # as the import system does for a submodule it loads (a lazy module keeps what is
    # set on it before it runs)
    linalg.cython_blas = blas
