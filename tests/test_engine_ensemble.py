"""The ensemble kernel: an ensemble of one is simulate(); clocks do not see each other."""

from __future__ import annotations

import numpy as np
import pytest

from horolab import (
    ChronometerEscapement,
    Clock,
    DeadbeatEscapement,
    GasNoise,
    GrasshopperEscapement,
    Integration,
    MaxwellBoltzmannNoise,
    Pendulum,
    WhiteNoise,
    simulate,
)
from horolab.engine import lanes as L
from horolab.engine.ensemble import ensemble_groups, lane_layout
from horolab.errors import HorolabError
from horolab.model import escapements as E
from horolab.model.noise import NOISE_GAUSSIAN
from horolab.simulate import simulate_ensemble


def _clock(q=300.0, torque=0.01, dt=1e-4, scheme="verlet", noise=None, esc=None, length=1.0):
    return Clock(
        Pendulum(length_m=length, quality_factor=q),
        esc or GrasshopperEscapement(torque, 0.05),
        noise or WhiteNoise(std_Nm=1e-3),
        Integration(dt_s=dt, transient_periods=3, scheme=scheme),
    )


def _same(a, b):
    for name in a.periods:
        np.testing.assert_array_equal(a.periods[name], b.periods[name])
    for name in a.ticks:
        np.testing.assert_array_equal(a.ticks[name], b.ticks[name])
    assert a.seed == b.seed


@pytest.mark.parametrize("scheme, dt", [("verlet", 1e-4), ("rk4-events", 2e-3)])
def test_ensemble_of_one_equals_simulate(scheme, dt):
    clock = _clock(dt=dt, scheme=scheme)
    (alone,) = simulate_ensemble([clock], periods=15, seeds=[21])
    _same(alone, simulate(clock, periods=15, seed=21))


def test_each_clock_is_independent_of_its_companions():
    clocks = [
        _clock(q=300.0),
        _clock(q=1000.0, torque=0.005, dt=5e-5),
        _clock(length=0.5, noise=WhiteNoise(std_Nm=3e-3)),
        _clock(esc=ChronometerEscapement(0.02, 0.03)),
    ]
    seeds = [np.random.SeedSequence(5).spawn(4)[i] for i in range(4)]
    together = simulate_ensemble(clocks, periods=10, seeds=seeds, block_steps=20_000)
    for clock, seed, res in zip(clocks, seeds, together, strict=True):
        _same(res, simulate(clock, periods=10, seed=seed))
    # and in another company and order
    pair = simulate_ensemble([clocks[3], clocks[1]], periods=10, seeds=[seeds[3], seeds[1]])
    _same(pair[0], together[3])
    _same(pair[1], together[1])


def test_a_mixed_ensemble_is_grouped_by_what_a_kernel_call_shares():
    """Schemes, noise kinds, two gas tables and escapement codes mixed: one group per
    kernel call (the two gas tables apart), and each clock's result is its single run."""
    gas = [GasNoise(torque_scale_Nm=s, samples=500) for s in (1e-3, 2e-3)]
    clocks = [
        _clock(),
        _clock(noise=MaxwellBoltzmannNoise(amplitude_Nm=0.05, sign="random")),
        _clock(noise=gas[0]),
        _clock(noise=gas[1]),
        _clock(dt=2e-3, scheme="rk4-events"),
        _clock(esc=ChronometerEscapement(0.02, 0.03)),
        _clock(q=500.0),
        _clock(noise=gas[0], torque=0.02),
    ]
    assert ensemble_groups(clocks) == [[0, 6], [1], [2, 7], [3], [4], [5]]
    seeds = np.random.SeedSequence(3).spawn(len(clocks))
    together = simulate_ensemble(clocks, periods=5, seeds=seeds)
    for clock, seed, res in zip(clocks, seeds, together, strict=True):
        _same(res, simulate(clock, periods=5, seed=seed))


def test_ensemble_needs_a_seed_per_clock():
    with pytest.raises(HorolabError, match="seeds for"):
        simulate_ensemble([_clock()], periods=3, seeds=[1, 2])


@pytest.mark.parametrize(
    "noise", [WhiteNoise(std_Nm=2e-3), MaxwellBoltzmannNoise(amplitude_Nm=0.05, sign="random")]
)
def test_vector_lanes_equal_single_runs(noise):
    """40 clocks fill SIMD lanes over two chunks (one per thread); the clocks that ran
    in vector registers equal their single runs bit for bit."""
    clocks = [
        _clock(q=300.0 + 20.0 * i, torque=0.004 + 0.0002 * i, dt=2e-4, noise=noise)
        for i in range(40)
    ]
    seeds = np.random.SeedSequence(9).spawn(40)
    together = simulate_ensemble(clocks, periods=8, seeds=seeds)
    for i in (0, 7, 19, 20, 33, 39):
        _same(together[i], simulate(clocks[i], periods=8, seed=seeds[i]))


def test_a_wide_swing_does_not_change_its_companions():
    """A clock swinging beyond 1 rad puts its chunk into the wide loop (sin α in full)
    for its blocks; every clock of the chunk still equals its single run bit for bit,
    the wide ones included (one stays beyond 1 rad, one decays through it). The narrow
    loop's redoing of steps beyond 1 rad is checked in test_engine_reference."""
    wide = [
        Clock(
            Pendulum(length_m=0.5, quality_factor=q),
            GrasshopperEscapement(0.01, 0.05),
            WhiteNoise(std_Nm=1e-3),
            Integration(dt_s=2e-4, transient_periods=0, start="amplitude", initial_amplitude_rad=a),
        )
        for q, a in ((3000.0, 1.3), (60.0, 1.2))
    ]
    clocks = wide + [_clock(q=300.0 + 40.0 * i, dt=2e-4) for i in range(14)]
    seeds = np.random.SeedSequence(13).spawn(len(clocks))
    together = simulate_ensemble(clocks, periods=12, seeds=seeds)
    assert together[0].periods["amplitude_pos_rad"].max() > 1.1
    a1 = together[1].periods["amplitude_pos_rad"]
    assert a1[0] > 1.0 > a1[-1]
    for i in (0, 1, 2, 9, 15):
        _same(together[i], simulate(clocks[i], periods=12, seed=seeds[i]))


def test_the_relays_wide_loop_is_compiled_only_for_a_wide_swing(monkeypatch):
    """The relay's lanes with the wide loop are a kernel of their own: an ensemble
    swinging inside 0.9 rad never calls it (so never compiles it); one that swings
    wider goes on in it after its first block, bit for bit as its single runs (the
    companions' equality: the test above)."""
    monkeypatch.setattr(L, "_KERNELS", {})  # fresh dispatchers: none called yet
    narrow = [_clock(q=300.0 + 40.0 * i, dt=2e-4) for i in range(16)]
    seeds = np.random.SeedSequence(17).spawn(16)
    together = simulate_ensemble(narrow, periods=4, seeds=seeds)
    k = L.kernels(E.RELAY, NOISE_GAUSSIAN)
    assert k.lanes.signatures and not k.wide.signatures
    _same(together[5], simulate(narrow[5], periods=4, seed=seeds[5]))
    swinging = Clock(
        Pendulum(length_m=0.5, quality_factor=3000.0),
        GrasshopperEscapement(0.01, 0.05),
        WhiteNoise(std_Nm=1e-3),
        Integration(dt_s=2e-4, transient_periods=0, start="amplitude", initial_amplitude_rad=1.3),
    )
    clocks = narrow[:15] + [swinging]
    together = simulate_ensemble(clocks, periods=4, seeds=seeds)
    assert k.wide.signatures
    _same(together[15], simulate(swinging, periods=4, seed=seeds[15]))


@pytest.mark.parametrize(
    "n, groups", [(1, 1), (5, 2), (8, 2), (13, 2), (39, 2), (63, 1), (64, 2), (100, 2), (257, 4)]
)
def test_lane_layout_fills_whole_vectors(n, groups):
    """Every chunk but the last holds whole vectors; no chunk is empty or over WIDTH;
    every clock has a lane of its own inside its chunk; enough chunks for the threads."""
    widths, lanes = lane_layout(n, groups)
    assert widths.sum() == n
    assert np.all((widths >= 1) & (widths <= L.WIDTH))
    assert np.all(widths[:-1] % L.VECTOR == 0)
    assert len(set(lanes.tolist())) == n
    assert np.all(lanes % L.WIDTH < widths[lanes // L.WIDTH])
    assert len(widths) >= min(groups, n // L.VECTOR)


def test_ensemble_padded_to_whole_vectors_equals_single_runs():
    """13 clocks run as two whole vectors and three copies of the last clock: the real
    clocks' results are their single runs."""
    clocks = [_clock(q=300.0 + 25.0 * i, torque=0.004 + 0.0003 * i, dt=2e-4) for i in range(13)]
    seeds = np.random.SeedSequence(5).spawn(13)
    together = simulate_ensemble(clocks, periods=6, seeds=seeds)
    for i in (0, 6, 12):
        _same(together[i], simulate(clocks[i], periods=6, seed=seeds[i]))


@pytest.mark.parametrize(
    "esc, noise",
    [
        (None, WhiteNoise(intensity_N2m2s=2e-11)),
        (
            ChronometerEscapement(0.02, 0.06),
            MaxwellBoltzmannNoise(amplitude_Nm=0.05, sign="random"),
        ),
        (DeadbeatEscapement(0.01, 0.15, 0.1), GasNoise(torque_scale_Nm=1e-3, samples=500)),
    ],
    ids=["relay-white", "chronometer-mb", "deadbeat-gas"],
)
def test_event_lanes_equal_single_runs(esc, noise):
    """21 clocks of the Δt-invariant scheme (steps of 2-5 ms, different pendulums and
    torques) fill its SIMD lanes over two chunks, padded to whole vectors; each equals
    its single run bit for bit, the one swinging beyond 1 rad (whose steps the vector
    pass hands to the event pass) included."""
    clocks = [
        _clock(
            q=300.0 + 30.0 * i,
            torque=0.006 + 0.0004 * i,
            dt=2e-3 + 1.5e-4 * i,
            scheme="rk4-events",
            esc=esc,
            noise=noise,
        )
        for i in range(20)
    ]
    clocks.append(
        Clock(
            Pendulum(length_m=0.5, quality_factor=3000.0),
            esc or GrasshopperEscapement(0.01, 0.05),
            noise,
            Integration(
                dt_s=2e-3, scheme="rk4-events", start="amplitude", initial_amplitude_rad=1.3
            ),
        )
    )
    seeds = np.random.SeedSequence(17).spawn(len(clocks))
    together = simulate_ensemble(clocks, periods=8, seeds=seeds)
    assert together[-1].periods["amplitude_pos_rad"].max() > 1.1
    assert all(len(r.periods["period_s"]) == 8 for r in together)
    for i in (0, 8, 13, 19, 20):
        _same(together[i], simulate(clocks[i], periods=8, seed=seeds[i]))
    # and in another company: a clock's result does not depend on its lane
    pair = simulate_ensemble([clocks[13], clocks[0]], periods=8, seeds=[seeds[13], seeds[0]])
    _same(pair[0], together[13])
    _same(pair[1], together[0])
