"""The small utilities every layer shares: one validator family (name, value), one seed
family, one atomic write, one result base, and the layers they sit in."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from horolab.errors import HorolabError
from horolab.io import atomic_path, atomic_write_bytes
from horolab.results import Result, internal
from horolab.seeds import SEED_LIMIT, check_seed, fresh_seed, seed_sequence
from horolab.validate import finite_series, integer, optional, period_series, positive


def test_validators_take_the_name_first_and_return_the_value():
    assert positive("x", 2) == 2.0
    assert optional(positive, "x", None) is None
    assert integer("n", 3.0) == 3
    with pytest.raises(HorolabError, match=r"n = 3.0 must be an integer"):
        integer("n", 3.0, whole_floats=False)
    np.testing.assert_array_equal(finite_series("t", [1, 2]), [1.0, 2.0])
    with pytest.raises(HorolabError, match="periods_s: 1 period"):
        period_series("periods_s", [1.0, -1.0])
    with pytest.raises(HorolabError, match="t: 1 value"):
        finite_series("t", [1.0, np.nan])


@pytest.mark.parametrize("bad", [-1, SEED_LIMIT, 1.0, True, "3"])
def test_a_seed_is_an_integer_in_0_to_2_63(bad):
    with pytest.raises(HorolabError, match=r"^--seed = "):
        check_seed("--seed", bad)


def test_fresh_seeds_are_63_bit_and_recorded_as_ints():
    assert check_seed("--seed", None) is None
    assert all(0 <= fresh_seed() < SEED_LIMIT for _ in range(100))
    ss = seed_sequence(None)
    assert isinstance(ss.entropy, int) and 0 <= ss.entropy < SEED_LIMIT
    assert seed_sequence(5).entropy == 5
    assert seed_sequence(ss) is ss


def test_the_gas_draws_its_fresh_seed_from_the_same_helper():
    from horolab.gas.run import seed_from

    assert 0 <= seed_from(None) < SEED_LIMIT
    with pytest.raises(HorolabError, match="seed = -1"):
        seed_from(-1)


def test_atomic_write_replaces_whole_or_not_at_all(tmp_path):
    target = tmp_path / "out.bin"
    atomic_write_bytes(target, b"one")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("the writer failed")
    assert target.read_bytes() == b"one"
    assert os.listdir(tmp_path) == ["out.bin"]  # no temporary file left behind
    atomic_write_bytes(target, b"two", force=True)
    assert target.read_bytes() == b"two"
    mask = os.umask(0)
    os.umask(mask)
    assert Path(target).stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0o600


def test_result_base_leaves_internal_fields_out_and_makes_plain_data():
    @dataclasses.dataclass(frozen=True)
    class Inner(Result):
        value: np.float64

    @dataclasses.dataclass(frozen=True)
    class Outer(Result):
        inner: Inner
        values: np.ndarray
        big: np.ndarray = internal(default=None)

    d = Outer(Inner(np.float64(1.5)), np.arange(2), np.zeros(10)).to_dict()
    assert d == {"inner": {"value": 1.5}, "values": [0, 1]}
    assert type(d["inner"]["value"]) is float


def test_no_module_imports_the_package_root():
    """The root re-exports; every layer below it imports leaf modules (the version from
    horolab._version), so that no import chain runs through horolab/__init__.py."""
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph("horolab")
    assert graph.find_modules_that_directly_import("horolab") == set()


def test_progress_bar_draws_only_when_enabled(capsys):
    from horolab.progress import progress_bar

    with progress_bar(10, "work", " items", enabled=False, initial=2) as bar:
        bar.update(3)
    assert bar.disable and bar.n == 5 and capsys.readouterr().err == ""
    with progress_bar(10, "work", " items", enabled=True) as bar:
        drawn = not bar.disable
        bar.update(10)
    assert drawn
    err = capsys.readouterr().err
    assert "work" in err and "10/10" in err
