"""The engine: numba kernels, the driver that feeds them noise, and a naive reference."""

from ._blas_probe import install as _install_lazy_blas
from ._cache_key import install as _install_cache_key
from ._cache_load import install as _install_cache_load
from ._inline_cache import install as _install_inline_cache

_install_inline_cache()  # before any kernel compiles (see the module)
_install_lazy_blas()  # before numba's first compilation or cache load (see the module)
_install_cache_load()  # before numba's first cache load (see the module)
_install_cache_key()  # before numba's first cache look-up (see the module)

from .driver import RawRun, initial_state, run_clock  # noqa: E402

__all__ = ["RawRun", "initial_state", "run_clock"]
