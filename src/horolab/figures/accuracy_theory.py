"""Linear-noise theory of the accuracy N = (T̄/σ_T)² of a grasshopper-driven pendulum.

White torque noise of intensity ``σ²Δt`` (variance of the torque per step × the
step) acting on a pendulum of inertia I, frequency ω0 and quality factor Q, at
amplitude A:

* **phase diffusion** — the noise in quadrature with the motion shifts the phase:
  ``σ_T,φ² = σ²Δt·T / (2 I² ω0⁴ A²)``, so ``N_φ = T²/σ_T,φ² = 2 I² ω0⁴ A² T/(σ²Δt)``.
  The entropy per period is ``ΔS = π I ω0² A²/(Q Θ)``, so ``N_φ ∝ A² ∝ ΔS``: N is
  linear in ΔS (slope 1 on log–log axes);
* **amplitude feed-through** — the noise in phase with the motion makes the amplitude
  wander, ``Var(A) = σ²Δt·Q/(4 I² ω0³)`` (energy relaxes at ω0/Q: the grasshopper's
  energy per cycle does not depend on A). Where the period depends on the amplitude
  this becomes period scatter ``(dT/dA)²·Var(A)``. Two terms of dT/dA at fixed
  torque M0, both growing with A: the circular error ``T A/8`` and the escapement's
  (first-harmonic) stiffness ``k = 4 M0 √(A² − α_r²)/(π A²)``, whose period shift
  ``−T k/(2 I ω0²)`` gives ``T·2M0(A² − 2α_r²)/(π I ω0² A³ √(A² − α_r²))``.

Then ``N = T²/(σ_T,φ² + (dT/dA)² Var(A))``: linear in ΔS while the first term
dominates, bending below slope 1 as the amplitude grows. First order in the noise,
first harmonic in the escapement; no fitted parameter.

**Record length.** The amplitude relaxes in ``τ = Q/ω0`` (``Q/2π`` periods: 637 at
Q = 4000), so a record of n periods sees only part of ``Var(A)`` about its own mean:
the fraction ``(n/(n − 1))·(1 − Σ_ij ρ^|i−j| / n²)``, ``ρ = exp(−2π/Q)`` per period
(:func:`record_fraction`). N at large amplitude therefore depends on the run's
length; with ``record_periods`` the theory is that of a record of that length.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def record_fraction(record_periods: int, relaxation_periods: float) -> float:
    """Expected share of an AR(1) process's variance seen about the mean of n samples.

    ``E[s²]/σ² = (n/(n − 1))·(1 − Σ_ij ρ^|i−j| / n²)`` with ``ρ = exp(−1/τ)``.
    """
    n = int(record_periods)
    if n < 2:
        return 0.0
    rho = math.exp(-1.0 / relaxation_periods)
    k = np.arange(1, n, dtype=float)
    total = n + 2.0 * float(np.sum((n - k) * rho**k))
    return (n / (n - 1)) * (1.0 - total / n**2)


def accuracy_linear_noise(
    amplitude_rad: ArrayLike,
    torque_Nm: ArrayLike,
    *,
    inertia_kg_m2: float,
    omega0_rad_per_s: float,
    quality_factor: float,
    alpha_r_rad: float,
    noise_intensity_Nm2_s: float,
    record_periods: int | None = None,
) -> dict[str, np.ndarray]:
    """N from phase diffusion alone, and with the amplitude's feed-through.

    Parameters
    ----------
    amplitude_rad, torque_Nm : array_like
        Mean amplitude and grasshopper torque M0 of each run.
    inertia_kg_m2, omega0_rad_per_s, quality_factor : float
        The pendulum.
    alpha_r_rad : float
        The escapement's release angle.
    noise_intensity_Nm2_s : float
        ``σ²Δt``: variance of the per-step torque times the step (N² m² s).
    record_periods : int, optional
        Length of the record σ_T is taken over; ``None``: an endless record.

    Returns
    -------
    dict of ndarray
        ``N_phase`` (∝ A²), ``N`` (with the amplitude term, for the record length),
        ``N_long_record`` (endless record), ``dT_dA_s_per_rad`` and ``sigma_T_s``; NaN
        where A ≤ α_r (the clock does not run).
    """
    a = np.asarray(amplitude_rad, dtype=float)
    m0 = np.asarray(torque_Nm, dtype=float)
    i, w, q, ar = inertia_kg_m2, omega0_rad_per_s, quality_factor, alpha_r_rad
    d = noise_intensity_Nm2_s
    t = 2 * math.pi / w
    with np.errstate(invalid="ignore", divide="ignore"):
        a_ok = np.where(a > ar, a, np.nan)
        var_phase = d * t / (2 * i**2 * w**4 * a_ok**2)
        var_a = d * q / (4 * i**2 * w**3)
        circular = t * a_ok / 8
        escapement = (
            t
            * 2
            * m0
            * (a_ok**2 - 2 * ar**2)
            / (math.pi * i * w**2 * a_ok**3 * np.sqrt(a_ok**2 - ar**2))
        )
        dt_da = circular + escapement
        seen = 1.0 if record_periods is None else record_fraction(record_periods, q / (2 * math.pi))
        var = var_phase + seen * dt_da**2 * var_a
        var_long = var_phase + dt_da**2 * var_a
    return {
        "N_phase": t**2 / var_phase,
        "N": t**2 / var,
        "N_long_record": t**2 / var_long,
        "dT_dA_s_per_rad": dt_da,
        "sigma_T_s": np.sqrt(var),
    }
