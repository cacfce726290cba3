"""Drive the kernels: initial state, kernel arguments, noise in blocks, stopping rule.

Each clock's noise is its own xoshiro256++ stream (:mod:`horolab.engine.rng`),
seeded from the numpy ``Generator`` a run is given; the lane kernel draws it in
place, the event scheme in blocks (:func:`draw_raw`). Neither result depends on how
the run is cut into blocks (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..model import Clock, GrasshopperEscapement, NoEscapement
from ..model.noise import KernelNoise
from . import kernel as K
from .rng import fill_raw
from .rules import check_codes

DEFAULT_BLOCK_STEPS = 1 << 18


@dataclass(frozen=True)
class RawRun:
    """What the kernel produced for one clock.

    ``crossings``: float64[n, 7] (time_s, E_in, E_diss, E_noise, α_max, α_min, ω), one row
    per upward zero crossing — row j > 0 holds the energies and extremes of the period
    that ends there. ``ticks``: float64[m, 2] (time_s, side). ``completed``: whether the
    requested number of crossings was reached before the time limit.
    """

    crossings: np.ndarray
    ticks: np.ndarray
    steps: int
    completed: bool
    initial_amplitude_rad: float


def start_amplitude_rad(clock: Clock) -> float:
    """The amplitude the run starts from (at rest), rad."""
    return start_amplitudes_rad([clock])[0]


def _guess_rad(clock: Clock) -> float | None:
    """The predicted steady amplitude a clock's start is found from; None for a clock
    that starts from its configured amplitude, or has no escapement or no steady state."""
    if clock.integration.start == "amplitude" or isinstance(clock.escapement, NoEscapement):
        return None
    return clock.predicted_amplitude_rad()


def searches_limit_cycle(clock: Clock) -> bool:
    """Whether the clock's start amplitude is found by the limit-cycle search."""
    return clock.integration.start == "limit-cycle" and _guess_rad(clock) is not None


def start_amplitudes_rad(clocks: list[Clock]) -> list[float]:
    """The amplitude each clock starts from (at rest), rad; the clocks that start on
    their limit cycle search for it together (:mod:`horolab.engine.limit_cycle`)."""
    guesses = [_guess_rad(clock) for clock in clocks]
    search = [
        i
        for i, (c, g) in enumerate(zip(clocks, guesses, strict=True))
        if g is not None and c.integration.start == "limit-cycle"
    ]
    found: dict[int, float | None] = {}
    if search:
        from .limit_cycle import limit_cycle_amplitudes

        cycle = limit_cycle_amplitudes([clocks[i] for i in search], [guesses[i] for i in search])
        found = dict(zip(search, cycle, strict=True))
    out = []
    for i, clock in enumerate(clocks):
        integ = clock.integration
        if integ.start == "amplitude" or isinstance(clock.escapement, NoEscapement):
            out.append(float(integ.initial_amplitude_rad))
            continue
        a = guesses[i]
        if i in found:
            a = found[i] or a
        if a is None:
            # no steady state: start just above the threshold, so the escapement gets to act
            a = min(1.1 * clock.escapement.threshold_amplitude_rad(), 3.0)
            a = max(a, float(integ.initial_amplitude_rad)) if a == 0.0 else a
        out.append(float(a))
    return out


def initial_state(clock: Clock, amplitude_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Kernel state at rest at +A: relay armed to push back towards the centre."""
    st = np.zeros(K.ST_SIZE)
    ist = np.zeros(K.IST_SIZE, dtype=np.int64)
    st[K.ALPHA] = amplitude_rad
    st[K.OMEGA] = 0.0
    esc = clock.escapement
    if isinstance(esc, GrasshopperEscapement):
        st[K.RELAY] = -1.0 if amplitude_rad >= esc.alpha_r_rad else 1.0
    else:
        st[K.RELAY] = 1.0
    st[K.SIN] = math.sin(amplitude_rad)
    st[K.A_MAX] = -np.inf
    st[K.A_MIN] = np.inf
    return st, ist


def draw_raw(
    stream: np.ndarray, kn: KernelNoise, n: int, out: np.ndarray | None = None
) -> np.ndarray:
    """The next n raw random numbers of a clock's stream (uint64[4], advanced), into ``out``."""
    out = np.empty(n) if out is None else out[:n]
    fill_raw(stream, kn.raw, out)
    return out


class KernelArgs(NamedTuple):
    """A clock's numbers as the kernels take them (SI units)."""

    k: float  # m g L / I, s⁻²
    c: float  # γ / I, s⁻¹
    inv_i: float  # 1 / I, kg⁻¹ m⁻²
    gamma: float  # γ, N m s
    dt: float  # Δt, s
    esc: np.ndarray  # float64[4]: the escapement's code, p0, p1, p2
    kn: KernelNoise  # the noise's code, raw kind, parameters and table


def kernel_args(clock: Clock) -> KernelArgs:
    """The kernels' arguments for ``clock``; refuses codes the rules do not implement.

    Every kernel path (lanes, RK4 with events, the limit-cycle search) takes its
    arguments from here, so an unknown escapement or noise code never reaches a kernel.
    """
    p = clock.pendulum
    inertia = p.inertia
    k = p.gravity_torque_Nm / inertia
    gamma = p.damping_Nms
    c = gamma / inertia
    dt = clock.integration.dt_s
    esc = np.array(clock.escapement.kernel_params(), dtype=np.float64)
    kn = clock.noise.kernel_noise(dt)
    check_codes(int(esc[0]), kn.code, kn.raw)
    return KernelArgs(k, c, 1.0 / inertia, gamma, dt, esc, kn)


def expected_duration_s(clock: Clock, crossings: int, amplitude_rad: float) -> float:
    """Duration a healthy clock needs for ``crossings`` upward zero crossings, s."""
    a = min(max(amplitude_rad, 1e-6), 3.0)
    return crossings * clock.pendulum.free_period_s(a)


def run_clock(
    clock: Clock,
    crossings: int,
    rng: np.random.Generator,
    block_steps: int = DEFAULT_BLOCK_STEPS,
    progress=None,
) -> RawRun:
    """Integrate ``clock`` until ``crossings`` upward zero crossings have been recorded.

    ``progress``: an object with ``update(n)`` (a tqdm bar), advanced per crossing.
    Stops with ``completed=False`` after ``max_time_factor`` × the expected duration.
    A single clock is an ensemble of one (:func:`horolab.engine.ensemble.run_ensemble`).
    """
    from .ensemble import run_ensemble

    return run_ensemble([clock], crossings, [rng], block_steps=block_steps, progress=progress)[0]
