"""horolab: simulate, measure and understand how mechanical clocks keep time.

The public API: build a :class:`Clock` from the model dataclasses (SI units) and
:func:`simulate` it; :func:`clock_from_config` builds one from a configuration dict
(TOML sections), :func:`load_preset` gives the built-in ones.
"""

__version__ = "0.4.0"

from .config import apply_set, clock_from_config, clock_to_config, load_preset  # noqa: E402
from .model import (  # noqa: E402
    ChronometerEscapement,
    Clock,
    Environment,
    GasNoise,
    GrasshopperEscapement,
    Integration,
    MaxwellBoltzmannNoise,
    NoEscapement,
    NoNoise,
    Pendulum,
    WhiteNoise,
)
from .simulate import SimulationResult, simulate  # noqa: E402

__all__ = [
    "ChronometerEscapement",
    "Clock",
    "Environment",
    "GasNoise",
    "GrasshopperEscapement",
    "Integration",
    "MaxwellBoltzmannNoise",
    "NoEscapement",
    "NoNoise",
    "Pendulum",
    "SimulationResult",
    "WhiteNoise",
    "__version__",
    "apply_set",
    "clock_from_config",
    "clock_to_config",
    "load_preset",
    "simulate",
]
