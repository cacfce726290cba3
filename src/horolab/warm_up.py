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
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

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
    """One step of the warm-up: what it compiles, and the tiny run that does it."""

    label: str
    run: Callable[[], None]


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
    out = [Step("event scheme (RK4 with events) and the limit-cycle search", _events)]
    for fam, esc in _escapements():
        cfg = _config(esc, _NOISES[1][1], "rk4-events")
        # (the noise kind is a run-time argument of this kernel: one per escapement code)
        out.append(Step(f"event scheme in lanes, {fam}", lambda cfg=cfg: _runs(cfg, (2,))))
    out.append(Step("Appendix A gas", _gas))
    out.append(Step("listen's zero-phase high-pass, one block and blocks in lanes", _audio))
    for fam, esc in _escapements():
        for noise_label, noise in _NOISES:
            cfg = _config(esc, noise)
            out.append(Step(f"fixed scheme, {fam}, {noise_label}", lambda cfg=cfg: _runs(cfg)))
    for noise_label, noise in _NOISES:
        # the relay's lanes with the wide loop (horolab.engine.lanes), which only a
        # clock swinging beyond 0.9 rad makes compile
        cfg = _config(_RELAY, noise, amplitude_rad=1.2)
        label = f"fixed scheme, relay swinging beyond 0.9 rad, {noise_label}"
        out.append(Step(label, lambda cfg=cfg: _runs(cfg, (_ENSEMBLE,))))
    return out


def warm_up() -> Iterator[tuple[int, int, str, float]]:
    """Run every step; yields (step number from 1, steps, label, seconds) after each."""
    todo = steps()
    for i, step in enumerate(todo, 1):
        t0 = time.perf_counter()
        step.run()
        yield i, len(todo), step.label, time.perf_counter() - t0
