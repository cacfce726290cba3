"""Compiling ahead: a child process compiles a kernel into numba's cache while this one
compiles another, and this process then loads it rather than compiling it again."""

from __future__ import annotations

import importlib
import os
import sys
import textwrap

import numba.core.event as ev
import pytest

from horolab import Clock, GrasshopperEscapement, Integration, Pendulum, WhiteNoise
from horolab.engine import ahead as A
from horolab.engine import lanes as L
from horolab.engine.ensemble import compile_fixed
from horolab.model import escapements as E
from horolab.model.noise import NOISE_GAUSSIAN
from horolab.simulate import simulate_ensemble

_TOY = """
from numba import njit


@njit(cache=True)
def first(x):
    return x - 1.0


@njit(cache=True)
def kernel(x):
    return 2.0 * x + {salt}


def compile_kernel(x):
    kernel(x)
"""


@pytest.fixture
def toy(tmp_path, monkeypatch, request):
    """A module of two cached functions, new to numba's cache (a name and a body of
    their own per test), importable here and in a child process."""
    name = f"_horolab_toy_{request.node.name.replace('[', '_').replace(']', '')}"
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(_TOY.format(salt=id(tmp_path))))
    monkeypatch.syspath_prepend(str(tmp_path))
    path = os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")]))
    monkeypatch.setenv("PYTHONPATH", path)
    monkeypatch.setattr(A, "_cores", lambda: 2)
    monkeypatch.delenv(A.ENV, raising=False)
    yield importlib.import_module(name)
    sys.modules.pop(name, None)


def test_is_cached_sees_a_functions_machine_code_on_disk(toy):
    assert not A.is_cached(toy.kernel)
    toy.kernel(1.0)
    assert A.is_cached(toy.kernel)
    assert not A.is_cached(toy.first)


def test_a_kernel_compiled_ahead_is_loaded_here(toy):
    """The child compiles the kernel; the wait looks like its compilation to numba's
    listeners (the first-run notice); the first call here is a cache hit."""
    early = A.start(toy.kernel, toy.first, toy.compile_kernel, 3.0)
    assert early is not None
    with ev.install_recorder("numba:compile") as rec:
        assert early.wait()
    assert [e.data["dispatcher"] for _, e in rec.buffer if e.is_start] == [toy.kernel]
    assert A.is_cached(toy.kernel)
    assert toy.kernel(1.0) == toy.kernel.py_func(1.0)
    assert sum(toy.kernel.stats.cache_hits.values()) == 1
    assert not toy.kernel.stats.cache_misses


def test_the_engines_kernels_are_cached_for_these_sources_only(monkeypatch):
    """A cache entry counts only with the key this process would look up: after an
    edit of the engine (another sources hash), its kernels are not cached."""
    import horolab.engine._cache_key as CK
    import horolab.engine.ensemble as ENS

    simulate_ensemble([_relay()], periods=2, seeds=[0])  # the limit-cycle search ran
    assert A.is_cached(ENS._events_each)
    monkeypatch.setattr(CK, "sources_hash", lambda: "another version of the sources")
    assert not A.is_cached(ENS._events_each)


def test_a_run_that_cannot_be_sent_starts_nothing(toy):
    """Arguments that do not pickle: no child is left, and the kernel is not cached (this
    process compiles it itself)."""
    assert A.start(toy.kernel, toy.first, toy.compile_kernel, lambda: None) is None
    assert not A.is_cached(toy.kernel)


def test_nothing_is_started_where_it_would_not_help(toy, monkeypatch):
    args = toy.kernel, toy.first, toy.compile_kernel, 3.0
    monkeypatch.setenv(A.ENV, "0")  # turned off
    assert A.start(*args) is None
    monkeypatch.delenv(A.ENV)
    monkeypatch.setattr(A, "_cores", lambda: 1)  # one core: nothing to run beside
    assert A.start(*args) is None
    monkeypatch.setattr(A, "_cores", lambda: 2)
    toy.kernel(1.0)  # the kernel is cached already
    assert A.start(*args) is None
    toy.first(1.0)  # and so is the one this process compiles first: no wait to fill
    assert A.start(*args) is None


def _relay(**integration) -> Clock:
    return Clock(
        Pendulum(quality_factor=300.0),
        GrasshopperEscapement(0.01, 0.05),
        WhiteNoise(std_Nm=1e-3),
        Integration(dt_s=2e-4, transient_periods=2, **integration),
    )


@pytest.mark.parametrize("n", [1, 2])
def test_the_childs_run_calls_the_kernel_a_run_of_such_clocks_calls(monkeypatch, n):
    """compile_fixed (what the child runs) calls the fixed-scheme kernel with the very
    signature that a run of such clocks calls: the run adds no other."""
    monkeypatch.setattr(L, "_KERNELS", {})  # fresh dispatchers: none called yet
    clock = _relay()
    compile_fixed(clock, n)
    k = L.kernels(E.RELAY, NOISE_GAUSSIAN)
    kernel = k.lanes if n > 1 else k.one
    (sig,) = kernel.signatures
    simulate_ensemble([clock] * (3 * n - 2), periods=3, seeds=list(range(3 * n - 2)))
    assert kernel.signatures == [sig]


@pytest.mark.parametrize("m", [1, 5])
def test_a_run_waits_for_its_kernel_after_the_limit_cycle_search(monkeypatch, m):
    """The wiring in the ensemble driver: the child is started before the limit-cycle
    search, for the kernel the run calls, and waited for after it, before that kernel's
    first call; for the lanes, their event pass compiles here meanwhile, before the
    search; clocks that start from a given amplitude start none."""
    import horolab.engine.ensemble as ENS

    log = []

    class Early:
        def wait(self):
            log.append("wait")
            return True

    def start(kernel, first, run, *args):
        log.append(("start", kernel, first, run, args[1]))
        return Early()

    limits = ENS._limits

    def logged_limits(*a):
        log.append("search")
        return limits(*a)

    def logged(fn):
        def call(*a):
            log.append("kernel")
            return fn(*a)

        return call

    monkeypatch.setattr(A, "start", start)
    monkeypatch.setattr(L, "compile_event_pass", lambda code: log.append(("event pass", code)))
    monkeypatch.setattr(ENS, "_limits", logged_limits)
    monkeypatch.setattr(L, "integrate_lanes", logged(L.integrate_lanes))
    monkeypatch.setattr(L, "integrate_groups", logged(L.integrate_groups))
    clock = _relay()
    simulate_ensemble([clock] * m, periods=2, seeds=list(range(m)))
    k = L.kernels(E.RELAY, NOISE_GAUSSIAN)
    n = 1 if m == 1 else 2
    assert log[0] == ("start", k.one if m == 1 else k.lanes, ENS._events_each, compile_fixed, n)
    if m > 1:  # the lanes' event pass compiles here, before the search
        assert log.pop(1) == ("event pass", E.RELAY)
    assert log[1:4] == ["search", "wait", "kernel"]
    log.clear()
    given = _relay(start="amplitude", initial_amplitude_rad=0.3)
    simulate_ensemble([given] * m, periods=2)
    assert log[:2] == ["search", "kernel"]


def test_the_event_pass_compiled_here_is_the_one_the_lanes_call():
    """compile_event_pass compiles the event pass with the signature of the lanes'
    kernel: after a run of the relay's lanes (which compiles or loads both), numba's
    cache holds one entry of it for the relay, for these sources, and it is that one."""
    simulate_ensemble([_relay()] * 3, periods=2, seeds=[0, 1, 2])
    L.compile_event_pass(E.RELAY)
    sigs = A.cached_signatures(L._events)
    relay = [sig for sig in sigs if sig[0] == L.event_pass_signature(E.RELAY)[0]]
    assert relay == [L.event_pass_signature(E.RELAY)]
