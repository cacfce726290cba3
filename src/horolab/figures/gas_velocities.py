"""Fig. A (Appendix A): velocities of gas particles hitting the escapement wall.

The paper's gas (10 particles, d = 0.01, ε = 0.999, Δt = 0.01, N(0, 0.01²) kicks),
with its wall-hit speed histogram against the three candidate shapes (docs/model.md, C13):
the Gaussian of Eq. MB, the flux-weighted 1-D Maxwellian (Rayleigh) and the
half-Gaussian of |v|. One gas run per seed (``--seeds``): seed index 0 uses the root
seed itself; the verdict on the shape pools the KS tests of every seed.
"""

from __future__ import annotations

import numpy as np

from ..gas import GasParams, fit_wall_hits, simulate_gas
from ..gas.plot import gas_figure
from .base import Context, FigureOutput

NAME = "gas-velocities"
LABEL = "fig_app"
TITLE = "Velocities of gas particles hitting the wall"
CAPTION = (
    "The 1-D inelastic gear-train gas of Appendix A with the paper's parameters: the speeds "
    "of particles hitting the escapement wall after equilibrium, with maximum-likelihood fits "
    "of the Gaussian (Eq. MB), the flux-weighted Maxwellian and the half-Gaussian (KS "
    "distances and p-values corrected for correlated hits), and the heating of the gas."
)

#: Spawn-key tag of the gas runs' seeds (seed indices above 0).
GAS_TAG = 0x6A5


def compute(ctx: Context) -> FigureOutput:
    params = GasParams()
    n_boot = ctx.pick(100, 400)
    seed = ctx.seed_int(GAS_TAG)
    result = simulate_gas(params, seed=seed)
    u = result.escapement_speeds()
    report = fit_wall_hits(u, seed=seed, n_boot=n_boot)
    fig = gas_figure(result, report)
    counts, edges = np.histogram(
        u, bins=int(np.clip(round(2 * u.size ** (1 / 3)), 10, 80)), density=True
    )
    centres = 0.5 * (edges[1:] + edges[:-1])
    table = {"speed": centres, "density": counts}
    for name, fit in report.fits.items():
        table[f"pdf_{name}"] = fit.distribution.pdf(centres)
    numbers = {
        "collisions": result.collisions,
        "steps": result.steps,
        "wall_hits": result.wall_hits,
        "wall_hits_after_equilibrium": int(u.size),
        "temperature": result.temperature,
        "equilibrium_time": result.equilibrium_time,
        "best_fit": report.best_fit,
        "fits": {
            name: {
                "ks_statistic": f.ks_statistic,
                "ks_pvalue_eff": f.ks_pvalue_eff,
                "chi2": f.chi2,
                "chi2_dof": f.chi2_dof,
                "chi2_pvalue": f.chi2_pvalue,
                "aic": f.aic,
            }
            for name, f in report.fits.items()
        },
        "n_eff": report.n_eff,
        "seed": seed,
    }
    settings = {
        "params": params.to_dict() if hasattr(params, "to_dict") else str(params),
        "bootstrap": n_boot,
    }
    return FigureOutput(table, numbers, fig, settings)
