"""
The paper's clock, and the torque of minimum period
===================================================

Simulate the clock of the paper's Fig. 5 (L = 1 m, m = 1 kg, Q = 4000, white torque
noise of 0.1 N cm per 20 µs step, 300 K), read its accuracy and entropy, then find the
driving torque at which its period is shortest (the paper's Fig. 1b).
"""

# %%
# The preset and one noisy run
# ----------------------------
# ``load_preset`` gives the configuration as a dict of TOML sections (SI units);
# ``clock_from_config`` validates it into the model dataclasses.
import math

import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import minimize_scalar

import horolab

cfg = horolab.load_preset("fig5")
clock = horolab.clock_from_config(cfg)
result = horolab.simulate(clock, periods=300, seed=1)
s = result.summary
print(f"mean period   {s['mean_period_s']:.6f} s")
print(f"σ_T           {s['std_period_s'] * 1e6:.2f} µs")
print(f"accuracy N    {s['accuracy_N']:.4g}")
print(f"entropy/period (measured) {s['entropy_per_period_J_per_K']:.3e} J/K")
print(f"entropy (paper's formula) {s['entropy_paper_J_per_K']:.3e} J/K")

# %%
# The period of every period of the run is in ``result.periods`` (numpy arrays).
fig, ax = plt.subplots(figsize=(6, 3), layout="constrained")
ax.plot(result.periods["period_s"] - s["mean_period_s"], lw=0.8)
ax.set_xlabel("period number")
ax.set_ylabel("T − mean (s)")
ax.set_title("fig5 clock, 300 periods, seed 1")

# %%
# Period against driving torque
# -----------------------------
# The period depends on the torque M_F0 through the amplitude (circular error) and
# through the escapement's push. To see the deterministic curve, switch the noise
# off and use the Δt-invariant RK4 scheme with a 2 ms step (order 4, located
# switches): a run of a few periods after the amplitude has relaxed is then exact
# to far below a microsecond. Q = 1000 relaxes in about Q/π periods.
Q = 1000.0


def noiseless(torque_Nm: float) -> horolab.Clock:
    c = dict(cfg)
    for key in (
        "noise.kind=none",
        f"pendulum.quality_factor={Q}",
        f"escapement.torque_Nm={torque_Nm}",
        "integration.scheme=rk4-events",
        "integration.dt_s=0.002",
        f"integration.transient_periods={int(3 * Q / math.pi)}",
    ):
        c = horolab.apply_set(c, key)
    return horolab.clock_from_config(c)


def period_s(torque_Nm: float) -> float:
    r = horolab.simulate(noiseless(torque_Nm), periods=4, seed=0)
    ok = r.summary["counts_time"] and r.summary["completed"]
    return r.summary["mean_period_s"] if ok else math.inf  # a stopped clock never ticks


torques_Nm = np.geomspace(2e-5, 1e-2, 24)
periods_s = np.array([period_s(t) for t in torques_Nm])

# %%
# Refine the minimum with a bounded scalar search around the best grid point, in
# log-torque, and compare with the first-order (describing-function) estimate
# A_min² = α_r² + 16/(Q α_r)², M_F0 = π I ω0² A_min² / (4 Q α_r).
i = int(np.argmin(periods_s))
lo, hi = math.log(torques_Nm[max(i - 1, 0)]), math.log(torques_Nm[min(i + 1, len(torques_Nm) - 1)])
best = minimize_scalar(
    lambda x: period_s(math.exp(x)), bounds=(lo, hi), method="bounded", options={"xatol": 1e-3}
)
t_min = math.exp(best.x)
pend, alpha_r = clock.pendulum, clock.escapement.alpha_r_rad
a_pred = math.sqrt(alpha_r**2 + 16.0 / (Q * alpha_r) ** 2)
t_pred = math.pi * pend.inertia * pend.omega0**2 * a_pred**2 / (4 * Q * alpha_r)
print(f"torque of minimum period: {t_min * 100:.4f} N cm  (T = {best.fun:.9f} s)")
print(f"first-order estimate:     {t_pred * 100:.4f} N cm")

fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
ok = np.isfinite(periods_s)
ax.semilogx(torques_Nm[ok] * 100, periods_s[ok], "o-", ms=3, label=f"Q = {Q:g}, noiseless")
ax.plot([t_min * 100], [best.fun], "*", ms=14, mec="k", label="minimum (search)")
ax.axvline(t_pred * 100, ls=":", color="k", label="first-order estimate")
ax.set_xlabel("driving torque $M_{F0}$ (N cm)")
ax.set_ylabel("period $T$ (s)")
ax.legend()
