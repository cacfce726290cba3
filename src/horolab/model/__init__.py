"""The clock model: parameter dataclasses in SI units, validated on construction."""

from .clock import Clock, Environment, Integration
from .escapements import (
    ChronometerEscapement,
    DeadbeatEscapement,
    Escapement,
    GrasshopperEscapement,
    NoEscapement,
    RecoilEscapement,
)
from .noise import GasNoise, MaxwellBoltzmannNoise, Noise, NoNoise, WhiteNoise
from .pendulum import Pendulum, agm

__all__ = [
    "ChronometerEscapement",
    "Clock",
    "DeadbeatEscapement",
    "Environment",
    "Escapement",
    "GasNoise",
    "GrasshopperEscapement",
    "Integration",
    "MaxwellBoltzmannNoise",
    "NoEscapement",
    "NoNoise",
    "Noise",
    "Pendulum",
    "RecoilEscapement",
    "WhiteNoise",
    "agm",
]
