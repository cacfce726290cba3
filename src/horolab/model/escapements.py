"""Escapements: the torque M_E(α, α') that drives the pendulum (Eq. 2 of the paper).

Each escapement is a frozen dataclass with a ``kind`` (its name in configs), the
numbers the kernel needs (:meth:`kernel_params`) and its noiseless energy budget
(:meth:`energy_per_cycle_J`), which gives the predicted steady amplitude.

Kernel codes, named below and shared with the engine, whose rules module
(:mod:`horolab.engine.rules`) holds the torque and tick rule of each:

=====  ===================  ===========================================================
code   name                 torque
=====  ===================  ===========================================================
0      ``NONE``             none
1      ``RELAY``            grasshopper, driving relay: M = M_F0·s with s flipping to
                            −1 when α reaches +α_r and to +1 when α reaches −α_r
                            (docs/model.md, C1, C2)
2      ``MEMORYLESS``       grasshopper, driving formula taken memoryless:
                            −M_F0·sgn(α − α_r·sgn α')
3      ``PAPER``            grasshopper, the paper's literal Eq. 2: +M_F0·sgn(α − α_r·sgn α')
4      ``CHRONOMETER``      chronometer: M·sgn(α') while |α| < δ (on one or both swings)
5      ``DEADBEAT``         Graham deadbeat: M·sgn(α') while |α| < λ/2, −μ·M·sgn(α')
                            on the dead faces beyond
6      ``RECOIL``           anchor (recoil): M·sgn(α') while |α| < λ/2, −M·sgn(α) beyond
=====  ===================  ===========================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from ..errors import HorolabError
from ._validate import choice, in_range, non_negative, positive
from .pendulum import Pendulum

#: The escapement codes of the kernels (module docstring).
NONE, RELAY, MEMORYLESS, PAPER, CHRONOMETER = 0, 1, 2, 3, 4
DEADBEAT = 5
RECOIL = 6

GRASSHOPPER_FORMS = ("driving", "driving-memoryless", "paper")
CHRONOMETER_SWINGS = ("one", "both")


@dataclass(frozen=True)
class Escapement:
    """Base class: an escapement supplies torque to the pendulum."""

    kind: ClassVar[str] = ""

    def kernel_params(self) -> tuple[int, float, float, float]:
        """(code, p0, p1, p2) for the kernel."""
        raise NotImplementedError

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        """Work done on a noiseless pendulum of amplitude A in one period, J.

        Parameters
        ----------
        amplitude_rad : float
            A, rad.
        """
        raise NotImplementedError

    def threshold_amplitude_rad(self) -> float:
        """The amplitude below which the escapement does not advance (the clock stops counting)."""
        return 0.0

    def work_above_threshold_J(self) -> float | None:
        """The work per period where it is the same at every amplitude above the
        threshold, J; None where it depends on the amplitude."""
        return None

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        """The escapement's first-order change of the period at amplitude A (Airy), s.

        For a torque M_E acting on the harmonic orbit α = A cos θ, Airy's theorem gives
        δT = (1 / (I A ω0³)) ∮ M_E(θ) cos θ dθ: a torque in phase with the velocity
        (sin θ) leaves the period alone, one in phase with the displacement acts as a
        change of stiffness. Exact to first order in M_E and to O(A²) in the orbit.

        Parameters
        ----------
        pendulum : Pendulum
            The pendulum the escapement drives (its inertia and ω0).
        amplitude_rad : float
            The amplitude A, rad.

        Returns
        -------
        float
            δT, s (negative: the clock gains).
        """
        raise NotImplementedError

    def ticks_per_period(self) -> int:
        """Number of escapement events (audible ticks) per period in steady operation."""
        return 0


@dataclass(frozen=True)
class NoEscapement(Escapement):
    """No escapement: the free, damped pendulum."""

    kind: ClassVar[str] = "none"

    def kernel_params(self) -> tuple[int, float, float, float]:
        return (NONE, 0.0, 0.0, 0.0)

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        return 0.0

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        return 0.0


@dataclass(frozen=True)
class GrasshopperEscapement(Escapement):
    """Harrison's grasshopper escapement, Eq. 2 with the driving sign (docs/model.md, C1).

    Parameters
    ----------
    torque_Nm : M_F0, the magnitude of the escapement torque, N m.
    alpha_r_rad : α_r, the angle at which the torque switches sign, rad.
    form : ``"driving"`` (default): a relay that switches to −M_F0 when α reaches +α_r
        and to +M_F0 when α reaches −α_r. For amplitudes above α_r it equals
        −M_F0·sgn(α − α_r·sgn α') and supplies +4·M_F0·α_r per period; below α_r it
        never switches and the clock stops counting (docs/model.md, C2).
        ``"driving-memoryless"``: −M_F0·sgn(α − α_r·sgn α') evaluated literally at every
        instant (below α_r it turns into a pump along the velocity).
        ``"paper"``: the paper's literal +M_F0·sgn(α − α_r·sgn α'), which *removes*
        4·M_F0·α_r per period.
    """

    kind: ClassVar[str] = "grasshopper"
    torque_Nm: float = 0.005
    alpha_r_rad: float = 0.3
    form: str = "driving"

    def __post_init__(self) -> None:
        non_negative("escapement.torque_Nm", self.torque_Nm)
        positive("escapement.alpha_r_rad", self.alpha_r_rad)
        if self.alpha_r_rad >= math.pi:
            raise HorolabError(f"escapement.alpha_r_rad = {self.alpha_r_rad!r} must be < π")
        choice("escapement.form", self.form, GRASSHOPPER_FORMS)

    def kernel_params(self) -> tuple[int, float, float, float]:
        code = {"driving": RELAY, "driving-memoryless": MEMORYLESS, "paper": PAPER}[self.form]
        return (code, float(self.torque_Nm), float(self.alpha_r_rad), 0.0)

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        a, ar, m = amplitude_rad, self.alpha_r_rad, self.torque_Nm
        if self.form == "paper":
            # the literal sign brakes: −M_F0 over the whole swing beyond ±α_r pairs
            return -4.0 * m * min(a, ar)
        if a > ar:
            return 4.0 * m * ar
        # below threshold: the relay never switches (no work per cycle on average);
        # the memoryless formula pushes along the velocity all the time
        return 4.0 * m * a if self.form == "driving-memoryless" else 0.0

    def threshold_amplitude_rad(self) -> float:
        return float(self.alpha_r_rad)

    def work_above_threshold_J(self) -> float | None:
        return self.energy_per_cycle_J(math.inf) if self.form == "driving" else None

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        # Above α_r the torque is −M_F0 on θ ∈ (−β, π − β) and +M_F0 on (π − β, 2π − β),
        # cos β = α_r/A: ∮ M cos θ dθ = −4 M_F0 sin β (the relay stiffens the pendulum,
        # the clock gains). The paper's sign is the opposite. Below α_r the torque
        # changes sign only with the velocity or not at all: no first-order shift.
        a, ar = float(amplitude_rad), float(self.alpha_r_rad)
        if a <= ar:
            return 0.0
        sin_beta = math.sqrt(1.0 - (ar / a) ** 2)
        sign = 1.0 if self.form == "paper" else -1.0
        w0 = pendulum.omega0
        return sign * 4.0 * self.torque_Nm * sin_beta / (pendulum.inertia * a * w0**3)

    def ticks_per_period(self) -> int:
        return 2


@dataclass(frozen=True)
class ChronometerEscapement(Escapement):
    """A detent-chronometer-like escapement: a short impulse around α = 0 (docs/model.md, C4).

    Parameters
    ----------
    torque_Nm : torque of the impulse, along the motion, N m.
    half_width_rad : the impulse acts while ``|α| < half_width_rad``, rad.
    swings : ``"one"`` (default, a real detent chronometer: impulse only while α' > 0)
        or ``"both"``.
    """

    kind: ClassVar[str] = "chronometer"
    torque_Nm: float = 0.005
    half_width_rad: float = 0.05
    swings: str = "one"

    def __post_init__(self) -> None:
        non_negative("escapement.torque_Nm", self.torque_Nm)
        in_range(
            "escapement.half_width_rad",
            self.half_width_rad,
            0.0,
            math.pi,
            lo_open=True,
            hi_open=True,
        )
        choice("escapement.swings", self.swings, CHRONOMETER_SWINGS)

    def kernel_params(self) -> tuple[int, float, float, float]:
        both = 1.0 if self.swings == "both" else 0.0
        return (CHRONOMETER, float(self.torque_Nm), float(self.half_width_rad), both)

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        width = 2.0 * min(amplitude_rad, self.half_width_rad)
        per_swing = self.torque_Nm * width
        return per_swing * (2.0 if self.swings == "both" else 1.0)

    def threshold_amplitude_rad(self) -> float:
        return float(self.half_width_rad)

    def work_above_threshold_J(self) -> float | None:
        return self.energy_per_cycle_J(math.inf)

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        # the impulse is centred on α = 0 and along the motion: in phase with the
        # velocity, so it does not change the period to first order (the chronometer's
        # virtue)
        return 0.0

    def ticks_per_period(self) -> int:
        return 2 if self.swings == "both" else 1


#: A Graham deadbeat's lift (impulse angle) on a regulator pendulum: about 1–2°, taken
#: as 2° (Rawlings, *The Science of Clocks and Watches*, ch. on the dead-beat escapement;
#: Woodward, *My Own Right Time*).
DEADBEAT_LIFT_RAD = math.radians(2.0)
#: Sliding friction of a steel escape-wheel tooth on polished steel or jewelled pallets,
#: about 0.1–0.15 (Rawlings, op. cit.).
DEADBEAT_FRICTION = 0.1
#: An anchor (recoil) escapement's lift on a long-case pendulum: a few degrees, taken as 3°.
RECOIL_LIFT_RAD = math.radians(3.0)


@dataclass(frozen=True)
class _LiftEscapement(Escapement):
    """An escapement that impulses the pendulum along its motion over the lift angle
    λ around the centre (``|α| < λ/2``), and acts otherwise beyond it.

    The pendulum is released (the wheel drops, the tick) where it leaves the lift
    region outwards; below an amplitude of λ/2 it never is, and the clock stops
    counting.
    """

    torque_Nm: float = 1e-4
    lift_angle_rad: float = DEADBEAT_LIFT_RAD

    def __post_init__(self) -> None:
        non_negative("escapement.torque_Nm", self.torque_Nm)
        in_range(
            "escapement.lift_angle_rad",
            self.lift_angle_rad,
            0.0,
            math.pi,
            lo_open=True,
            hi_open=True,
        )

    @property
    def half_lift_rad(self) -> float:
        """λ/2, the angle either side of the centre over which the impulse acts, rad."""
        return 0.5 * float(self.lift_angle_rad)

    def _impulse_J(self, amplitude_rad: float) -> float:
        # M over 2·min(A, λ/2) on each of the two swings
        return 4.0 * self.torque_Nm * min(amplitude_rad, self.half_lift_rad)

    def threshold_amplitude_rad(self) -> float:
        return self.half_lift_rad

    def ticks_per_period(self) -> int:
        return 2


@dataclass(frozen=True)
class DeadbeatEscapement(_LiftEscapement):
    """Graham's deadbeat escapement (docs/model.md, C4a).

    Over the lift, ``|α| < λ/2``, the escape wheel impulses the pallets along the motion,
    M·sgn(α'); beyond it a tooth rests on a dead (locking) face, concentric with the
    pivot, so the wheel neither drives nor recoils: it only rubs, with a Coulomb
    friction torque −μ·M·sgn(α') opposing the motion (the normal force is set by the
    drive). The whole torque is odd in α', so by Airy's theorem it leaves the period
    alone to first order ("On the disturbances of pendulums and balances", Trans.
    Camb. Phil. Soc. 3, 1830): the deadbeat's virtue, with the cost of the friction.

    Parameters
    ----------
    torque_Nm : M, the drive torque on the pallets, N m.
    lift_angle_rad : λ, the lift (impulse angle) around the centre, rad (default 2°,
        a regulator's; Rawlings, *The Science of Clocks and Watches*).
    friction_coefficient : μ, the locking friction on the dead faces as a fraction of
        the drive (default 0.1: steel on polished steel or jewels, 0.1–0.15).
    """

    kind: ClassVar[str] = "deadbeat"
    friction_coefficient: float = DEADBEAT_FRICTION

    def __post_init__(self) -> None:
        super().__post_init__()
        in_range("escapement.friction_coefficient", self.friction_coefficient, 0.0, 1.0)

    def kernel_params(self) -> tuple[int, float, float, float]:
        return (
            DEADBEAT,
            float(self.torque_Nm),
            self.half_lift_rad,
            float(self.friction_coefficient),
        )

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        # the impulse, less the friction over the dead faces: 2(A − λ/2) per swing
        rubbed = 4.0 * max(amplitude_rad - self.half_lift_rad, 0.0)
        return self._impulse_J(amplitude_rad) - self.friction_coefficient * self.torque_Nm * rubbed

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        # odd in the velocity: on α = A cos θ it is odd in θ, and ∮ M_E cos θ dθ = 0
        return 0.0


@dataclass(frozen=True)
class RecoilEscapement(_LiftEscapement):
    """The anchor (recoil) escapement (docs/model.md, C4a).

    Over the lift, ``|α| < λ/2``, the impulse M·sgn(α') as the deadbeat's; beyond it the
    pallet's face is inclined to the wheel, whose torque keeps pushing it back toward
    the centre, −M·sgn(α): on the way out the pendulum drives the wheel backwards (the
    recoil), on the way back the wheel returns the work. For amplitudes beyond λ/2 the
    whole torque is −M·sgn(α − (λ/2)·sgn α'), the driving relay of the grasshopper
    (itself a recoil escapement) with α_r = λ/2. The push toward the centre acts as
    an added stiffness, so the clock runs fast of its free pendulum and gains with the
    drive (Airy 1830; Rawlings, *The Science of Clocks and Watches*).

    Parameters
    ----------
    torque_Nm : M, the drive torque on the pallets, N m.
    lift_angle_rad : λ, the lift around the centre, rad (default 3°, a long-case
        clock's).
    """

    kind: ClassVar[str] = "recoil"
    torque_Nm: float = 2e-4
    lift_angle_rad: float = RECOIL_LIFT_RAD

    def kernel_params(self) -> tuple[int, float, float, float]:
        return (RECOIL, float(self.torque_Nm), self.half_lift_rad, 0.0)

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        # the push back toward the centre depends on α alone: it returns what it takes
        return self._impulse_J(amplitude_rad)

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        # beyond λ/2 the relay's: ∮ M_E cos θ dθ = −4 M sin β, cos β = λ/(2A)
        a, half = float(amplitude_rad), self.half_lift_rad
        if a <= half:
            return 0.0
        sin_beta = math.sqrt(1.0 - (half / a) ** 2)
        w0 = pendulum.omega0
        return -4.0 * self.torque_Nm * sin_beta / (pendulum.inertia * a * w0**3)


#: Registry of escapements by config ``kind``.
ESCAPEMENTS: dict[str, type[Escapement]] = {
    cls.kind: cls
    for cls in (
        GrasshopperEscapement,
        ChronometerEscapement,
        DeadbeatEscapement,
        RecoilEscapement,
        NoEscapement,
    )
}
