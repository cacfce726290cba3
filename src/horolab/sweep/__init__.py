"""Parameter sweeps: a grid over configuration keys, on local processes or a Dask cluster.

>>> from horolab import load_preset
>>> from horolab.sweep import sweep, LocalExecutor
>>> with LocalExecutor(2) as ex:                                  # doctest: +SKIP
...     r = sweep(load_preset("fig5"),
...               ["pendulum.quality_factor=1000,4000",
...                "escapement.torque_Nm=0.0005:0.01:40"],
...               periods=2000, seed=1, executor=ex, out="fig5.parquet")
>>> r.columns["accuracy_N"]                                       # doctest: +SKIP

Layers: :mod:`.grid` (parse and validate ``--grid``), :mod:`.plan` (points, configs,
seeds), :mod:`.worker` (:func:`run_point`, the one call into the simulator),
:mod:`.executors` (anything with ``map``), :mod:`.store` (table, Parquet, journal).
"""

from .api import SweepResult, run_plan, sweep
from .executors import DaskExecutor, Executor, LocalExecutor, available_cores
from .grid import GridAxis, parse_grid
from .plan import Plan, Point, make_plan
from .worker import run_point, run_points

__all__ = [
    "DaskExecutor",
    "Executor",
    "GridAxis",
    "LocalExecutor",
    "Plan",
    "Point",
    "SweepResult",
    "available_cores",
    "make_plan",
    "parse_grid",
    "run_point",
    "run_plan",
    "run_points",
    "sweep",
]
