"""Torque noise M_N(t): drawn afresh each integration step and held over it (docs/model.md, C5).

Each noise model is a frozen dataclass with a ``kind`` (its name in configs) and
:meth:`kernel_params`, which turns it into what the kernel needs at a given step
Δt: a code, parameters, and which raw random numbers the kernel consumes
(standard normals or uniforms on [0, 1)). The raw numbers come from a numpy
``Generator`` seeded by the run, one per step, so a naive reference integrator can
be fed exactly the same noise.

Kernel codes (named below, shared with the engine's rules, :mod:`horolab.engine.rules`):
0 none; 1 Gaussian (M_N = σ·z); 2 Maxwell–Boltzmann (M_N = M_N0·V·f(V)); 3 table (M_N
drawn from a table of values, e.g. wall-hit impulses of the gear-train gas).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from ..errors import HorolabError
from ._validate import choice, in_range, integer, positive

if TYPE_CHECKING:
    import numpy as np

MB_SIGNS = ("paper", "random", "mean-removed")
#: The raw random numbers a noise draws: none, standard normals, uniforms on [0, 1).
RAW_NONE, RAW_NORMAL, RAW_UNIFORM = 0, 1, 2
#: The noise codes of the kernels (module docstring).
NOISE_NONE, NOISE_GAUSSIAN, NOISE_MB, NOISE_TABLE = 0, 1, 2, 3


@dataclass(frozen=True)
class KernelNoise:
    """What the kernel needs to draw the noise torque at step Δt."""

    code: int
    raw: int  # RAW_NONE, RAW_NORMAL or RAW_UNIFORM
    params: np.ndarray  # float64[8]
    table: np.ndarray  # float64[n] (empty unless code 3)


def _empty() -> np.ndarray:
    import numpy as np

    return np.zeros(0)


def _params(*values: float) -> np.ndarray:
    import numpy as np  # here, not at import: the model is built without numpy

    p = np.zeros(8)
    p[: len(values)] = values
    return p


@dataclass(frozen=True)
class Noise:
    """Base class of the noise models."""

    kind: ClassVar[str] = ""

    def kernel_noise(self, dt_s: float) -> KernelNoise:
        raise NotImplementedError

    def mean_torque_Nm(self) -> float:
        """Mean of the torque (a bias beside the fluctuation), N m."""
        return 0.0

    def std_torque_Nm(self, dt_s: float) -> float:
        """Standard deviation of the per-step torque at step Δt, N m.

        Parameters
        ----------
        dt_s : float
            The integration step Δt, s.
        """
        return 0.0


@dataclass(frozen=True)
class NoNoise(Noise):
    """No noise: the deterministic clock."""

    kind: ClassVar[str] = "none"

    def kernel_noise(self, dt_s: float) -> KernelNoise:
        return KernelNoise(NOISE_NONE, RAW_NONE, _params(), _empty())


@dataclass(frozen=True)
class WhiteNoise(Noise):
    """White Gaussian torque noise, given in exactly one of two ways (docs/model.md, C6).

    Parameters
    ----------
    std_Nm : the paper's convention: the standard deviation of the torque drawn at
        every step, N m. Its effect scales with σ²·Δt, so the same σ at another Δt is
        another clock.
    intensity_N2m2s : the Δt-invariant intensity q of white torque noise,
        ⟨M_N(t) M_N(t')⟩ = q δ(t − t'), N² m² s; per step σ = √(q/Δt).
    """

    kind: ClassVar[str] = "white"
    std_Nm: float | None = None
    intensity_N2m2s: float | None = None

    def __post_init__(self) -> None:
        given = [v is not None for v in (self.std_Nm, self.intensity_N2m2s)]
        if sum(given) != 1:
            raise HorolabError(
                "white noise needs exactly one of noise.std_Nm (per-step σ, N m) "
                "and noise.intensity_N2m2s (q, N² m² s)"
            )
        if self.std_Nm is not None and self.std_Nm != 0:
            positive("noise.std_Nm", self.std_Nm)
        if self.intensity_N2m2s is not None and self.intensity_N2m2s != 0:
            positive("noise.intensity_N2m2s", self.intensity_N2m2s)

    def std_torque_Nm(self, dt_s: float) -> float:
        if self.std_Nm is not None:
            return float(self.std_Nm)
        return math.sqrt(float(self.intensity_N2m2s) / dt_s)

    def intensity(self, dt_s: float) -> float:
        """q = σ²·Δt, N² m² s.

        Parameters
        ----------
        dt_s : float
            The integration step Δt, s.
        """
        return self.std_torque_Nm(dt_s) ** 2 * dt_s

    def kernel_noise(self, dt_s: float) -> KernelNoise:
        return KernelNoise(NOISE_GAUSSIAN, RAW_NORMAL, _params(self.std_torque_Nm(dt_s)), _empty())


@dataclass(frozen=True)
class MaxwellBoltzmannNoise(Noise):
    """The paper's Maxwell–Boltzmann torque noise (docs/model.md, C7).

    Each step V ~ U(0, v_max) and M_N = M_N0 · V · f(V), with f the 1-D
    Maxwell–Boltzmann density f(V) = √(m/2πkT) exp(−mV²/2kT). ``m`` and ``kT`` are
    fitting parameters, not physical ones (dimensionless, as in the paper).

    Parameters
    ----------
    amplitude_Nm : M_N0, N m (the paper: 100 Ncm = 1 N m).
    mass : m (paper: 1).
    kT : kT (paper: 0.9).
    v_max : upper end of the uniform V (paper: 10).
    sign : ``"paper"`` (literal, M_N ≥ 0: a bias of ≈ 0.0379·M_N0 beside the
        fluctuation), ``"random"`` (a random sign each step) or ``"mean-removed"``
        (M_N minus its mean).
    """

    kind: ClassVar[str] = "maxwell-boltzmann"
    amplitude_Nm: float = 1.0
    mass: float = 1.0
    kT: float = 0.9
    v_max: float = 10.0
    sign: str = "paper"

    def __post_init__(self) -> None:
        positive("noise.amplitude_Nm", self.amplitude_Nm)
        positive("noise.mass", self.mass)
        positive("noise.kT", self.kT)
        positive("noise.v_max", self.v_max)
        choice("noise.sign", self.sign, MB_SIGNS)

    def _literal_mean(self) -> float:
        # (1/v_max) ∫_0^v_max V f(V) dV
        b = self.mass / (2.0 * self.kT)
        return (
            self.amplitude_Nm
            * math.sqrt(self.kT / (2.0 * math.pi * self.mass))
            * (1.0 - math.exp(-b * self.v_max**2))
            / self.v_max
        )

    def _literal_second_moment(self) -> float:
        # (1/v_max) ∫_0^v_max (V f(V))² dV, with ∫ V² e^{−2bV²} dV in closed form
        from scipy.special import erf

        b = self.mass / (2.0 * self.kT)
        c = 2.0 * b
        x = self.v_max
        integral = math.sqrt(math.pi) * erf(math.sqrt(c) * x) / (4.0 * c**1.5) - x * math.exp(
            -c * x * x
        ) / (2.0 * c)
        norm2 = self.mass / (2.0 * math.pi * self.kT)
        return self.amplitude_Nm**2 * norm2 * integral / x

    def mean_torque_Nm(self) -> float:
        return self._literal_mean() if self.sign == "paper" else 0.0

    def std_torque_Nm(self, dt_s: float) -> float:
        m2 = self._literal_second_moment()
        if self.sign == "random":
            return math.sqrt(m2)
        return math.sqrt(max(m2 - self._literal_mean() ** 2, 0.0))

    def kernel_noise(self, dt_s: float) -> KernelNoise:
        mode = MB_SIGNS.index(self.sign)
        norm = math.sqrt(self.mass / (2.0 * math.pi * self.kT))
        p = _params(
            self.amplitude_Nm * norm,
            self.mass / (2.0 * self.kT),
            self.v_max,
            float(mode),
            self._literal_mean() if self.sign == "mean-removed" else 0.0,
        )
        return KernelNoise(NOISE_MB, RAW_UNIFORM, p, _empty())


GAS_SOURCES = ("run", "fit")
#: Kick distributions of the gas (:data:`horolab.gas.params.KICKS`).
GAS_KICKS = ("normal", "uniform")
#: Largest wall-hit table (a gas run makes about one escapement hit per 30 steps, so
#: 10⁶ samples take about 3·10⁷ gas steps, seconds).
GAS_MAX_SAMPLES = 1_000_000


@dataclass(frozen=True)
class GasNoise(Noise):
    """Noise from the gear-train gas of Appendix A (issue: gas-driven noise).

    Each step the torque is ``torque_scale_Nm · (J − ⟨J⟩)`` where J is the
    momentum a wall-hitting particle of the gas hands the escapement wall
    (:func:`horolab.gas.gas_noise_table`), drawn uniformly from a table: the wall
    hits of a gas run (``source = "run"``) or draws from the distribution fitted to
    them (``"fit"``). ``mean-removed`` keeps only
    the fluctuation (default); ``sign = "paper"`` keeps the bias as the literal
    Maxwell–Boltzmann model does.

    Parameters
    ----------
    torque_scale_Nm : torque per unit (dimensionless) wall momentum, N m.
    particles, restitution, kick_std, kick : the gas (see :mod:`horolab.gas`).
    gas_seed : seed of the gas run that makes the table.
    samples : number of wall hits in the table.
    source : ``"run"`` or ``"fit"``.
    sign : ``"mean-removed"`` or ``"paper"``.
    """

    kind: ClassVar[str] = "gas"
    torque_scale_Nm: float = 1.0
    particles: int = 10
    restitution: float = 0.999
    kick_std: float = 0.01
    kick: str = "normal"
    gas_seed: int = 0
    samples: int = 20000
    source: str = "run"
    sign: str = "mean-removed"

    def __post_init__(self) -> None:
        positive("noise.torque_scale_Nm", self.torque_scale_Nm)
        # whole floats (TOML 10.0) are stored as the ints the gas needs
        object.__setattr__(self, "particles", integer("noise.particles", self.particles, 1))
        in_range("noise.restitution", self.restitution, 0.0, 1.0, lo_open=True)
        positive("noise.kick_std", self.kick_std)
        choice("noise.kick", self.kick, GAS_KICKS)
        object.__setattr__(self, "gas_seed", integer("noise.gas_seed", self.gas_seed, 0))
        object.__setattr__(
            self, "samples", integer("noise.samples", self.samples, 10, GAS_MAX_SAMPLES)
        )
        choice("noise.source", self.source, GAS_SOURCES)
        choice("noise.sign", self.sign, ("mean-removed", "paper"))
        from ..gas.noise import gas_params_from  # the gas's own checks (e.g. the rods fit)

        try:
            gas_params_from(self)
        except HorolabError as exc:
            raise HorolabError(f"noise (gas): {exc}") from None

    def table(self) -> np.ndarray:
        """The wall-momentum table J (dimensionless), made reproducibly from ``gas_seed``."""
        from ..gas import gas_noise_table

        return gas_noise_table(self)

    def mean_torque_Nm(self) -> float:
        if self.sign == "mean-removed":
            return 0.0
        return self.torque_scale_Nm * float(self.table().mean())

    def std_torque_Nm(self, dt_s: float) -> float:
        return self.torque_scale_Nm * float(self.table().std())

    def kernel_noise(self, dt_s: float) -> KernelNoise:
        import numpy as np

        u = self.table()
        offset = float(np.mean(u)) if self.sign == "mean-removed" else 0.0
        tab = self.torque_scale_Nm * (u - offset)
        return KernelNoise(
            NOISE_TABLE, RAW_UNIFORM, _params(1.0), np.ascontiguousarray(tab, dtype=float)
        )


#: Registry of noise models by config ``kind``.
NOISES: dict[str, type[Noise]] = {
    cls.kind: cls for cls in (NoNoise, WhiteNoise, MaxwellBoltzmannNoise, GasNoise)
}
