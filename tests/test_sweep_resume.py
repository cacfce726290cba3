"""Interrupted sweeps resume: nothing lost, nothing computed twice; guards on the journal."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from horolab.cli import main
from horolab.config import resolve_config
from horolab.errors import HorolabError
from horolab.sweep import LocalExecutor, make_plan, sweep
from horolab.sweep import worker as sweep_worker
from horolab.sweep.store import Journal, journal_path

SETS = ["integration.dt_s=2e-4", "integration.transient_periods=2"]
FAST = [a for s in SETS for a in ("--set", s)]
GRID = ["pendulum.quality_factor=1000,4000", "escapement.torque_Nm=0.001:0.003:3"]


@pytest.fixture(scope="module")
def base():
    return resolve_config("fig5", None, SETS)


class Interrupted(LocalExecutor):
    """In-process executor that is "killed" (KeyboardInterrupt) after ``k`` batches."""

    def __init__(self, k):
        super().__init__(1)
        self.k = k

    def map(self, fn, items):
        for n, item in enumerate(items):
            if n == self.k:
                raise KeyboardInterrupt
            yield fn(item)


class Counting(LocalExecutor):
    """In-process executor that records which runs it computed."""

    def __init__(self):
        super().__init__(1)
        self.computed = []

    def map(self, fn, batches):
        for batch in batches:
            self.computed.extend((p.index, p.repeat) for p in batch)
            yield fn(batch)


def rows_by_run(table):
    d = table.to_pydict()
    return [{k: d[k][i] for k in d} for i in range(table.num_rows)]


def test_interrupted_sweep_resumes_without_repeating(tmp_path, base):
    full = sweep(base, GRID, 5, 7, repeats=2, executor=LocalExecutor(1))
    out = tmp_path / "s.parquet"
    with pytest.raises(KeyboardInterrupt):
        # interrupted after the first of two batches of six runs
        sweep(base, GRID, 5, 7, repeats=2, executor=Interrupted(1), out=out, batch=6)
    assert not out.exists()
    journal = journal_path(out)
    lines = journal.read_text().splitlines()
    assert len(lines) == 1 + 6  # header + the six finished runs
    assert json.loads(lines[0])["seed"] == 7
    counter = Counting()
    resumed = sweep(base, GRID, 5, 7, repeats=2, executor=counter, out=out)
    done_before = {(json.loads(x)["point"], json.loads(x)["repeat"]) for x in lines[1:]}
    assert len(counter.computed) == 12 - 6
    assert not done_before & set(counter.computed)
    assert resumed.reused == 6 and resumed.computed == 6
    assert not journal.exists() and out.exists()
    table = pq.read_table(out)
    points, repeats = table.column("point").to_pylist(), table.column("repeat").to_pylist()
    runs = list(zip(points, repeats, strict=True))
    assert sorted(runs) == runs and len(set(runs)) == len(runs) == 12
    assert table.equals(full.to_table())  # bitwise the uninterrupted sweep


def test_cli_resume_after_interrupt(tmp_path, monkeypatch, capsys):
    out = tmp_path / "c.parquet"
    args = ["sweep", "--preset", "fig5", *FAST, "--periods", "5", "--seed", "3", "--workers", "1"]
    args += ["--grid", GRID[1], "--repeats", "2", "--out", str(out), "--batch", "2"]
    real = sweep_worker.run_points
    calls = []

    def dies_after_one_batch(points):
        if calls:
            raise KeyboardInterrupt
        calls.extend((p.index, p.repeat) for p in points)
        return real(points)

    monkeypatch.setattr(sweep_worker, "run_points", dies_after_one_batch)
    assert main(args) == 130
    assert "rerun the same command to resume" in capsys.readouterr().err
    first = list(calls)
    assert 1 <= len(first) < 6

    def counted(points):
        calls.extend((p.index, p.repeat) for p in points)
        return real(points)

    monkeypatch.setattr(sweep_worker, "run_points", counted)
    assert main(args) == 0
    assert f"{len(first)} runs resumed" in capsys.readouterr().out
    assert len(calls) == 6 and len(set(calls)) == 6 and set(first).isdisjoint(calls[len(first) :])
    # finished, the same command refuses to overwrite; --force recomputes
    assert main(args) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0


def test_killed_process_loses_nothing_and_repeats_nothing(tmp_path, base):
    """SIGKILL a real `horolab sweep` mid-way; rerun; every run exactly once."""
    out = tmp_path / "k.parquet"
    grid = ["escapement.torque_Nm=0.001:0.004:16"]
    periods = 150
    cmd = [sys.executable, "-m", "horolab", "sweep", "--preset", "fig5", *FAST]
    cmd += ["--grid", grid[0], "--periods", str(periods), "--seed", "11", "--workers", "1"]
    cmd += ["--out", str(out), "--batch", "2"]
    journal = journal_path(out)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.exists() and journal.read_bytes().count(b"\n") >= 1 + 3:
                break
            time.sleep(0.01)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert not out.exists()
    text = journal.read_bytes()
    done = [json.loads(x) for x in text.splitlines()[1:] if x.endswith(b"}")]
    assert 3 <= len(done) < 16
    with open(journal, "ab") as fh:  # as if the kill had cut a line short
        fh.write(b'{"point": 15, "repeat": 0, "seed_ent')
    counter = Counting()
    resumed = sweep(base, grid, periods, 11, executor=counter, out=out)
    finished = {(r["point"], r["repeat"]) for r in done}
    assert set(counter.computed).isdisjoint(finished)
    assert len(counter.computed) + len(finished) == 16 == len(resumed)
    table = pq.read_table(out)
    assert table.column("point").to_pylist() == list(range(16))
    # what the killed process computed equals a fresh computation of the same runs
    fresh = {r["point"]: r for r in rows_by_run(table)}
    for r in done:
        assert r["summary"]["std_period_s"] == fresh[r["point"]]["std_period_s"]


def test_journal_of_another_sweep_is_refused(tmp_path, base, capsys):
    out = tmp_path / "j.parquet"
    with pytest.raises(KeyboardInterrupt):
        sweep(base, GRID, 5, 1, executor=Interrupted(1), out=out, batch=3)
    args = ["sweep", "--preset", "fig5", *FAST, "--workers", "1", "--out", str(out)]
    args += ["--grid", GRID[0], "--grid", GRID[1]]
    for extra, message in [
        (["--periods", "6", "--seed", "1"], "belongs to another sweep"),
        (["--periods", "5", "--seed", "2"], "was started with --seed 1"),
    ]:
        assert main([*args, *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0]
    # other settings: --force starts over
    assert main([*args, "--periods", "6", "--seed", "2", "--force", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["computed"] == 6 and doc["resumed"] == 0 and doc["seed"] == 2


def test_resume_without_seed_adopts_the_journals(tmp_path, base):
    out = tmp_path / "n.parquet"
    with pytest.raises(KeyboardInterrupt):
        sweep(base, GRID, 5, None, executor=Interrupted(1), out=out, batch=3)
    seed = json.loads(journal_path(out).read_text().splitlines()[0])["seed"]
    result = sweep(base, GRID, 5, None, executor=Counting(), out=out)
    assert result.seed == seed and result.reused == 3 and result.computed == 3
    assert set(pq.read_table(out).column("seed_entropy").to_pylist()) == {seed}


def test_journal_is_locked(tmp_path, base):
    plan = make_plan(base, GRID, 5, 1)
    path = tmp_path / "x.parquet.journal"
    first = Journal(path)
    first.open(plan, force=False)
    try:
        with pytest.raises(HorolabError, match="another horolab sweep"):
            Journal(path).open(plan, force=False)
    finally:
        first.close()


def test_damaged_journal_line_is_an_error(tmp_path, base):
    out = tmp_path / "d.parquet"
    with pytest.raises(KeyboardInterrupt):
        sweep(base, GRID, 5, 1, executor=Interrupted(1), out=out, batch=3)
    journal = journal_path(out)
    lines = journal.read_text().splitlines(keepends=True)
    lines[1] = "garbage\n"
    journal.write_text("".join(lines))
    with pytest.raises(HorolabError, match="line 2 is damaged"):
        sweep(base, GRID, 5, 1, executor=Counting(), out=out)
