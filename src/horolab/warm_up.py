"""Compile every numba kernel once (``horolab warm-up``): for a cluster image, or before
a demo.

numba compiles each kernel variant on its first use and caches it beside the source
(``__pycache__``); a later process loads it in milliseconds. Each step here is a tiny
run that makes one group of variants compile (or load):

* the event scheme (RK4 with events): its single-clock loop, which also finds limit
  cycles, and its lane kernel for each escapement code;
* the fixed scheme's lane kernel for each escapement code (every registered kind at
  its defaults, and each grasshopper form) and noise kind: the single-clock loop, the
  vector lanes (which the threads of an ensemble share); for the relay, also its lanes
  with the wide loop, for clocks swinging beyond 0.9 rad;
* the Appendix A gas;
* ``listen``'s zero-phase high-pass (:mod:`horolab.audio.iir`).

numba compiles on one core, so on a machine with more the steps run in worker
processes, one per core: the steps that share compiled functions (an escapement
code's noise kinds, which share its dynamics loops; the event scheme's lanes; the
relay's wide loop) go to one worker, one after the other, the largest groups first.
Two workers that save different variants of one shared function at the same moment
can lose one of them from numba's index (its cache is not made for writers side by
side), so every step is then run again here: a step that only loads takes a fraction
of a second, and one that has to compile again is reported (:class:`Check`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from .processes import available_cores, exit_with_parent

#: the escapement of the event scheme's warm-up: the paper's relay
_RELAY = {"kind": "grasshopper", "torque_Nm": 0.002, "alpha_r_rad": 0.05}
_NOISES = (
    ("no noise", {"kind": "none"}),
    ("white noise", {"kind": "white", "std_Nm": 1e-3}),
    ("Maxwell-Boltzmann noise", {"kind": "maxwell-boltzmann"}),
    ("gas noise", {"kind": "gas", "samples": 200, "torque_scale_Nm": 1e-3}),
)
#: clocks of the ensemble runs: two chunks, so each thread gets a group
_ENSEMBLE = 16


@dataclass(frozen=True)
class Step:
    """One step of the warm-up: what it compiles, the tiny run that does it, and the
    group of steps that share compiled functions (run in one worker, in turn)."""

    label: str
    run: Callable[[], None]
    group: str = ""


@dataclass(frozen=True)
class Check:
    """The check after the workers: every step run again in this process.

    Attributes
    ----------
    seconds : how long the check took.
    compiled : the labels of the steps that compiled something again (a variant a
        worker's save lost from numba's index); now cached.
    """

    seconds: float
    compiled: tuple[str, ...]


#: a step of the check that takes longer than this compiled something (a load takes
#: a fraction of a second)
COMPILED_S = 1.5


def _config(
    escapement: dict, noise: dict, scheme: str = "verlet", amplitude_rad: float = 0.3
) -> dict:
    return {
        "pendulum": {"quality_factor": 100.0},
        "escapement": dict(escapement),
        "noise": dict(noise),
        "integration": {
            "dt_s": 1e-3 if scheme == "rk4-events" else 2e-4,
            "scheme": scheme,
            "transient_periods": 0,
            "start": "amplitude",
            "initial_amplitude_rad": amplitude_rad,
        },
    }


def _escapements() -> list[tuple[str, dict]]:
    """(label, escapement config) for each escapement code, which the fixed scheme
    compiles apart: every registered kind at its defaults, the grasshopper in each form."""
    from .model.escapements import ESCAPEMENTS, GRASSHOPPER_FORMS

    out = []
    for kind in ESCAPEMENTS:
        if kind == "grasshopper":
            out += [(f"grasshopper ({f})", dict(_RELAY, form=f)) for f in GRASSHOPPER_FORMS]
        else:
            label = f"{kind} escapement" if kind != "none" else "no escapement"
            out.append((label, {"kind": kind}))
    return out


def _runs(cfg: dict, sizes: tuple[int, ...] = (1, _ENSEMBLE)) -> None:
    from .config import clock_from_config
    from .simulate import simulate_ensemble

    clock = clock_from_config(cfg)
    for n in sizes:
        simulate_ensemble([clock] * n, periods=2, seeds=list(range(n)), progress=False)


def _events() -> None:
    from .config import clock_from_config
    from .engine.limit_cycle import limit_cycle_amplitude

    cfg = _config(_RELAY, _NOISES[1][1], "rk4-events")
    _runs(cfg, (1,))
    clock = clock_from_config(cfg)
    limit_cycle_amplitude(clock, 0.3)


def _gas() -> None:
    from .gas import GasParams, simulate_gas

    simulate_gas(GasParams(steps=2000), seed=0, progress=False)


def _audio() -> None:
    from types import SimpleNamespace

    import numpy as np

    from .audio.dsp import highpass_sos, zero_phase, zero_phase_blocks

    sos = highpass_sos(300.0, 44100)
    x = np.zeros(1000)
    zero_phase(x, sos)
    list(zero_phase_blocks([SimpleNamespace(data=x), SimpleNamespace(data=x)], sos))


def steps() -> list[Step]:
    """The warm-up's steps, in order."""
    out = [Step("event scheme (RK4 with events) and the limit-cycle search", _events, "events")]
    for fam, esc in _escapements():
        cfg = _config(esc, _NOISES[1][1], "rk4-events")
        # (the noise kind is a run-time argument of this kernel: one per escapement code)
        run = lambda cfg=cfg: _runs(cfg, (2,))  # noqa: E731
        out.append(Step(f"event scheme in lanes, {fam}", run, "event lanes"))
    out.append(Step("Appendix A gas", _gas, "gas"))
    label = "listen's zero-phase high-pass, one block and blocks in lanes"
    out.append(Step(label, _audio, "audio"))
    for fam, esc in _escapements():
        for noise_label, noise in _NOISES:
            cfg = _config(esc, noise)
            run = lambda cfg=cfg: _runs(cfg)  # noqa: E731
            out.append(Step(f"fixed scheme, {fam}, {noise_label}", run, f"fixed {fam}"))
    for noise_label, noise in _NOISES:
        # the relay's lanes with the wide loop (horolab.engine.lanes), which only a
        # clock swinging beyond 0.9 rad makes compile
        cfg = _config(_RELAY, noise, amplitude_rad=1.2)
        label = f"fixed scheme, relay swinging beyond 0.9 rad, {noise_label}"
        out.append(Step(label, lambda cfg=cfg: _runs(cfg, (_ENSEMBLE,)), "relay wide"))
    return out


def groups(todo: list[Step]) -> list[list[int]]:
    """The steps' indices by group, each in order; the largest groups first."""
    by: dict[str, list[int]] = {}
    for i, step in enumerate(todo):
        by.setdefault(step.group or step.label, []).append(i)
    return sorted(by.values(), key=len, reverse=True)


def _timed(step: Step) -> float:
    t0 = time.perf_counter()
    step.run()
    return time.perf_counter() - t0


#: a worker's queue for its steps' (index, seconds), to the parent as each finishes
_DONE: Any = None


def _worker_start(done: Any, parent_pid: int) -> None:
    """Initializer of a worker: end with the parent; report each step on ``done``."""
    global _DONE
    _DONE = done
    exit_with_parent(parent_pid)


def run_steps(source: Callable[[], list[Step]], indices: list[int]) -> list[tuple[int, float]]:
    """Run the steps ``source()[i]`` for i in ``indices`` in this process, in turn:
    (index, seconds) of each (what a worker runs; module-level, so that a process pool
    can send it, with ``source`` a module-level function such as :func:`steps`)."""
    todo = source()
    out = []
    for i in indices:
        out.append((i, _timed(todo[i])))
        if _DONE is not None:
            _DONE.put(out[-1])
    return out


def warm_up(
    workers: int | None = None, source: Callable[[], list[Step]] = steps
) -> Iterator[tuple[int, int, str, float] | Check]:
    """Run every step: in this process (``workers=1``), or in worker processes
    (default: one per core) and then again here as a check.

    Parameters
    ----------
    workers : worker processes (None: one per core; at most one per group).
    source : the function that makes the steps, module-level (the workers call it).

    Yields
    ------
    (steps done, steps, label, seconds) after each step, as the steps finish; with
    workers, the last item is the :class:`Check`.
    """
    todo = source()
    n = len(todo)
    workers = available_cores() if workers is None else workers
    if workers <= 1:
        for i, step in enumerate(todo, 1):
            yield i, n, step.label, _timed(step)
        return
    import concurrent.futures as cf
    import multiprocessing
    import queue

    parts = groups(todo)
    ctx = multiprocessing.get_context("spawn")
    done_q = ctx.Queue()
    seen: set[int] = set()
    with cf.ProcessPoolExecutor(
        min(workers, len(parts)),
        mp_context=ctx,
        initializer=_worker_start,
        initargs=(done_q, os.getpid()),
    ) as pool:
        futures = [pool.submit(run_steps, source, part) for part in parts]
        while len(seen) < n:
            try:
                i, seconds = done_q.get(timeout=0.2)
            except queue.Empty:
                if all(fut.done() for fut in futures):
                    break
                continue
            seen.add(i)
            yield len(seen), n, todo[i].label, seconds
        for fut in futures:
            for i, seconds in fut.result():  # a step that failed raises here
                if i not in seen:
                    seen.add(i)
                    yield len(seen), n, todo[i].label, seconds
    t0 = time.perf_counter()
    again = tuple(step.label for step in todo if _timed(step) > COMPILED_S)
    yield Check(time.perf_counter() - t0, again)
