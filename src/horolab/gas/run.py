"""Run the Appendix A gas: initial state, kicks, the kernel in blocks, a summary.

The random stream is fixed by the seed alone: ``numpy.random.default_rng(seed)``
draws, in this order, the initial positions (``N`` uniforms), the initial
velocities (``N`` normals, only when ``initial_kT > 0``) and then the kicks,
step after step, ``N`` per step. Kicks are generated in blocks with numpy and
handed to the kernel; numpy's generators give the same numbers whatever the
block sizes, so results do not depend on ``chunk_steps`` (a test checks it).

Equilibrium. The gas starts cold (by default) and heats up until the kick power
balances the collision losses. The steady mean kinetic energy per particle
``E_ss`` is estimated from the second half of the run; the *equilibrium step* is
the first step at which the running mean of the kinetic energy over the previous
``equilibrium_window`` steps comes within ``equilibrium_band`` (relative) of
``E_ss``. It is a first entry, not "enters and stays": ten particles make a
small system whose kinetic energy keeps fluctuating by about 35 % (relative
standard deviation) with a correlation time of thousands of steps, so any band
narrow enough to be useful is left again sooner or later. Over seeds the
equilibrium time of a paper run scatters by ~70 % about a mean of ~100 (time
units), close to the mean-field heating time (:func:`predicted_heating_time`).
Everything "after equilibrium" (temperature, wall-hit samples) uses the steps
after that one.

Without kicks, or without any dissipation, there is no steady state: then no
equilibrium is looked for (``equilibrium_reached`` is False, the equilibrium step
is 0), "after equilibrium" means the whole run, and the temperature is the mean
over the whole run.

Temperature. ``kT = m <v^2>`` (1-D equipartition, ``m = 1``), i.e. twice the mean
kinetic energy per particle, averaged over particles and over the steps after
equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import HorolabError
from ..progress import progress_bar
from ..results import Result
from ..seeds import check_seed, fresh_seed
from . import kernel as K
from .params import (
    MAX_WALL_HITS,
    GasParams,
    has_steady_state,
    predicted_heating_time,
    predicted_temperature,
)

#: Default number of steps per kernel call (results do not depend on it).
CHUNK_STEPS = 1 << 15


def max_sweeps_for(params: GasParams) -> int:
    """Contact-resolution sweeps allowed per step: ample for ``N`` particles."""
    return 4 * params.n_particles + 16


def seed_from(seed: int | None) -> int:
    """Validate a seed, or draw a fresh 63-bit one (recorded in the result) for ``None``."""
    given = check_seed("seed", seed)
    return fresh_seed() if given is None else given


def initial_state(params: GasParams, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Initial positions and velocities (ordered left to right).

    Positions are uniform over the non-overlapping configurations with every
    centre at least ``d/2`` from the walls: ``N`` sorted uniform points ``y_i``
    in ``(0, L - N d)`` give ``x_i = y_i + d/2 + i d``. Velocities are 0, or
    ``N(0, initial_kT)`` (``m = 1``) when ``initial_kT > 0``.
    """
    n = params.n_particles
    y = np.sort(rng.uniform(0.0, params.free_length, n))
    x = y + 0.5 * params.diameter + params.diameter * np.arange(n)
    if params.initial_kT > 0:
        v = rng.standard_normal(n) * math.sqrt(params.initial_kT)
    else:
        v = np.zeros(n)
    return x, v


def kick_block(params: GasParams, rng: np.random.Generator, n_steps: int) -> np.ndarray:
    """The velocity kicks of the next ``n_steps`` steps, shape ``(n_steps, N)``.

    ``"normal"``: ``kick_sd * N(0, 1)``; ``"uniform"``: ``U(-a, a)`` with
    ``a = sqrt(3) kick_sd`` (same variance). No draws at all when ``kick_sd = 0``.
    """
    shape = (n_steps, params.n_particles)
    if params.kick_sd == 0:
        return np.zeros(shape)
    if params.kick == "normal":
        return rng.standard_normal(shape) * params.kick_sd
    a = math.sqrt(3.0) * params.kick_sd
    return rng.uniform(-a, a, shape)


@dataclass(frozen=True)
class ContactDiagnostics(Result):
    """How the time grid met the contact rule (see :mod:`horolab.gas.kernel`).

    Attributes
    ----------
    crossed_contacts : int
        Collisions found with the pair already past each other (gap < 0): the
        literal "closer than d" rule without ordered labels would have
        swapped the pair's order.
    deep_contacts : int
        Collisions found with gap <= -d: the literal rule would have missed them.
    wall_overshoots : int
        Wall hits found with the centre already beyond the wall plane.
    pushes : int
        Overlaps removed without a collision (never expected to matter).
    unresolved_steps : int
        Steps whose contacts were not all resolved in the allowed sweeps (0 expected).
    max_sweeps_used : int
        Most resolution sweeps any step needed.
    min_pair_clearance : float
        Smallest ``gap - d`` between neighbours at the end of any step (>= 0 up to
        round-off: particles never overlap).
    min_wall_clearance : float
        Smallest distance of a particle's surface to a wall at the end of any step
        (>= 0 up to round-off: nothing leaves the box).
    """

    crossed_contacts: int
    deep_contacts: int
    wall_overshoots: int
    pushes: int
    unresolved_steps: int
    max_sweeps_used: int
    min_pair_clearance: float
    min_wall_clearance: float


@dataclass(frozen=True, eq=False)
class GasResult(Result):
    """One run of the gas. Dimensionless units (``m = 1``; see :mod:`horolab.gas.params`).

    Attributes
    ----------
    params : GasParams
        The parameters (``params.steps`` is the requested length).
    seed : int
        The seed of the run.
    steps : int
        Steps actually run (more than ``params.steps`` when more wall hits were asked for).
    collisions : int
        Particle-particle collisions.
    wall_hits, wall_hits_left : int
        Hits on the escapement wall (``x = length``) and on the other wall.
    hit_steps : ndarray of int64
        Step number (1-based; time ``step * dt``) of every wall hit, in order.
    hit_velocities : ndarray of float
        Signed velocity of the hitting particle just before the hit: > 0 at the
        escapement wall, < 0 at the wall at 0. The impulse given to the wall is
        ``(1 + wall_restitution) * m * |v|`` (``2 m |v|`` for elastic walls), pointing
        out of the box.
    energy : ndarray of float
        Mean kinetic energy per particle, averaged over blocks of ``energy_every``
        steps (block ``j`` covers steps ``j*energy_every + 1 ... (j+1)*energy_every``).
    energy_every : int
        Steps per energy block.
    snapshots : ndarray of float, shape (n, N)
        All velocities after steps ``snapshot_every, 2*snapshot_every, ...``.
    snapshot_every : int
        Steps between snapshots.
    equilibrium_reached : bool
        Whether the running energy entered the band at all (False, too, when the
        parameters admit no steady state).
    equilibrium_step : int
        First step "in equilibrium" (module docstring); ``steps`` when not
        reached, 0 when there is no steady state.
    equilibrium_band : float
        Relative half-width of the band.
    equilibrium_window : int
        Running-mean window, in steps.
    temperature : float
        ``kT = m <v^2>`` after equilibrium (``nan`` when not reached).
    temperature_error : float
        Its standard error from 20 batch means (approximate: batches are correlated).
    kick_work, collision_loss, wall_loss : float
        Total energy put in by kicks and lost in collisions and at the walls.
    initial_energy, final_energy : float
        Total kinetic energy at the start and at the end.
        ``final = initial + kick_work - collision_loss - wall_loss`` to round-off.
    diagnostics : ContactDiagnostics
        Counts of how the time grid met the contact rule.
    final_x, final_v : ndarray
        The state after the last step.
    """

    params: GasParams
    seed: int
    steps: int
    collisions: int
    wall_hits: int
    wall_hits_left: int
    hit_steps: np.ndarray = field(repr=False)
    hit_velocities: np.ndarray = field(repr=False)
    energy: np.ndarray = field(repr=False)
    energy_every: int
    snapshots: np.ndarray = field(repr=False)
    snapshot_every: int
    equilibrium_reached: bool
    equilibrium_step: int
    equilibrium_band: float
    equilibrium_window: int
    temperature: float
    temperature_error: float
    kick_work: float
    collision_loss: float
    wall_loss: float
    initial_energy: float
    final_energy: float
    diagnostics: ContactDiagnostics
    final_x: np.ndarray = field(repr=False)
    final_v: np.ndarray = field(repr=False)

    @property
    def time(self) -> float:
        """Simulated time, ``steps * dt``."""
        return self.steps * self.params.dt

    @property
    def equilibrium_time(self) -> float:
        """``equilibrium_step * dt``."""
        return self.equilibrium_step * self.params.dt

    @property
    def mean_kinetic_energy(self) -> float:
        """Mean kinetic energy per particle after equilibrium, ``kT / 2``."""
        return 0.5 * self.temperature

    def escapement_speeds(self, after_equilibrium: bool = True) -> np.ndarray:
        """Impact speeds ``|v| = v > 0`` of the hits on the escapement wall, in order."""
        mask = self.hit_velocities > 0
        if after_equilibrium:
            mask &= self.hit_steps > self.equilibrium_step
        return self.hit_velocities[mask]

    def velocity_samples(self, after_equilibrium: bool = True) -> np.ndarray:
        """All particles' velocities from the snapshots (flattened), for the bulk distribution."""
        snaps = self.snapshots
        if after_equilibrium:
            first = self.equilibrium_step // self.snapshot_every
            snaps = snaps[first:]
        return snaps.ravel()

    def to_dict(self) -> dict[str, Any]:
        """Scalars of the run (no arrays), for JSON."""
        n = self.params.n_particles
        return {
            "seed": self.seed,
            "params": self.params.to_dict(),
            "steps": self.steps,
            "time": self.time,
            "collisions": self.collisions,
            "wall_hits": self.wall_hits,
            "wall_hits_left": self.wall_hits_left,
            "wall_hits_after_equilibrium": int(self.escapement_speeds().size),
            "temperature": self.temperature,
            "temperature_error": self.temperature_error,
            "predicted_temperature": predicted_temperature(self.params),
            "mean_kinetic_energy": self.mean_kinetic_energy,
            "steady_state_expected": has_steady_state(self.params),
            "equilibrium_reached": self.equilibrium_reached,
            "equilibrium_step": self.equilibrium_step,
            "equilibrium_time": self.equilibrium_time,
            "predicted_equilibrium_time": predicted_heating_time(
                self.params, self.equilibrium_band
            ),
            "equilibrium_band": self.equilibrium_band,
            "equilibrium_window": self.equilibrium_window,
            "collisions_per_step": self.collisions / self.steps,
            "collision_loss": self.collision_loss,
            "kick_work": self.kick_work,
            "kick_power_per_particle": self.kick_work / (self.time * n),
            "wall_loss": self.wall_loss,
            "initial_energy": self.initial_energy,
            "final_energy": self.final_energy,
            "diagnostics": self.diagnostics.to_dict(),
        }


def simulate_gas(
    params: GasParams | None = None,
    seed: int | None = None,
    *,
    min_wall_hits: int | None = None,
    energy_every: int = 10,
    snapshot_every: int = 100,
    equilibrium_band: float = 0.1,
    equilibrium_window: int = 500,
    chunk_steps: int = CHUNK_STEPS,
    progress: bool | None = None,
) -> GasResult:
    """Simulate the Appendix A gas.

    Parameters
    ----------
    params : GasParams, optional
        Model parameters; the paper's by default.
    seed : int, optional
        Seed of ``numpy.random.default_rng``; a fresh one (recorded) when omitted.
    min_wall_hits : int, optional
        Keep running past ``params.steps`` until at least this many escapement-wall
        hits after equilibrium have been recorded.
    energy_every : int
        Steps per block of the recorded kinetic-energy series.
    snapshot_every : int
        Steps between the recorded velocity snapshots.
    equilibrium_band, equilibrium_window : float, int
        The equilibrium rule (module docstring): relative band, window in steps.
    chunk_steps : int
        Steps per kernel call (memory vs overhead; results do not depend on it).
    progress : bool, optional
        Show a progress bar (default: only on a terminal).

    Returns
    -------
    GasResult
    """
    params = GasParams() if params is None else params
    seed = seed_from(seed)
    for name, value in (
        ("energy_every", energy_every),
        ("snapshot_every", snapshot_every),
        ("equilibrium_window", equilibrium_window),
        ("chunk_steps", chunk_steps),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise HorolabError(f"{name} = {value!r}: must be an integer >= 1")
    if not 0 < equilibrium_band < 1:
        raise HorolabError(f"equilibrium_band = {equilibrium_band!r}: must be in (0, 1)")
    if min_wall_hits is not None and (
        isinstance(min_wall_hits, bool) or not isinstance(min_wall_hits, int) or min_wall_hits < 0
    ):
        raise HorolabError(f"min_wall_hits = {min_wall_hits!r}: must be an integer >= 0")
    if min_wall_hits is not None and min_wall_hits > MAX_WALL_HITS:
        raise HorolabError(f"min_wall_hits = {min_wall_hits!r}: must be <= {MAX_WALL_HITS}")

    rng = np.random.default_rng(seed)
    x, v = initial_state(params, rng)
    initial_energy = 0.5 * float(np.sum(v * v))
    sim = _Integrator(params, x, v, energy_every, snapshot_every, chunk_steps)
    with progress_bar(params.steps, "gas", "step", enabled=progress) as bar:
        sim.advance(rng, params.steps, bar)
        while True:
            if has_steady_state(params):
                eq = _equilibrium(sim, equilibrium_band, equilibrium_window)
            else:
                eq = (False, 0)
            if min_wall_hits is None:
                break
            hits = sim.hit_steps()
            vel = sim.hit_velocities()
            have = int(np.count_nonzero((vel > 0) & (hits > eq[1])))
            if have >= min_wall_hits:
                break
            # Extend at the observed rate of escapement hits (plus 10 %), at least 1000 steps.
            rate = max(have, 1) / max(sim.step - eq[1], 1)
            extra = max(1000, math.ceil(1.1 * (min_wall_hits - have) / rate))
            bar.total = sim.step + extra
            sim.advance(rng, extra, bar)

    reached, eq_step = eq
    energy = sim.energy()
    temperature, temperature_error = _temperature(energy, energy_every, eq_step, reached)
    if not has_steady_state(params):
        # No steady state (no kicks, or nothing dissipates): no equilibrium to detect;
        # "after equilibrium" means the whole run and kT is its mean.
        reached, eq_step = False, 0
        temperature, temperature_error = _temperature(energy, energy_every, 0, True)
    counts, sums = sim.counts, sim.sums
    diagnostics = ContactDiagnostics(
        crossed_contacts=int(counts[K.C_CROSSED]),
        deep_contacts=int(counts[K.C_DEEP]),
        wall_overshoots=int(counts[K.C_OVERSHOOT]),
        pushes=int(counts[K.C_PUSHES]),
        unresolved_steps=int(counts[K.C_UNRESOLVED]),
        max_sweeps_used=int(counts[K.C_MAX_SWEEPS]),
        min_pair_clearance=float(sums[K.S_MIN_PAIR_CLEARANCE]),
        min_wall_clearance=float(sums[K.S_MIN_WALL_CLEARANCE]),
    )
    return GasResult(
        params=params,
        seed=seed,
        steps=sim.step,
        collisions=int(counts[K.C_COLLISIONS]),
        wall_hits=int(counts[K.C_HITS_RIGHT]),
        wall_hits_left=int(counts[K.C_HITS_LEFT]),
        hit_steps=sim.hit_steps(),
        hit_velocities=sim.hit_velocities(),
        energy=energy,
        energy_every=energy_every,
        snapshots=sim.snapshots(),
        snapshot_every=snapshot_every,
        equilibrium_reached=reached,
        equilibrium_step=eq_step,
        equilibrium_band=float(equilibrium_band),
        equilibrium_window=equilibrium_window,
        temperature=temperature,
        temperature_error=temperature_error,
        kick_work=float(sums[K.S_KICK_WORK]),
        collision_loss=float(sums[K.S_COLLISION_LOSS]),
        wall_loss=float(sums[K.S_WALL_LOSS]),
        initial_energy=initial_energy,
        final_energy=0.5 * float(np.sum(sim.v * sim.v)),
        diagnostics=diagnostics,
        final_x=sim.x.copy(),
        final_v=sim.v.copy(),
    )


class _Integrator:
    """Holds the state between kernel calls and collects what the kernel emits."""

    def __init__(self, params, x, v, energy_every, snapshot_every, chunk_steps):
        self.p = params
        self.x = np.ascontiguousarray(x, dtype=np.float64)
        self.v = np.ascontiguousarray(v, dtype=np.float64)
        self.energy_every = energy_every
        self.snapshot_every = snapshot_every
        self.chunk = chunk_steps
        self.max_sweeps = max_sweeps_for(params)
        self.counts, self.sums = K.new_counters()
        self.step = 0
        self._hit_steps: list[np.ndarray] = []
        self._hit_vel: list[np.ndarray] = []
        self._blocks: list[np.ndarray] = []
        self._pending = np.empty(0)
        self._snaps: list[np.ndarray] = []

    def advance(self, rng: np.random.Generator, n_steps: int, bar) -> None:
        p = self.p
        left = n_steps
        while left > 0:
            n = min(self.chunk, left)
            kicks = kick_block(p, rng, n)
            cap = K.hit_capacity(n, self.max_sweeps)
            hit_step = np.empty(cap, dtype=np.int64)
            hit_vel = np.empty(cap)
            energy = np.empty(n)
            snaps = np.empty((n // self.snapshot_every + 1, p.n_particles))
            done_total = 0
            while done_total < n:
                done, n_hits, n_snaps = K.gas_steps(
                    self.x,
                    self.v,
                    kicks[done_total:],
                    p.diameter,
                    p.length,
                    p.restitution,
                    p.wall_restitution,
                    p.dt,
                    self.max_sweeps,
                    self.step,
                    self.snapshot_every,
                    hit_step,
                    hit_vel,
                    energy[done_total:],
                    snaps,
                    self.counts,
                    self.sums,
                )
                self._hit_steps.append(hit_step[:n_hits].copy())
                self._hit_vel.append(hit_vel[:n_hits].copy())
                self._snaps.append(snaps[:n_snaps].copy())
                self._add_energy(energy[done_total : done_total + done])
                self.step += done
                done_total += done
            left -= n
            bar.update(n)

    def _add_energy(self, e: np.ndarray) -> None:
        e = np.concatenate([self._pending, e]) if self._pending.size else e
        k = self.energy_every
        full = (e.size // k) * k
        if full:
            self._blocks.append(e[:full].reshape(-1, k).mean(axis=1))
        self._pending = e[full:].copy()

    def hit_steps(self) -> np.ndarray:
        return np.concatenate(self._hit_steps) if self._hit_steps else np.empty(0, np.int64)

    def hit_velocities(self) -> np.ndarray:
        return np.concatenate(self._hit_vel) if self._hit_vel else np.empty(0)

    def energy(self) -> np.ndarray:
        return np.concatenate(self._blocks) if self._blocks else np.empty(0)

    def snapshots(self) -> np.ndarray:
        if not self._snaps:
            return np.empty((0, self.p.n_particles))
        return np.concatenate(self._snaps, axis=0)


def _equilibrium(sim: _Integrator, band: float, window: int) -> tuple[bool, int]:
    """(reached, first equilibrium step) by the first-entry rule of the module docstring."""
    e = sim.energy()
    k = sim.energy_every
    if e.size < 2:
        return False, sim.step
    e_ss = float(np.mean(e[e.size // 2 :]))
    w = max(1, window // k)
    if e.size < w or not e_ss > 0:
        return False, sim.step
    c = np.concatenate([[0.0], np.cumsum(e)])
    running = (c[w:] - c[:-w]) / w  # running[j] = mean of blocks j .. j+w-1
    inside = np.abs(running - e_ss) <= band * e_ss
    if not inside.any():
        return False, sim.step
    j = int(np.argmax(inside)) + w - 1  # last block of the first window inside the band
    return True, (j + 1) * k


def _temperature(energy: np.ndarray, k: int, eq_step: int, reached: bool) -> tuple[float, float]:
    first = -(-eq_step // k)
    tail = energy[first:]
    if not reached or tail.size == 0:
        return math.nan, math.nan
    kt = 2.0 * float(np.mean(tail))
    n_batches = 20
    if tail.size < 2 * n_batches:
        return kt, math.nan
    m = tail.size // n_batches
    means = tail[: m * n_batches].reshape(n_batches, m).mean(axis=1)
    return kt, 2.0 * float(np.std(means, ddof=1)) / math.sqrt(n_batches)


def wall_hit_samples(
    params: GasParams | None = None, seed: int | None = None, min_samples: int | None = None
) -> np.ndarray:
    """Impact speeds at the escapement wall after equilibrium, for the clock's gas noise.

    Parameters
    ----------
    params : GasParams, optional
        Gas parameters (the paper's by default).
    seed : int, optional
        Seed of the run.
    min_samples : int, optional
        Run past ``params.steps`` until at least this many samples exist.

    Returns
    -------
    ndarray of float
        Speeds ``u = v > 0`` (the velocity component towards the escapement wall,
        just before impact; positive by construction), in the order of the hits.
        Each hit gives the wall the impulse ``J = (1 + wall_restitution) * m * u``
        (``2 m u`` for the default elastic wall, ``m = 1``) directed out of the box;
        the force on the wall is ``sum_k J_k delta(t - t_k)``. Which way that pushes
        the clock is the caller's convention. Successive samples are correlated
        (the same particle velocities come back; see :func:`horolab.gas.fit.integrated_time`).
    """
    result = simulate_gas(params, seed, min_wall_hits=min_samples)
    return result.escapement_speeds()
