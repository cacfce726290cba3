"""Sweep grids and plans: parsing, the Cartesian product, seeds, and bad grids failing early."""

from __future__ import annotations

import numpy as np
import pytest

from horolab import load_preset
from horolab.cli import main
from horolab.config import resolve_config
from horolab.errors import HorolabError
from horolab.sweep import GridAxis, LocalExecutor, make_plan, parse_grid
from horolab.sweep import worker as sweep_worker

FAST = ["--set", "integration.dt_s=2e-4", "--set", "integration.transient_periods=2"]


def base():
    return resolve_config("fig5", None, [a for a in FAST if a != "--set"])


def test_range_includes_both_ends_evenly_spaced():
    axis = parse_grid("escapement.torque_Nm=0.0005:0.01:40")
    v = np.array(axis.values)
    assert axis.key == "escapement.torque_Nm" and len(v) == 40
    assert v[0] == 0.0005 and v[-1] == 0.01
    np.testing.assert_allclose(np.diff(v), (0.01 - 0.0005) / 39, rtol=1e-12)
    assert all(type(x) is float for x in axis.values)


def test_range_types_and_single_value():
    assert parse_grid("integration.transient_periods=2:10:5").values == (2, 4, 6, 8, 10)
    assert parse_grid("pendulum.mass_kg=0:1:3").values == (0.0, 0.5, 1.0)
    assert parse_grid("pendulum.mass_kg=2:2:1").values == (2,)
    assert parse_grid("pendulum.mass_kg=3:1:3").values == (3, 2, 1)  # descending is fine


def test_comma_lists_numbers_and_strings():
    assert parse_grid("pendulum.quality_factor=1000,4000").values == (1000, 4000)
    assert parse_grid("pendulum.quality_factor= 1e3 , 2.5e3").values == (1000.0, 2500.0)
    kinds = parse_grid("escapement.kind=grasshopper,chronometer")
    assert kinds.values == ("grasshopper", "chronometer")
    assert parse_grid('noise.kind="white"').values == ("white",)


def test_product_first_axis_slowest_and_values_as_configured():
    plan = make_plan(
        base(),
        ["pendulum.quality_factor=1000,4000", "escapement.torque_Nm=0.001:0.003:3"],
        periods=5,
        seed=1,
        repeats=2,
    )
    assert plan.n_points == 6 and len(plan.points) == 12
    got = [(p.index, p.repeat, p.values) for p in plan.points[:4]]
    assert got == [
        (0, 0, (("pendulum.quality_factor", 1000.0), ("escapement.torque_Nm", 0.001))),
        (0, 1, (("pendulum.quality_factor", 1000.0), ("escapement.torque_Nm", 0.001))),
        (1, 0, (("pendulum.quality_factor", 1000.0), ("escapement.torque_Nm", 0.002))),
        (1, 1, (("pendulum.quality_factor", 1000.0), ("escapement.torque_Nm", 0.002))),
    ]
    last = plan.points[-1]
    assert last.config["pendulum"]["quality_factor"] == 4000.0
    assert last.config["escapement"]["torque_Nm"] == 0.003
    assert isinstance(plan.points[0].values[0][1], float)  # 1000 given, float key
    # the rest of the configuration is the base one, in full
    assert last.config["integration"]["dt_s"] == 2e-4
    assert last.config["integration"]["scheme"] == "verlet"


def test_mapping_grid_and_kind_switch():
    plan = make_plan(
        base(),
        {"escapement.kind": ["grasshopper", "chronometer"], "escapement.torque_Nm": [0.002]},
        periods=5,
        seed=1,
    )
    kinds = [p.config["escapement"]["kind"] for p in plan.points]
    assert kinds == ["grasshopper", "chronometer"]
    assert "alpha_r_rad" not in plan.points[1].config["escapement"]


def test_no_grid_is_one_point():
    plan = make_plan(base(), [], periods=5, seed=1, repeats=3)
    assert plan.n_points == 1 and [p.repeat for p in plan.points] == [0, 1, 2]


def test_seeds_are_spawned_per_point_and_repeat():
    grid = ["pendulum.quality_factor=1000,4000", "escapement.torque_Nm=0.001:0.003:3"]
    plan = make_plan(base(), grid, periods=5, seed=123, repeats=2)
    runs = [c.spawn(2) for c in np.random.SeedSequence(123).spawn(plan.n_points)]
    for p in plan.points:
        expect = runs[p.index][p.repeat]
        ss = p.seed_sequence()
        assert (ss.entropy, ss.spawn_key) == (expect.entropy, expect.spawn_key)
        assert np.array_equal(ss.generate_state(4), expect.generate_state(4))
    # a point's seed depends on (seed, point, repeat) only: not on grid size or repeats
    bigger = make_plan(base(), [grid[0], "escapement.torque_Nm=0.001:0.003:5"], 5, 123, 4)
    assert bigger.points[0].seed_spawn_key == plan.points[0].seed_spawn_key == (0, 0)
    assert bigger.points[0].seed_entropy == 123
    assert len({p.seed_spawn_key for p in plan.points}) == len(plan.points)


def test_fresh_seed_is_recorded_and_fits_int64():
    plan = make_plan(base(), [], periods=5, seed=None)
    assert not plan.seed_given and 0 <= plan.seed < 2**63
    with pytest.raises(HorolabError, match="seed"):
        make_plan(base(), [], periods=5, seed=2**63)


def test_identity_changes_with_what_changes_results():
    grid = ["pendulum.quality_factor=1000,4000"]
    a = make_plan(base(), grid, periods=5, seed=1)
    assert a.identity() == make_plan(base(), grid, periods=5, seed=2).identity()
    assert a.identity() != make_plan(base(), grid, periods=6, seed=1).identity()
    assert a.identity() != make_plan(base(), ["pendulum.quality_factor=1000,4001"], 5, 1).identity()
    other = dict(base(), noise={"kind": "white", "std_Nm": 0.002})
    assert a.identity() != make_plan(other, grid, periods=5, seed=1).identity()


@pytest.mark.parametrize(
    "grid, message",
    [
        ("escapement.nope=1,2", "no escapement kind has a key 'nope'"),
        ("pendulum.colour=1,2", "pendulum has no key 'colour'"),
        ("foo.bar=1", "unknown section 'foo'"),
        ("quality_factor=1000", "section.key"),
        ("pendulum.quality_factor", "expected KEY="),
        ("escapement.torque_Nm=0.001:0.01:0", "empty range"),
        ("escapement.torque_Nm=0.001:0.01:-3", "empty range"),
        ("escapement.torque_Nm=0.001:0.01", "start:stop:count"),
        ("escapement.torque_Nm=0.001:0.01:4:5", "start:stop:count"),
        ("escapement.torque_Nm=0.001:0.01:2.5", "whole number"),
        ("escapement.torque_Nm=x:0.01:3", "start 'x' is not a number"),
        ("escapement.torque_Nm=0.001:y:3", "stop 'y' is not a number"),
        ("escapement.torque_Nm=0.001:0.01:1", "count 1 cannot include both ends"),
        ("pendulum.quality_factor=1000,abc", "must be a number"),
        ("pendulum.quality_factor=1000,-5", "must be > 0"),
        ("pendulum.length_m=", "no values"),
        ("pendulum.length_m=1,,2", "empty value"),
        ("escapement.kind=grasshopper,anchor", "must be one of"),
        ("escapement.half_width_rad=0.01,0.02", "has no key 'half_width_rad'"),
    ],
)
def test_bad_grid_fails_with_one_line_before_any_work(grid, message, monkeypatch, capsys):
    def no_work(*_a, **_k):
        raise AssertionError("work started for a bad grid")

    monkeypatch.setattr(sweep_worker, "run_point", no_work)
    monkeypatch.setattr(sweep_worker, "run_points", no_work)
    monkeypatch.setattr(LocalExecutor, "map", no_work)
    args = ["sweep", "--preset", "fig5", *FAST, "--periods", "5", "--grid", grid]
    assert main([*args, "--grid", "pendulum.mass_kg=1,2"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("horolab: error: ")
    assert message in lines[0] and "--grid" in lines[0]


def test_bad_combinations_fail_before_work(monkeypatch, capsys):
    monkeypatch.setattr(LocalExecutor, "map", lambda *a: pytest.fail("work started"))
    cases = [
        # an alpha_r grid for a kind that has no alpha_r
        (["escapement.kind=grasshopper,chronometer", "escapement.alpha_r_rad=0.05,0.1"], "chrono"),
        # a key set first and then dropped by a later kind switch
        (["escapement.alpha_r_rad=0.05,0.1", "escapement.kind=chronometer"], "give the kind first"),
        (["pendulum.mass_kg=1,2", "pendulum.mass_kg=3"], "already in the grid"),
    ]
    for grids, message in cases:
        args = ["sweep", "--preset", "fig5", *FAST, "--periods", "5"]
        for g in grids:
            args += ["--grid", g]
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err


def test_other_bad_options_fail_with_one_line(tmp_path, capsys):
    common = ["sweep", "--preset", "fig5", *FAST, "--grid", "pendulum.mass_kg=1,2"]
    for extra, message in [
        (["--periods", "1"], "--periods"),
        (["--repeats", "0"], "--repeats"),
        (["--workers", "0"], "--workers"),
        (["--seed", "-1"], "seed"),
        (["--out", str(tmp_path / "x.csv")], "Parquet"),
        (["--out", str(tmp_path / "nofolder" / "x.parquet")], "does not exist"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "not allowed with"),
    ]:
        assert main([*common, *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err


def test_axis_needs_values():
    with pytest.raises(HorolabError, match="no values"):
        GridAxis("pendulum.mass_kg", ())
    assert load_preset("fig5")  # the base used above exists


def test_the_cli_makes_its_plan_once(monkeypatch, capsys):
    """``horolab sweep`` makes the plan before any work (a bad grid fails at once) and
    runs that plan: it is not made a second time, and its seed is the one reported."""
    import horolab.sweep as sweep_pkg
    from horolab.sweep import api

    made = []

    def counted(*args, **kwargs):
        made.append(make_plan(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(sweep_pkg, "make_plan", counted)
    monkeypatch.setattr(api, "make_plan", counted)
    args = ["sweep", "--preset", "fig5", *FAST, "--periods", "3", "--json"]
    assert main([*args, "--grid", "pendulum.quality_factor=1000,2000"]) == 0
    assert len(made) == 1
    assert f'"seed": {made[0].seed}' in capsys.readouterr().out
