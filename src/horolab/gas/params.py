"""Parameters of the 1-D inelastic "gear-train gas" of the paper's Appendix A.

The model is dimensionless, exactly as in the paper: lengths in units of the box
(walls at ``x = 0`` and ``x = length``), time in the paper's unnamed unit (step
``dt = 0.01``), mass ``m = 1`` for every particle, so velocities are lengths per
unit time, energies are ``m v^2 / 2`` with ``m = 1`` and the "temperature" is
``kT = m <v^2>`` (1-D equipartition, ``k`` absorbed into ``T``).

Choices where the paper is silent (each one is a field below):

* ``steps`` -- the paper gives no run length, only "approximately 3*10^4
  collisions". The default, :data:`PAPER_STEPS`, is the number of steps after
  which a run with the paper's other parameters has made about 3*10^4
  particle-particle collisions (30,150 on average, run-to-run sd 1,850, over
  100 seeds).
* ``initial_kT`` -- initial velocities are not given. The default ``0`` starts
  the gas at rest ("to introduce energy to the system, a white noise is added"),
  which also makes the heating time well defined. ``initial_kT > 0`` draws them
  from the 1-D Maxwell-Boltzmann distribution ``N(0, initial_kT / m)``.
* ``wall_restitution`` -- the walls are not described. Default ``1``: fixed,
  massive walls reflecting specularly and elastically, so that all dissipation
  is in the particle-particle collisions, as the paper's energy balance ("the
  power of the noise is equal to the power lost in collisions") implies. Any value
  in (0, 1] is allowed: ``v -> -wall_restitution * v``.
* ``kick`` -- ``"normal"`` (the paper's choice) adds ``N(0, kick_sd^2)`` to
  every velocity every step; ``"uniform"`` adds ``U(-a, a)`` with
  ``a = sqrt(3) * kick_sd``, the *same variance* and so the same injected power
  (the paper reports the same distribution for both).

* the contact rule on the time grid -- only approaching pairs collide, crossings
  within a step are caught, and positions are corrected to where the collision
  would have left them, so particles never overlap, reorder or leave the box
  (at the paper's parameters a step moves a pair by about d); see
  :mod:`horolab.gas.kernel`.

Initial positions are "random with uniform distribution in (0, 1)" but must not
overlap and must keep every centre at least ``d/2`` from the walls: they are
drawn uniformly from the allowed configurations (the hard-rod construction: ``N``
sorted uniform points in the free length ``L - N d``, the ``i``-th shifted by
``d/2 + i d``), which is what rejection sampling of uniform positions would give.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

from ..errors import HorolabError
from ..validate import choice, in_range, integer, non_negative, positive, size_within

#: Default number of steps: about 3*10^4 particle-particle collisions with the
#: paper's parameters (N = 10, d = 0.01, eps = 0.999, dt = 0.01, kick sd 0.01).
PAPER_STEPS = 72_000

#: Most steps of one gas run: about 3 minutes at the rate of BENCHMARKS.md (6·10⁶
#: steps/s for the paper's gas), and ≈ 3·10⁷ wall hits (0.5 GB) kept.
MAX_STEPS = 10**9
#: Most particles (the kernel's work grows with N per step).
MAX_PARTICLES = 100_000
#: Most escapement-wall hits a run may be asked to wait for (``min_wall_hits``): at
#: about one hit per 30 steps, 3·10⁸ steps.
MAX_WALL_HITS = 10_000_000

#: The most a step may move a particle at the typical speed, as a fraction of the free
#: length between the walls (the paper's gas moves 0.008 of it). The contact rule
#: resolves several collisions of a particle within one step, but not a particle that
#: would cross the whole box.
MAX_STEP_BOX_FRACTION = 1.0

#: Kick distributions the model knows.
KICKS = ("normal", "uniform")


@dataclass(frozen=True)
class GasParams:
    """Parameters of the Appendix A gas; defaults are the paper's values.

    Parameters
    ----------
    n_particles : int
        Number of particles ``N`` (paper: 10). At least 1.
    diameter : float
        Particle diameter ``d`` (paper: 0.01); two particles collide when their
        centres are closer than ``d``, a particle hits a wall when its centre is
        closer than ``d/2`` to it. ``n_particles * diameter < length``.
    length : float
        Distance between the walls (paper: 1). The right wall, at ``x = length``,
        is the escapement.
    restitution : float
        Particle-particle restitution coefficient ``eps`` in (0, 1] (paper: 0.999).
    wall_restitution : float
        Restitution of the walls in (0, 1] (not in the paper; default 1, elastic).
    dt : float
        Fixed time step (paper: 0.01), > 0.
    kick_sd : float
        Standard deviation of the velocity kick added to every particle every
        step (paper: 0.01), >= 0; 0 switches the driving off (free cooling).
    kick : str
        ``"normal"`` (paper) or ``"uniform"`` (same variance).
    steps : int
        Number of time steps (not in the paper; see :data:`PAPER_STEPS`), >= 1.
    initial_kT : float
        Temperature of the initial velocities, >= 0 (not in the paper; 0 = at rest).
    """

    n_particles: int = 10
    diameter: float = 0.01
    length: float = 1.0
    restitution: float = 0.999
    wall_restitution: float = 1.0
    dt: float = 0.01
    kick_sd: float = 0.01
    kick: str = "normal"
    steps: int = PAPER_STEPS
    initial_kT: float = 0.0

    def __post_init__(self) -> None:
        integer("n_particles", self.n_particles, 1, whole_floats=False)
        integer("steps", self.steps, 1, whole_floats=False)
        if self.n_particles > MAX_PARTICLES:
            raise HorolabError(f"n_particles = {self.n_particles}: must be <= {MAX_PARTICLES}")
        size_within(
            f"steps = {self.steps}",
            self.steps,
            MAX_STEPS,
            "gas steps",
            "the limit is about 3 minutes at the measured 6e6 steps/s",
        )
        for name in ("diameter", "length", "dt"):
            positive(name, getattr(self, name))
        for name in ("restitution", "wall_restitution"):
            in_range(name, getattr(self, name), 0.0, 1.0, lo_open=True)
        for name in ("kick_sd", "initial_kT"):
            non_negative(name, getattr(self, name))
        choice("kick", self.kick, KICKS)
        if not self.n_particles * self.diameter < self.length:
            raise HorolabError(
                f"{self.n_particles} particles of diameter {self.diameter} do not fit "
                f"between walls {self.length} apart: need n_particles * diameter < length"
            )
        self._check_step_stays_in_box()

    def _check_step_stays_in_box(self) -> None:
        """A step must not carry a particle at the gas's typical speed across the box
        (:data:`MAX_STEP_BOX_FRACTION` of the free length): the contact rule sorts out
        the collisions within a step, but such a step is no longer a time step of the
        gas (``dt = 1e300`` would otherwise run, and give nonsense)."""
        kt = max(predicted_temperature(self), self.initial_kT)
        if not 0 < kt < math.inf:
            return
        move = self.dt * math.sqrt(kt)
        box = MAX_STEP_BOX_FRACTION * self.free_length
        if not move <= box:
            raise HorolabError(
                f"dt = {self.dt!r}: a step moves a particle at the typical speed "
                f"sqrt(kT) = {math.sqrt(kt):.3g} by {move:.3g}, across the whole free "
                f"length {box:.3g} between the walls; use dt <= "
                f"{_dt_limit(self):.3g} (or a slower gas)"
            )

    @property
    def free_length(self) -> float:
        """``L - N d``: the length left to the centres once the rods are removed."""
        return self.length - self.n_particles * self.diameter

    def replace(self, **changes: Any) -> GasParams:
        """A copy with ``changes`` applied (and validated)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All fields, for JSON sidecars."""
        return asdict(self)


def loss_coefficient(params: GasParams) -> float:
    """``b`` in the mean-field loss per particle ``b kT^(3/2)`` (``m = 1``).

    Collisions between neighbours happen, for hard rods mapped onto point
    particles in the free length ``L' = L - N d`` (reflecting walls), at the total
    rate ``N (N - 1) / 2 * <|u|> / L'`` (``u`` the relative velocity) and each loses
    ``(1 - eps^2) u^2 / 4``; with Gaussian velocities of variance ``kT`` the
    rate-weighted ``<u^2>`` is ``4 kT`` and ``<|u|> = 2 sqrt(kT / pi)``. Each wall is
    hit at the rate ``N <|v|> / (2 L')``, losing ``(1 - e_w^2) v^2 / 2`` a hit. So::

        b = [(N - 1)(1 - eps^2) / sqrt(pi) + sqrt(2 / pi) (1 - e_w^2)] / L'
    """
    p = params
    pair = (p.n_particles - 1) * (1.0 - p.restitution**2) / math.sqrt(math.pi)
    wall = math.sqrt(2.0 / math.pi) * (1.0 - p.wall_restitution**2)
    return (pair + wall) / p.free_length


def has_steady_state(params: GasParams) -> bool:
    """Whether kicks and dissipation are both present, so a steady temperature exists."""
    return params.kick_sd > 0 and loss_coefficient(params) > 0


def predicted_temperature(params: GasParams) -> float:
    """Steady temperature ``kT`` predicted by the kinetic energy balance.

    Power in (velocity kicks, per particle): ``kick_sd^2 / (2 dt)`` (``m = 1``).
    Power out: ``b kT^(3/2)`` per particle (:func:`loss_coefficient`). Equating::

        kT^(3/2) = kick_sd^2 / (2 dt b),  with elastic walls
        kT^(3/2) = sqrt(pi) L' kick_sd^2 / (2 dt (N - 1) (1 - eps^2))

    i.e. ``kT ~ (kick_sd^2 / (1 - eps^2))^(2/3)``: *not* linear in ``kick_sd^2 /
    (1 - eps)``, because the collision rate itself grows as ``sqrt(kT)``. This
    assumes molecular chaos (uncorrelated Gaussian velocities, uniform positions);
    it returns ``inf`` when nothing dissipates (``eps = 1`` or ``N = 1``, with
    elastic walls) and ``0`` without kicks.
    """
    p = params
    if p.kick_sd == 0:
        return 0.0
    b = loss_coefficient(p)
    if b == 0:
        return math.inf
    return (p.kick_sd**2 / (2 * p.dt * b)) ** (2 / 3)


def predicted_heating_time(params: GasParams, band: float = 0.1) -> float:
    """Mean-field time for the kinetic energy to come within ``band`` of its steady value.

    Per particle ``dE/dt = P - c E^(3/2)`` with ``P = kick_sd^2 / (2 dt)`` and
    ``c`` fixed by the steady state of :func:`predicted_temperature`
    (``E_ss = kT/2``). In ``e = E / E_ss`` and ``s = t P / E_ss`` this reads
    ``de/ds = 1 - e^(3/2)``; the time from ``e0 = initial_kT / kT`` to
    ``1 - band`` (from below) or ``1 + band`` (from above) is returned, in the
    model's time unit (0 when the start is already inside the band; ``nan``
    when no steady state exists).
    """
    from scipy.integrate import quad

    kt = predicted_temperature(params)
    if not (0 < kt < math.inf):
        return math.nan
    power = params.kick_sd**2 / (2 * params.dt)
    e0 = params.initial_kT / kt
    if 1 - band <= e0 <= 1 + band:
        return 0.0
    target = 1 - band if e0 < 1 else 1 + band
    integral, _ = quad(lambda e: 1.0 / (1.0 - e**1.5), e0, target)
    return (kt / 2) / power * abs(integral)


def _dt_limit(params: GasParams) -> float:
    """The largest step the contact check allows for ``params``' other values.

    With kicks, kT ∝ dt^(-2/3), so the move dt·√kT grows as dt^(2/3): the bound is
    solved in closed form from the current step (and a fixed ``initial_kT``, linear).
    """
    box = MAX_STEP_BOX_FRACTION * params.free_length
    kt = predicted_temperature(params)
    limits = []
    if 0 < kt < math.inf:
        move = params.dt * math.sqrt(kt)
        limits.append(params.dt * (box / move) ** 1.5)
    if params.initial_kT > 0:
        limits.append(box / math.sqrt(params.initial_kT))
    return min(limits)
