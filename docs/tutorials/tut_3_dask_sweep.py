"""
A sweep on a local Dask cluster
===============================

``horolab sweep`` (and :func:`horolab.sweep.sweep`) runs every point of a parameter
grid. It runs on local processes by default; here it runs on a Dask cluster, the
way it would on many machines, but with a ``distributed.LocalCluster`` of two worker
processes on this one. Each run (point *i*, repeat *r*) is seeded with
``SeedSequence(seed, spawn_key=(i, r))``, so the table does not depend on the
executor, the number of workers or the order in which they finish.
"""

# %%
# A tiny grid on the paper's clock: 6 torques × 2 Q factors × 150 periods.
import logging

import matplotlib.pyplot as plt
import numpy as np
from distributed import Client, LocalCluster

import horolab
from horolab.sweep import DaskExecutor, LocalExecutor, sweep

base = horolab.load_preset("fig5")
grid = ["escapement.torque_Nm=0.001:0.006:6", "pendulum.quality_factor=1000,4000"]

# %%
# Start the cluster, hand its client to the executor, run, and close.
with (
    LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster,
    Client(cluster) as client,
):
    result = sweep(base, grid, periods=150, seed=1, executor=DaskExecutor(client=client))

cols = result.columns
print(f"{len(result)} runs, {result.computed} computed; columns include:")
print(", ".join(sorted(cols)[:12]), "...")

# %%
# The table is tidy: one row per run, the grid values as columns beside the
# summary. Accuracy against torque, one line per Q:
fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
for q in np.unique(cols["pendulum.quality_factor"]):
    m = cols["pendulum.quality_factor"] == q
    ax.semilogy(
        cols["escapement.torque_Nm"][m] * 100, cols["accuracy_N"][m], "o-", label=f"Q = {q:g}"
    )
ax.set_xlabel("driving torque $M_{F0}$ (N cm)")
ax.set_ylabel("accuracy $N = (T/σ_T)^2$")
ax.legend()

# %%
# The same seed gives the same table without Dask (here in this process, one
# worker): the runs do not depend on where they ran.
again = sweep(base, grid, periods=150, seed=1, executor=LocalExecutor(workers=1))
assert np.array_equal(again.columns["mean_period_s"], cols["mean_period_s"])
print("in-process and the Dask cluster agree, run for run")
