"""The 1-D inelastic "gear-train gas" of the paper's Appendix A.

Ten equal particles in a box, kicked at random every step and colliding
inelastically, stand for the meshing gears of the train; the velocities of the
particles hitting one wall (the escapement) are the source of the
Maxwell-Boltzmann-like noise of the clock. Dimensionless throughout (``m = 1``).

* :class:`GasParams` -- the model (paper's values by default), validated.
* :func:`simulate_gas` -> :class:`GasResult` -- one run: collisions, wall hits,
  temperature ``kT = m <v^2>``, equilibrium time, energy bookkeeping.
* :func:`fit_wall_hits` -> :class:`FitReport` -- Gaussian, flux-weighted
  Maxwellian (Rayleigh) and half-Gaussian fitted to the impact speeds, with KS
  and chi^2 statistics and p-values, and the best fit.
* :func:`wall_hit_samples`, the fitted distributions' ``sample(rng, n)``,
  :class:`Empirical` and :func:`gas_noise_table` -- wall momenta for the clock's
  ``noise.kind = "gas"``.
"""

#: Public names → (module, name there); imported on first use, so that the command line
#: (and ``horolab.gas.params``) loads neither scipy nor numba until a command needs them.
_LAZY = {
    "DISTRIBUTIONS": ("fit", "DISTRIBUTIONS"),
    "WALL_CANDIDATES": ("fit", "WALL_CANDIDATES"),
    "Empirical": ("fit", "Empirical"),
    "FitReport": ("fit", "FitReport"),
    "FluxMaxwellian": ("fit", "FluxMaxwellian"),
    "Gaussian": ("fit", "Gaussian"),
    "GoodnessOfFit": ("fit", "GoodnessOfFit"),
    "HalfGaussian": ("fit", "HalfGaussian"),
    "MaxwellBoltzmann": ("fit", "MaxwellBoltzmann"),
    "compare_candidates": ("fit", "compare_candidates"),
    "fit_bulk": ("fit", "fit_bulk"),
    "fit_distribution": ("fit", "fit_distribution"),
    "fit_wall_hits": ("fit", "fit_wall_hits"),
    "integrated_time": ("fit", "integrated_time"),
    "ks_statistic": ("fit", "ks_statistic"),
    "NOISE_SOURCES": ("noise", "SOURCES"),
    "gas_noise_table": ("noise", "gas_noise_table"),
    "gas_params_from": ("noise", "gas_params_from"),
    "wall_momentum_table": ("noise", "wall_momentum_table"),
    "KICKS": ("params", "KICKS"),
    "PAPER_STEPS": ("params", "PAPER_STEPS"),
    "GasParams": ("params", "GasParams"),
    "has_steady_state": ("params", "has_steady_state"),
    "loss_coefficient": ("params", "loss_coefficient"),
    "predicted_heating_time": ("params", "predicted_heating_time"),
    "predicted_temperature": ("params", "predicted_temperature"),
    "ContactDiagnostics": ("run", "ContactDiagnostics"),
    "GasResult": ("run", "GasResult"),
    "initial_state": ("run", "initial_state"),
    "kick_block": ("run", "kick_block"),
    "simulate_gas": ("run", "simulate_gas"),
    "wall_hit_samples": ("run", "wall_hit_samples"),
}


def __getattr__(name: str):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "DISTRIBUTIONS",
    "KICKS",
    "NOISE_SOURCES",
    "PAPER_STEPS",
    "WALL_CANDIDATES",
    "ContactDiagnostics",
    "Empirical",
    "FitReport",
    "FluxMaxwellian",
    "GasParams",
    "GasResult",
    "Gaussian",
    "GoodnessOfFit",
    "HalfGaussian",
    "MaxwellBoltzmann",
    "compare_candidates",
    "fit_bulk",
    "fit_distribution",
    "fit_wall_hits",
    "gas_noise_table",
    "gas_params_from",
    "has_steady_state",
    "initial_state",
    "integrated_time",
    "kick_block",
    "ks_statistic",
    "loss_coefficient",
    "predicted_heating_time",
    "predicted_temperature",
    "simulate_gas",
    "wall_hit_samples",
    "wall_momentum_table",
]
