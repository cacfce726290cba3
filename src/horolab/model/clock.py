"""A whole clock: pendulum, escapement, noise, how to integrate it, and its environment."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

from ..errors import HorolabError
from ._validate import choice, in_range, integer, positive
from .escapements import Escapement, GrasshopperEscapement
from .noise import Noise, NoNoise
from .pendulum import Pendulum

START_RULES = ("limit-cycle", "steady", "amplitude")
SCHEMES = ("verlet", "rk4-events")


@dataclass(frozen=True)
class Integration:
    """How the equation of motion is integrated.

    Parameters
    ----------
    dt_s : fixed step Δt, s (the paper: 20 µs).
    transient_periods : periods discarded at the start before recording.
    start : ``"limit-cycle"`` (default) starts at rest on the noiseless limit cycle,
        found by a secant search on the one-period return map (a few one-period runs);
        ``"steady"`` at the amplitude of the noiseless energy balance (exact to O(1/Q),
        then relaxing over ~Q/π periods); ``"amplitude"`` at ``initial_amplitude_rad``.
        Without a steady state (region 1) the first two start just above the threshold.
    initial_amplitude_rad : starting amplitude for ``start = "amplitude"``, and for a
        clock without steady state (no escapement), rad.
    scheme : ``"verlet"`` (default, the paper's fixed-step scheme): velocity Verlet
        (kick–drift–kick), damping trapezoidal, noise held over the step; second order
        for smooth forces, escapement switches resolved to the step.
        ``"rk4-events"``: the Δt-invariant integrator — RK4 with the escapement's
        switching instants located inside the step; order 4; meant for steps of
        milliseconds with the noise given as an intensity.
    max_time_factor : give up (the clock has stopped) after this many times the
        expected duration of the run (at most 100).
    """

    dt_s: float = 20e-6
    transient_periods: int = 20
    start: str = "limit-cycle"
    initial_amplitude_rad: float = 0.2
    scheme: str = "verlet"
    max_time_factor: float = 3.0

    def __post_init__(self) -> None:
        positive("integration.dt_s", self.dt_s)
        if self.dt_s > 0.1:
            raise HorolabError(f"integration.dt_s = {self.dt_s!r} s is too large (must be ≤ 0.1 s)")
        integer("integration.transient_periods", self.transient_periods, 0, whole_floats=False)
        choice("integration.start", self.start, START_RULES)
        positive("integration.initial_amplitude_rad", self.initial_amplitude_rad)
        if self.initial_amplitude_rad >= math.pi:
            raise HorolabError(
                f"integration.initial_amplitude_rad = {self.initial_amplitude_rad!r} must be < π"
            )
        choice("integration.scheme", self.scheme, SCHEMES)
        # a clock that stops runs on to this many times its expected length: bounded,
        # so that the run-size check before a run also bounds a stopped clock's run
        in_range("integration.max_time_factor", self.max_time_factor, 0.0, 100.0, lo_open=True)


@dataclass(frozen=True)
class Environment:
    """Where the clock runs.

    Attributes
    ----------
    temperature_K : float
        Temperature of the environment that takes the heat, K (the entropy's T).
    """

    temperature_K: float = 300.0

    def __post_init__(self) -> None:
        positive("environment.temperature_K", self.temperature_K)


@dataclass(frozen=True)
class Clock:
    """A complete clock model (Eq. 1 of the paper).

    Attributes
    ----------
    pendulum : Pendulum
    escapement : Escapement
        A :class:`GrasshopperEscapement`, :class:`ChronometerEscapement` or
        :class:`NoEscapement`.
    noise : Noise
        :class:`NoNoise`, :class:`WhiteNoise`, :class:`MaxwellBoltzmannNoise` or
        :class:`GasNoise`.
    integration : Integration
    environment : Environment
    """

    pendulum: Pendulum = field(default_factory=Pendulum)
    escapement: Escapement = field(default_factory=GrasshopperEscapement)
    noise: Noise = field(default_factory=NoNoise)
    integration: Integration = field(default_factory=Integration)
    environment: Environment = field(default_factory=Environment)

    def __post_init__(self) -> None:
        integ = self.integration
        threshold = self.escapement.threshold_amplitude_rad()
        if (
            integ.start == "amplitude"
            and threshold > 0
            and integ.initial_amplitude_rad <= threshold
        ):
            raise HorolabError(
                f"integration.initial_amplitude_rad = {integ.initial_amplitude_rad!r} must exceed "
                f"the escapement's threshold ({threshold!r} rad) for the escapement to act; "
                f'use start = "steady" or a larger amplitude'
            )

    def predicted_amplitude_rad(self) -> float | None:
        """Noiseless steady amplitude from the energy balance W_esc(A) = D(A), or None.

        Uses the exact large-amplitude dissipation of the undamped orbit; for small A it
        reduces to A² = 4 Q α_r M_F0 / (π I ω0²) for the grasshopper.
        """
        return steady_amplitude_rad(self.pendulum, self.escapement)


@lru_cache(maxsize=1024)
def steady_amplitude_rad(pendulum: Pendulum, escapement: Escapement) -> float | None:
    """Amplitude where escapement work per cycle equals damping loss, or None if none.

    Cached: the models are frozen, and a run asks for it at its start and in its summary.
    An escapement whose work per period is the same at every amplitude above its
    threshold (the grasshopper's relay, the chronometer) has its amplitude from the
    pendulum's dissipation alone (:meth:`Pendulum.amplitude_dissipating_rad`) where that
    lies above the threshold and below π/2; any other case goes to scipy's ``brentq``.
    """
    lo = max(escapement.threshold_amplitude_rad(), 1e-9) * (1 + 1e-9)
    hi = math.pi * (1 - 1e-9)
    work = escapement.work_above_threshold_J()
    if work is not None:
        a = pendulum.amplitude_dissipating_rad(work)
        if a is not None and a > lo:
            return a
    from scipy.optimize import brentq

    def balance(a: float) -> float:
        return escapement.energy_per_cycle_J(a) - pendulum.dissipation_per_cycle_J(a)

    if lo >= hi or balance(lo) <= 0:
        return None
    if balance(hi) > 0:
        return None  # the pendulum would go over the top
    return float(brentq(balance, lo, hi, xtol=1e-14, rtol=1e-13))
