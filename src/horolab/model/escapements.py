"""Escapements: the torque M_E(α, α') that drives the pendulum (Eq. 2 of the paper).

Each escapement is a frozen dataclass with a ``kind`` (its name in configs), the
numbers the kernel needs (:meth:`kernel_params`) and its noiseless energy budget
(:meth:`energy_per_cycle_J`), which gives the predicted steady amplitude.

Kernel codes (see :mod:`horolab.engine.kernel`):

=====  =====================================================================
code   torque
=====  =====================================================================
0      none
1      grasshopper, driving relay: M = M_F0·s with s flipping to −1 when α
       reaches +α_r and to +1 when α reaches −α_r (docs/model.md, C1, C2)
2      grasshopper, driving formula taken memoryless: −M_F0·sgn(α − α_r·sgn α')
3      grasshopper, the paper's literal Eq. 2: +M_F0·sgn(α − α_r·sgn α')
4      chronometer: M·sgn(α') while |α| < δ (on one or both swings)
=====  =====================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from ..errors import HorolabError
from ._validate import choice, in_range, non_negative, positive
from .pendulum import Pendulum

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
        return (0, 0.0, 0.0, 0.0)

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
        code = {"driving": 1, "driving-memoryless": 2, "paper": 3}[self.form]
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
        return (4, float(self.torque_Nm), float(self.half_width_rad), both)

    def energy_per_cycle_J(self, amplitude_rad: float) -> float:
        width = 2.0 * min(amplitude_rad, self.half_width_rad)
        per_swing = self.torque_Nm * width
        return per_swing * (2.0 if self.swings == "both" else 1.0)

    def threshold_amplitude_rad(self) -> float:
        return float(self.half_width_rad)

    def escapement_error_s(self, pendulum: Pendulum, amplitude_rad: float) -> float:
        # the impulse is centred on α = 0 and along the motion: in phase with the
        # velocity, so it does not change the period to first order (the chronometer's
        # virtue)
        return 0.0

    def ticks_per_period(self) -> int:
        return 2 if self.swings == "both" else 1


#: Registry of escapements by config ``kind``.
ESCAPEMENTS: dict[str, type[Escapement]] = {
    cls.kind: cls for cls in (GrasshopperEscapement, ChronometerEscapement, NoEscapement)
}
