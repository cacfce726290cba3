"""Sweeps give bitwise-identical results in-process, on 2 local processes and on Dask,
equal to single :func:`horolab.simulate` calls with each point's SeedSequence."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from horolab import apply_set, clock_from_config, simulate
from horolab.cli import main
from horolab.config import resolve_config
from horolab.errors import HorolabError
from horolab.sweep import DaskExecutor, LocalExecutor, sweep

SETS = ["integration.dt_s=2e-4", "integration.transient_periods=2"]
FAST = [a for s in SETS for a in ("--set", s)]
GRID = ["pendulum.quality_factor=1000,4000", "escapement.torque_Nm=0.001:0.003:3"]
PERIODS = 6
SEED = 20240
SUMMARY_FLOATS = ("mean_period_s", "std_period_s", "accuracy_N", "entropy_per_period_J_per_K")


@pytest.fixture(scope="module")
def base():
    return resolve_config("fig5", None, SETS)


@pytest.fixture(scope="module")
def reference(base):
    """The in-process sweep (workers=1): the baseline the others must equal bitwise."""
    return sweep(base, GRID, PERIODS, SEED, repeats=2, executor=LocalExecutor(1))


@pytest.fixture(scope="module")
def pool():
    with LocalExecutor(2) as ex:
        yield ex


@pytest.fixture(scope="module")
def dask_address():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


def same(a, b) -> bool:
    """Equal values, NaN equal to NaN, floats compared bitwise."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def assert_same_rows(rows_a, rows_b):
    assert len(rows_a) == len(rows_b)
    for ra, rb in zip(rows_a, rows_b, strict=True):
        assert ra.keys() == rb.keys()
        for k in ra:
            assert same(ra[k], rb[k]), (k, ra[k], rb[k])


def test_reference_table_shape(reference):
    rows = reference.rows()
    assert len(rows) == 12 and reference.computed == 12 and reference.reused == 0
    assert [(r["point"], r["repeat"]) for r in rows] == [(i, j) for i in range(6) for j in (0, 1)]
    cols = list(rows[0])
    assert cols[:4] == ["point", "repeat", "pendulum.quality_factor", "escapement.torque_Nm"]
    for c in ("config_json", "seed_entropy", "seed_spawn_key", *SUMMARY_FLOATS, "completed"):
        assert c in cols
    assert all(r["completed"] for r in rows)
    assert reference.columns["accuracy_N"].dtype == np.float64
    table = reference.to_table()
    assert table.num_rows == 12 and table.column_names == cols
    # different seeds give different results: the repeats are not copies
    assert rows[0]["std_period_s"] != rows[1]["std_period_s"]


def test_equal_to_single_simulate_calls(reference, base):
    n_points = reference.plan.n_points
    runs = [c.spawn(2) for c in np.random.SeedSequence(SEED).spawn(n_points)]
    for row in reference.rows():
        i, r = row["point"], row["repeat"]
        # the point's clock is the one `simulate --set <grid values>` builds
        cfg = base
        for key in reference.plan.keys:
            cfg = apply_set(cfg, f"{key}={row[key]!r}")
        clock = clock_from_config(cfg)
        assert clock == clock_from_config(json.loads(row["config_json"]))
        single = simulate(clock, PERIODS, seed=runs[i][r])
        for k, v in single.summary.items():
            assert same(v, row[k]), (i, r, k)
        assert row["seed_entropy"] == SEED and row["seed_spawn_key"] == (i, r)


def test_two_local_processes_equal_in_process(reference, base, pool):
    result = sweep(base, GRID, PERIODS, SEED, repeats=2, executor=pool)
    assert_same_rows(result.rows(), reference.rows())


def test_dask_cluster_equals_local(reference, base, dask_address):
    with DaskExecutor(dask_address) as ex:
        result = sweep(base, GRID, PERIODS, SEED, repeats=2, executor=ex)
        pids = ex.warm_up()
    assert len(set(pids)) == 2  # two worker processes really ran
    assert_same_rows(result.rows(), reference.rows())


def test_cli_local_and_dask_write_identical_tables(tmp_path, dask_address, capsys):
    args = ["sweep", "--preset", "fig5", *FAST, "--periods", str(PERIODS), "--seed", "5"]
    for g in GRID:
        args += ["--grid", g]
    outs = {}
    for name, extra in [
        ("one", ["--workers", "1"]),
        ("two", ["--workers", "2"]),
        ("dask", ["--scheduler", dask_address]),
    ]:
        out = tmp_path / f"{name}.parquet"
        assert main([*args, *extra, "--out", str(out), "--json"]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert doc["seed"] == 5 and len(doc["runs"]) == 6 and doc["computed"] == 6
        outs[name] = pq.read_table(out)
        meta = json.loads((tmp_path / f"{name}.parquet.json").read_text())
        assert meta["seed"] == 5 and meta["periods"] == PERIODS
        assert meta["grid"]["escapement.torque_Nm"] == [0.001, 0.002, 0.003]
        assert meta["base_config"]["integration"]["dt_s"] == 2e-4
        assert b"horolab.sweep" in outs[name].schema.metadata
        assert not (tmp_path / f"{name}.parquet.journal").exists()
    assert outs["one"].equals(outs["two"]) and outs["one"].equals(outs["dask"])


def test_cli_prints_a_table(capsys):
    args = ["sweep", "--preset", "fig5", *FAST, "--periods", "4", "--seed", "1", "--workers", "1"]
    assert main([*args, "--grid", "pendulum.quality_factor=1000,4000"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("horolab sweep — 2 points")
    assert "pendulum.quality_factor" in out[1] and "accuracy_N" in out[1]
    assert len(out) == 4


def test_unreachable_scheduler_is_one_line(base):
    with pytest.raises(HorolabError, match="cannot reach the Dask scheduler") as info:
        sweep(base, GRID, 4, 1, executor=DaskExecutor("tcp://127.0.0.1:9", timeout_s=0.5))
    assert "\n" not in str(info.value)


def test_any_object_with_map_works(reference, base):
    class Builtin:
        def map(self, fn, items):
            return map(fn, items)

    result = sweep(base, GRID, PERIODS, SEED, repeats=2, executor=Builtin())
    assert_same_rows(result.rows(), reference.rows())


def test_fit_twins_identical_on_dask_and_local_processes(base, pool, dask_address):
    """A fit's twins through local processes or a Dask cluster: the same numbers."""
    from horolab.config import clock_from_config
    from horolab.fit import fit, linear_period_model

    periods = linear_period_model(clock_from_config(base)).simulate(120, np.random.default_rng(3))
    kw = {"seed": 5, "twins": 4, "steps": 20, "batches": 2}
    here = fit(periods, base, **kw)
    with DaskExecutor(dask_address) as ex:
        on_dask = fit(periods, base, executor=ex, **kw)
    in_pool = fit(periods, base, executor=pool, **kw)
    for other in (on_dask, in_pool):
        assert other.statistics == here.statistics
        assert other.parameters == here.parameters
