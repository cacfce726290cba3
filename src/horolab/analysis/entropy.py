"""Entropy produced per period and the energy balance of a simulated run (docs/model.md, C3).

Two entropies are reported, and named for what they are:

* **measured**: the energy the damping term dissipated in each period (the
  ``energy_dissipated_J`` column of ``horolab simulate``) divided by the environment's
  temperature, averaged over periods: ``ΔS = <E_diss> / T_env``.
* **paper**: the paper's formula ``ΔS = I ω0² A² / (2 Q T_env)``, with
  ``ω0 = sqrt(m g L / I)`` and ``A`` the mean amplitude. With ``Q = I ω0 / γ`` this is the
  loss per *radian* of phase; per period it is ``2π`` times larger (docs/model.md, C3), given as
  ``entropy_paper_per_period_J_per_K``. For small amplitudes the measured value and the
  per-period paper value agree.

The escapement's work divided by ``T_env`` is given too (the paper's
``ΔS = (2/T) ∫ M_F dα``). In steady state the escapement's work plus the noise's work
equals the dissipated energy; the mean imbalance per period is reported.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import HorolabError
from ..results import Result
from ._validate import finite_series


@dataclass(frozen=True, eq=False)
class EntropyBudget(Result):
    """Entropy per period, the energy balance and accuracy per unit of entropy (SI units).

    Attributes
    ----------
    entropy_measured_J_per_K : float
        Mean dissipated energy per period over ``T_env``, J/K.
    entropy_measured_stderr_J_per_K : float
        Its standard error (independent periods).
    entropy_paper_per_radian_J_per_K : float or None
        ``I ω0² A² / (2 Q T_env)``, the paper's formula as written, J/K.
    entropy_paper_per_period_J_per_K : float or None
        ``2π`` times that, J/K.
    entropy_escapement_J_per_K : float or None
        Mean escapement work per period over ``T_env``, J/K.
    energy_in_J, energy_noise_J, energy_dissipated_J : float or None
        Mean energies per period, J.
    energy_imbalance_J : float or None
        Mean of ``in + noise - dissipated`` per period, J (0 in steady state).
    relative_imbalance : float or None
        ``energy_imbalance_J / energy_dissipated_J``.
    energy_change_J : float or None
        Mean change of the pendulum's energy per period (column ``energy_change_J``), J.
    balance_residual_relative : float or None
        ``(in + noise - dissipated - change) / dissipated``: the bookkeeping error of the
        integration (0 up to the scheme's error).
    accuracy_per_entropy_K_per_J : float or None
        ``N / entropy_measured``.
    """

    temperature_K: float
    n_periods: int
    entropy_measured_J_per_K: float
    entropy_measured_stderr_J_per_K: float
    entropy_paper_per_radian_J_per_K: float | None
    entropy_paper_per_period_J_per_K: float | None
    measured_over_paper_per_period: float | None
    entropy_escapement_J_per_K: float | None
    energy_in_J: float | None
    energy_noise_J: float | None
    energy_dissipated_J: float
    energy_imbalance_J: float | None
    relative_imbalance: float | None
    energy_change_J: float | None
    balance_residual_relative: float | None
    mean_amplitude_rad: float | None
    inertia_kg_m2: float | None
    omega0_rad_s: float | None
    quality_factor: float | None
    accuracy_N: float | None
    accuracy_per_entropy_K_per_J: float | None


def _number(section: Mapping[str, Any], key: str, where: str) -> float:
    try:
        v = float(section[key])
    except (KeyError, TypeError, ValueError):
        raise HorolabError(f"{where}.{key} is missing or not a number") from None
    if not math.isfinite(v) or v <= 0:
        raise HorolabError(f"{where}.{key} must be a finite number > 0; got {section[key]!r}")
    return v


def pendulum_constants(config: Mapping[str, Any]) -> tuple[float, float, float]:
    """``(I, ω0, Q)`` from a run's ``config["pendulum"]`` (I = m L² when not given)."""
    pend = config.get("pendulum")
    if not isinstance(pend, Mapping):
        raise HorolabError("config has no 'pendulum' section")
    length = _number(pend, "length_m", "pendulum")
    mass = _number(pend, "mass_kg", "pendulum")
    q = _number(pend, "quality_factor", "pendulum")
    g = _number(pend, "gravity_m_s2", "pendulum") if "gravity_m_s2" in pend else 9.81
    inertia = (
        _number(pend, "inertia_kg_m2", "pendulum")
        if pend.get("inertia_kg_m2") is not None
        else mass * length**2
    )
    return inertia, math.sqrt(mass * g * length / inertia), q


def temperature_from_config(config: Mapping[str, Any]) -> float:
    """``config["environment"]["temperature_K"]``."""
    env = config.get("environment")
    if not isinstance(env, Mapping):
        raise HorolabError("config has no 'environment' section (temperature_K)")
    return _number(env, "temperature_K", "environment")


def entropy_budget(
    table: Mapping[str, np.ndarray],
    config: Mapping[str, Any],
    accuracy_N: float | None = None,
) -> EntropyBudget:
    """Entropy per period and energy balance of a simulated run.

    Parameters
    ----------
    table : mapping
        The period table of ``horolab simulate``: needs ``energy_dissipated_J``; uses
        ``energy_in_J``, ``energy_noise_J`` and ``amplitude_rad`` when present.
    config : mapping
        The run's configuration (its sidecar's ``"config"``): ``environment.temperature_K``
        and, for the paper's formula, the ``pendulum`` section.
    accuracy_N : float, optional
        The run's ``N``, to report ``N`` per unit of entropy.
    """
    if "energy_dissipated_J" not in table:
        raise HorolabError(
            "entropy needs the column energy_dissipated_J (a table from horolab simulate)"
        )
    diss = finite_series("energy_dissipated_J", table["energy_dissipated_J"], min_count=1)
    temp = temperature_from_config(config)
    n = diss.size

    def mean_of(col: str) -> float | None:
        if col not in table:
            return None
        return float(finite_series(col, table[col], min_count=1).mean())

    e_in, e_noise = mean_of("energy_in_J"), mean_of("energy_noise_J")
    e_change = mean_of("energy_change_J")
    e_diss = float(diss.mean())
    s_meas = e_diss / temp
    s_se = float(diss.std(ddof=1) / np.sqrt(n)) / temp if n > 1 else float("nan")
    amp = mean_of("amplitude_rad")
    inertia = omega0 = q = s_rad = s_per = ratio = None
    if amp is not None and isinstance(config.get("pendulum"), Mapping):
        inertia, omega0, q = pendulum_constants(config)
        s_rad = inertia * omega0**2 * amp**2 / (2.0 * q * temp)
        s_per = 2.0 * math.pi * s_rad
        ratio = s_meas / s_per if s_per > 0 else None
    imbalance = residual = None
    if e_in is not None:
        imbalance = e_in + (e_noise or 0.0) - e_diss
        if e_change is not None and e_diss != 0:
            residual = (imbalance - e_change) / e_diss
    return EntropyBudget(
        temperature_K=temp,
        n_periods=n,
        entropy_measured_J_per_K=s_meas,
        entropy_measured_stderr_J_per_K=s_se,
        entropy_paper_per_radian_J_per_K=s_rad,
        entropy_paper_per_period_J_per_K=s_per,
        measured_over_paper_per_period=ratio,
        entropy_escapement_J_per_K=None if e_in is None else e_in / temp,
        energy_in_J=e_in,
        energy_noise_J=e_noise,
        energy_dissipated_J=e_diss,
        energy_imbalance_J=imbalance,
        relative_imbalance=None if imbalance is None or e_diss == 0 else imbalance / e_diss,
        energy_change_J=e_change,
        balance_residual_relative=residual,
        mean_amplitude_rad=amp,
        inertia_kg_m2=inertia,
        omega0_rad_s=omega0,
        quality_factor=q,
        accuracy_N=accuracy_N,
        accuracy_per_entropy_K_per_J=(
            None if accuracy_N is None or s_meas <= 0 else accuracy_N / s_meas
        ),
    )
