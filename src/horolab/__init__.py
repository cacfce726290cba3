"""horolab: simulate, measure and understand how mechanical clocks keep time.

The public API: build a :class:`Clock` from the model dataclasses (SI units) and
:func:`simulate` it; :func:`clock_from_config` builds one from a configuration dict
(TOML sections), :func:`load_preset` gives the built-in ones.
"""

import sys
import types

from ._version import __version__ as __version__  # re-exported

#: Public names and the modules that define them, imported on first use so that
#: ``import horolab`` (and ``horolab --help``) loads neither numpy nor numba.
_LAZY = {
    **dict.fromkeys(("apply_set", "clock_from_config", "clock_to_config", "load_preset"), "config"),
    **dict.fromkeys(
        (
            "ChronometerEscapement",
            "Clock",
            "DeadbeatEscapement",
            "Environment",
            "GasNoise",
            "GrasshopperEscapement",
            "Integration",
            "MaxwellBoltzmannNoise",
            "NoEscapement",
            "NoNoise",
            "Pendulum",
            "RecoilEscapement",
            "WhiteNoise",
        ),
        "model",
    ),
    **dict.fromkeys(("SimulationResult", "simulate"), "simulate"),
    "FitResult": "fit",
}


def __getattr__(name: str):
    if name == "fit":  # the subpackage, callable as the function (horolab.fit(...))
        import importlib

        return importlib.import_module(".fit", __name__)
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'horolab' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | {"fit"})


class _Package(types.ModuleType):
    """The package module: importing the submodule ``horolab.simulate`` binds its name
    on the package, where the public name is the function (as when it was imported
    eagerly here)."""

    def __setattr__(self, name: str, value) -> None:
        if name == "simulate" and isinstance(value, types.ModuleType):
            value = value.simulate
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


__all__ = sorted({*_LAZY, "__version__", "fit"})
