"""``horolab warm-up`` in worker processes: each group of steps in one worker, in turn;
every step reported once as it finishes; then every step again here, as a check that
names the steps that had to compile again."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from horolab import warm_up as W

#: where the fake steps leave their marks (set by the tests; the workers inherit it)
_MARKS = "HOROLAB_TEST_WARM_UP_MARKS"


def _mark(label: str) -> None:
    """A fake step: a line (label, process, time) in the marks file; the step labelled
    "slow here" takes longer than a load in the parent process (it "compiles again")."""
    with open(os.environ[_MARKS], "a") as f:
        f.write(f"{label}\t{os.getpid()}\t{time.monotonic()}\n")
    if label == "slow here" and os.getpid() == int(os.environ[_MARKS + "_PARENT"]):
        time.sleep(W.COMPILED_S + 0.2)
    elif label[0] == "a" and os.getpid() != int(os.environ[_MARKS + "_PARENT"]):
        time.sleep(0.4)  # group a takes a while in its worker


def fake_steps() -> list[W.Step]:
    """Seven fake steps: a group of three, one of two, two alone (module-level, so that
    the workers can import it)."""
    plan = [("a1", "a"), ("b1", "b"), ("a2", "a"), ("c", ""), ("a3", "a"), ("b2", "b")]
    plan.append(("slow here", ""))
    return [W.Step(label, lambda label=label: _mark(label), group) for label, group in plan]


def _marks(path: Path) -> list[tuple[str, int, float]]:
    rows = [line.split("\t") for line in path.read_text().splitlines()]
    return [(label, int(pid), float(t)) for label, pid, t in rows]


def test_groups_hold_every_step_once_the_largest_first():
    todo = fake_steps()
    parts = W.groups(todo)
    assert sorted(i for part in parts for i in part) == list(range(len(todo)))
    assert [[todo[i].label for i in part] for part in parts[:2]] == [
        ["a1", "a2", "a3"],
        ["b1", "b2"],
    ]
    assert [len(p) for p in parts] == sorted((len(p) for p in parts), reverse=True)


def test_the_real_steps_of_one_escapement_code_share_a_group():
    """The fixed scheme's steps of one escapement code (which share its dynamics
    loops) form one group, one step per noise kind; so do the event scheme's lanes."""
    todo = W.steps()
    parts = W.groups(todo)
    assert sorted(i for part in parts for i in part) == list(range(len(todo)))
    fixed = [[todo[i].label for i in p] for p in parts if todo[p[0]].group.startswith("fixed ")]
    assert len(fixed) == len(W._escapements())
    for labels in fixed:
        assert len(labels) == len(W._NOISES)
        assert len({label.rsplit(",", 1)[0] for label in labels}) == 1
    lanes = [p for p in parts if todo[p[0]].group == "event lanes"]
    assert len(lanes) == 1 and len(lanes[0]) == len(W._escapements())


def test_workers_run_each_group_in_turn_then_the_check_runs_here(tmp_path, monkeypatch):
    marks = tmp_path / "marks.tsv"
    monkeypatch.setenv(_MARKS, str(marks))
    monkeypatch.setenv(_MARKS + "_PARENT", str(os.getpid()))
    items = []
    for item in W.warm_up(2, source=fake_steps):
        items.append(item)
        if not isinstance(item, W.Check) and item[2] == "a1":
            # reported as it finished: its group's last step has not started yet
            assert "a3" not in [r[0] for r in _marks(marks)]
    *reported, check = items
    assert isinstance(check, W.Check)
    assert check.compiled == ("slow here",)
    assert [r[0] for r in reported] == list(range(1, 8))  # each step once, counted up
    assert sorted(r[2] for r in reported) == sorted(s.label for s in fake_steps())
    rows = _marks(marks)
    here = [r for r in rows if r[1] == os.getpid()]
    away = [r for r in rows if r[1] != os.getpid()]
    assert [r[0] for r in here] == [s.label for s in fake_steps()]  # the check, in order
    assert sorted(r[0] for r in away) == sorted(s.label for s in fake_steps())
    assert len({r[1] for r in away}) == 2  # two workers
    for group in (["a1", "a2", "a3"], ["b1", "b2"]):
        mine = [r for r in away if r[0] in group]
        assert len({r[1] for r in mine}) == 1  # one worker
        assert [r[0] for r in sorted(mine, key=lambda r: r[2])] == group  # in turn
    assert max(r[2] for r in away) < min(r[2] for r in here)  # the check comes after


def test_one_worker_runs_every_step_here_without_a_check(tmp_path, monkeypatch):
    marks = tmp_path / "marks.tsv"
    monkeypatch.setenv(_MARKS, str(marks))
    monkeypatch.setenv(_MARKS + "_PARENT", "0")
    items = list(W.warm_up(1, source=fake_steps))
    assert not any(isinstance(item, W.Check) for item in items)
    assert [item[2] for item in items] == [s.label for s in fake_steps()]
    assert {r[1] for r in _marks(marks)} == {os.getpid()}


def test_a_failing_step_fails_the_warm_up(tmp_path, monkeypatch):
    monkeypatch.delenv(_MARKS, raising=False)  # the fake steps cannot write: they raise
    with pytest.raises(KeyError):
        list(W.warm_up(2, source=fake_steps))
