"""The numba kernels against the naive plain-Python reference, on the same noise.

The lane kernel draws its noise in place; the reference gets the very same numbers
from :func:`horolab.engine.rng.fill_raw` run on a copy of the lane's stream.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from horolab import (
    ChronometerEscapement,
    Clock,
    GasNoise,
    GrasshopperEscapement,
    Integration,
    MaxwellBoltzmannNoise,
    NoEscapement,
    NoNoise,
    Pendulum,
    WhiteNoise,
    simulate,
)
from horolab.engine import initial_state
from horolab.engine import kernel as K
from horolab.engine import lanes as L
from horolab.engine import lanes_events as LE
from horolab.engine import rules as R
from horolab.engine.driver import draw_raw, kernel_args
from horolab.engine.ensemble import lane_layout, pack_event_lanes, pack_lanes
from horolab.engine.kernel_events import integrate_chunk_events
from horolab.engine.reference import reference_run, reference_run_events
from horolab.engine.rng import seed_state
from horolab.model.escapements import ESCAPEMENTS, DeadbeatEscapement, RecoilEscapement
from horolab.model.noise import NOISES

# One representative of every registered model; a new registry entry without one fails.
ESCAPEMENT_CASES = {
    "grasshopper": [
        GrasshopperEscapement(0.01, 0.1, "driving"),
        GrasshopperEscapement(0.01, 0.1, "driving-memoryless"),
        GrasshopperEscapement(0.01, 0.1, "paper"),
    ],
    "chronometer": [
        ChronometerEscapement(0.05, 0.05, "one"),
        ChronometerEscapement(0.05, 0.05, "both"),
    ],
    # lifts wide enough for steps of a millisecond (the run starts at rest at 0.3 rad)
    "deadbeat": [
        DeadbeatEscapement(0.05, 0.2, 0.1),
        DeadbeatEscapement(0.05, 0.2, 0.0),
    ],
    "recoil": [RecoilEscapement(0.02, 0.2)],
    "none": [NoEscapement()],
}
NOISE_CASES = {
    "none": [NoNoise()],
    "white": [WhiteNoise(std_Nm=0.05)],
    "maxwell-boltzmann": [
        MaxwellBoltzmannNoise(amplitude_Nm=0.5, sign=s) for s in ("paper", "random", "mean-removed")
    ],
    "gas": [GasNoise(torque_scale_Nm=0.05, samples=500)],
}


def test_every_registered_model_has_a_case():
    assert set(ESCAPEMENT_CASES) == set(ESCAPEMENTS)
    assert set(NOISE_CASES) == set(NOISES)


SCHEMES = {
    "verlet": (None, reference_run, 1e-3, 4000),
    "rk4-events": (integrate_chunk_events, reference_run_events, 5e-3, 1000),
}


def _lanes(clock: Clock, seeds: list[int], alpha0: float, cap_c: int = 1000, cap_t: int = 1000):
    """The lane kernel's arguments for ``clock`` once per seed, at rest at alpha0: the
    leading ones (codes, widths, chunks), the arrays (S, RS, table, cross, ticks, nc,
    nt; record buffers of cap_c crossings and cap_t ticks) and the seeds' streams."""
    m = len(seeds)
    kn = kernel_args(clock)[6]
    streams = [seed_state(np.random.default_rng(s)) for s in seeds]
    S, RS, table = pack_lanes([clock] * m, [alpha0] * m, streams)
    n_chunks = S.shape[0] // (L.ROWS * L.WIDTH)
    lanes = n_chunks * L.WIDTH
    cross = np.empty((lanes, cap_c, K.C_COLS))
    ticks = np.empty((lanes, cap_t, 2))
    nc = np.zeros(lanes, dtype=np.int64)
    nt = np.zeros(lanes, dtype=np.int64)
    code = int(clock.escapement.kernel_params()[0])
    widths = np.array([min(L.WIDTH, m - c * L.WIDTH) for c in range(n_chunks)])
    lead = (code, kn.code, kn.raw, widths, 0, n_chunks)
    return lead, (S, RS, table, cross, ticks, nc, nt), streams


def lanes_run(clock: Clock, seeds: list[int], steps: int, alpha0: float = 0.3):
    """Run ``clock`` once per seed as lanes of one lane-kernel call, from rest at alpha0.

    Returns per lane (crossings, ticks) and the raw numbers its stream gave.
    """
    lead, arrays, streams = _lanes(clock, seeds, alpha0)
    kn = kernel_args(clock)[6]
    raws = [draw_raw(st.copy(), kn, steps) for st in streams]
    done = L.integrate_lanes(*lead, 0, steps, *arrays)
    assert done == steps
    cross, ticks, nc, nt = arrays[3:]
    return [(cross[i, : nc[i]], ticks[i, : nt[i]]) for i in range(len(seeds))], raws


def _run_both(clock: Clock, steps: int, seed: int, scheme: str = "verlet"):
    kernel, reference = SCHEMES[scheme][:2]
    st, ist = initial_state(clock, 0.3)
    relay0 = st[K.RELAY]
    if kernel is None:
        ((got_c, got_t),), (raw,) = lanes_run(clock, [seed], steps)
        ref_c, ref_t = reference(clock, raw, 0.3, relay0)
        return got_c, got_t, ref_c, ref_t, st
    k, c, inv_i, gamma, dt, esc, kn = kernel_args(clock)
    raw = draw_raw(seed_state(np.random.default_rng(seed)), kn, steps)
    cross = np.empty((1000, K.C_COLS))
    ticks = np.empty((1000, 2))
    used = kernel(
        st, ist, raw, k, c, inv_i, gamma, dt, esc, kn.code, kn.params, kn.table, cross, ticks
    )
    assert used == steps
    got_c = cross[: ist[K.NCROSS]]
    got_t = ticks[: ist[K.NTICK]]
    ref_c, ref_t = reference(clock, raw, 0.3, relay0)
    return got_c, got_t, ref_c, ref_t, st


def _agree(got: np.ndarray, ref: np.ndarray) -> None:
    """Agreement to round-off, 10⁻¹² of each quantity's scale.

    The same scheme, rounded differently in the last bit: the lane kernel takes its
    torques per unit inertia and sums energies without their constant factors. A
    column's scale is its largest value, so a sum that nearly cancels (a period's
    noise work) is not held to a relative bound it cannot meet."""
    assert got.shape == ref.shape
    if ref.size == 0:
        return
    same = got == ref  # the infinities of an empty extreme included
    ref = np.where(same, 0.0, ref)
    scale = np.max(np.abs(ref), axis=0)
    err = np.abs(np.where(same, 0.0, got) - ref)
    bound = 1e-12 * (np.abs(ref) + scale) + 1e-15
    worst = np.unravel_index(np.argmax(err / bound), err.shape)
    assert np.all(err <= bound), (worst, got[worst], ref[worst], bound[worst])


@pytest.mark.parametrize(
    "esc", [e for cases in ESCAPEMENT_CASES.values() for e in cases], ids=lambda e: repr(e)
)
@pytest.mark.parametrize(
    "noise", [n for cases in NOISE_CASES.values() for n in cases], ids=lambda n: repr(n)
)
@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_kernel_equals_reference(esc, noise, scheme):
    dt, steps = SCHEMES[scheme][2:]
    clock = Clock(
        Pendulum(length_m=0.25, quality_factor=50.0),
        esc,
        noise,
        Integration(dt_s=dt, scheme=scheme),
    )
    got_c, got_t, ref_c, ref_t, _ = _run_both(clock, steps, seed=7, scheme=scheme)
    assert got_c.shape == ref_c.shape and len(ref_c) >= 3
    assert got_t.shape == ref_t.shape
    _agree(got_c, ref_c)
    _agree(got_t, ref_t)


def test_grasshopper_ticks_twice_per_period_on_alternate_sides():
    clock = Clock(
        Pendulum(length_m=0.25, quality_factor=50.0),
        GrasshopperEscapement(0.01, 0.1),
        WhiteNoise(std_Nm=0.05),
        Integration(dt_s=1e-3),
    )
    got_c, got_t, *_ = _run_both(clock, 4000, seed=3)
    assert len(got_t) >= 2 * (len(got_c) - 1)
    assert np.all(np.abs(np.diff(got_t[:, 1])) == 2)  # sides alternate


def test_results_do_not_depend_on_chunking():
    clock = Clock(
        Pendulum(quality_factor=200.0),
        GrasshopperEscapement(0.01, 0.05),
        WhiteNoise(std_Nm=1e-3),
        Integration(dt_s=1e-4, transient_periods=2),
    )
    a = simulate(clock, periods=20, seed=11)
    b = simulate(clock, periods=20, seed=11, block_steps=997)
    for name in a.periods:
        np.testing.assert_array_equal(a.periods[name], b.periods[name])
    for name in a.ticks:
        np.testing.assert_array_equal(a.ticks[name], b.ticks[name])


def test_lanes_with_small_record_buffers_lose_and_repeat_nothing():
    """Buffers of two crossings and three ticks, emptied after every call: each call
    ends once a buffer is full (its blocks never overfill one), and the records are
    those of one call with room for all."""
    clock = Clock(
        Pendulum(length_m=0.25, quality_factor=50.0),
        GrasshopperEscapement(0.01, 0.1),
        WhiteNoise(std_Nm=0.05),
        Integration(dt_s=1e-3),
    )
    m, steps = 40, 20_000
    whole, _ = lanes_run(clock, list(range(m)), steps)
    lead, arrays, _ = _lanes(clock, list(range(m)), 0.3, cap_c=2, cap_t=3)
    cross, ticks, nc, nt = arrays[3:]
    got_c = [[] for _ in range(m)]
    got_t = [[] for _ in range(m)]
    done, calls = 0, 0
    while done < steps:
        done += L.integrate_lanes(*lead, done, steps - done, *arrays)
        calls += 1
        for i in range(m):
            got_c[i].extend(cross[i, : nc[i]].copy())
            got_t[i].extend(ticks[i, : nt[i]].copy())
        nc[:] = 0
        nt[:] = 0
    assert done == steps and calls > 10
    for i in range(m):
        np.testing.assert_array_equal(np.array(got_c[i]), whole[i][0])
        np.testing.assert_array_equal(np.array(got_t[i]), whole[i][1])


def test_seed_reproduces_and_distinguishes():
    clock = Clock(
        Pendulum(quality_factor=200.0),
        GrasshopperEscapement(0.01, 0.05),
        MaxwellBoltzmannNoise(amplitude_Nm=0.1, sign="random"),
        Integration(dt_s=1e-4, transient_periods=2),
    )
    a = simulate(clock, periods=10, seed=5)
    b = simulate(clock, periods=10, seed=5)
    c = simulate(clock, periods=10, seed=6)
    np.testing.assert_array_equal(a.periods["period_s"], b.periods["period_s"])
    assert not np.array_equal(a.periods["period_s"], c.periods["period_s"])
    assert a.seed == {"entropy": 5, "spawn_key": []}


def test_noise_is_held_over_the_step_and_scales_with_dt_as_configured():
    """Per-step σ (the paper's) vs intensity q: the kernel receives σ = √(q/Δt)."""
    q = 2e-11
    for dt in (2e-5, 1e-4):
        clock = Clock(noise=WhiteNoise(intensity_N2m2s=q), integration=Integration(dt_s=dt))
        kn = clock.noise.kernel_noise(dt)
        assert kn.params[0] == pytest.approx(np.sqrt(q / dt), rel=1e-15)
    paper = WhiteNoise(std_Nm=1e-3)
    assert paper.intensity(2e-5) == pytest.approx(2e-11, rel=1e-15)


def test_literal_mb_noise_mean_matches_closed_form():
    """The kernel's MB transform, averaged over uniform V, has the closed-form mean 0.0379·M_N0."""
    mb = MaxwellBoltzmannNoise()
    kn = mb.kernel_noise(2e-5)
    u = (np.arange(200000) + 0.5) / 200000  # midpoint rule on U(0, 1)
    vals = np.array([R.noise_torque(kn.code, kn.params, kn.table, x) for x in u[::50]])
    lane = np.array([_lane_noise(kn, x) for x in u[::50]])
    np.testing.assert_allclose(lane, vals, rtol=4e-15, atol=1e-300)
    exact = np.sqrt(0.9 / (2 * np.pi)) * (1 - np.exp(-100 / 1.8)) / 10  # docs/model.md C7: ≈ 0.0379
    assert mb.mean_torque_Nm() == pytest.approx(exact, rel=1e-12)
    assert exact == pytest.approx(0.0379, rel=2e-3)
    assert np.mean(vals) == pytest.approx(mb.mean_torque_Nm(), rel=1e-3)
    sd = np.sqrt(np.mean(vals**2) - np.mean(vals) ** 2)
    assert sd == pytest.approx(mb.std_torque_Nm(2e-5), rel=1e-3)
    removed = dataclasses.replace(mb, sign="mean-removed")
    assert removed.mean_torque_Nm() == 0.0


@pytest.mark.parametrize(
    "esc", [e for cases in ESCAPEMENT_CASES.values() for e in cases], ids=lambda e: repr(e)
)
@pytest.mark.parametrize("alpha0", [0.3, 1.4])
def test_vector_lanes_equal_reference(esc, alpha0):
    """Lanes that run in vector registers (37 clocks: a full chunk and a partial one,
    each on its own stream), each against the reference on its own noise. From 1.4 rad
    the swings leave |α| ≤ 1, where the vector pass's small-angle sine does not hold
    and the event pass redoes the steps."""
    clock = Clock(
        Pendulum(length_m=0.25, quality_factor=50.0),
        esc,
        WhiteNoise(std_Nm=0.05),
        Integration(dt_s=1e-3),
    )
    seeds = list(range(37))
    runs, raws = lanes_run(clock, seeds, 4000, alpha0)
    relay0 = initial_state(clock, alpha0)[0][K.RELAY]
    for i in (0, 5, 31, 32, 36):
        ref_c, ref_t = reference_run(clock, raws[i], alpha0, relay0)
        got_c, got_t = runs[i]
        assert got_c.shape == ref_c.shape and len(ref_c) >= 3 and got_t.shape == ref_t.shape
        _agree(got_c, ref_c)
        _agree(got_t, ref_t)
        if alpha0 > 1.0:
            assert got_c[:, K.C_AMAX].max() > 1.1 and got_c[:, K.C_AMIN].min() < -1.1
    # the scalar single-lane loop computes the very bits a vector lane does
    ((one_c, one_t),), _ = lanes_run(clock, [seeds[5]], 4000, alpha0)
    np.testing.assert_array_equal(one_c, runs[5][0])
    np.testing.assert_array_equal(one_t, runs[5][1])


@pytest.mark.parametrize("noise", [n for cases in NOISE_CASES.values() for n in cases], ids=repr)
def test_lane_noise_transform_equals_scalar_one(noise):
    """The select-only noise transform of the lanes (polynomial exp) against the scalar
    kernel's (math.exp), on a grid of raw numbers."""
    kn = noise.kernel_noise(1e-3)
    grid = np.linspace(-4.0, 4.0, 801) if kn.raw == 1 else (np.arange(2000) + 0.5) / 2000
    for x in grid:
        want = R.noise_torque(kn.code, kn.params, kn.table, x)
        # (the mean-removed form subtracts p4: its error scales with |M| + p4)
        scale = abs(want) + abs(kn.params[4])
        assert _lane_noise(kn, x) == pytest.approx(want, rel=0, abs=4e-15 * scale + 1e-300)


def _lane_noise(kn, x: float) -> float:
    table = kn.table if kn.table.size else np.zeros(1)
    p = kn.params
    return R.noise_torque_lane(kn.code, p[0], p[1], p[2], p[3], p[4], table, x)


@dataclasses.dataclass(frozen=True)
class _UnknownEscapement(ChronometerEscapement):
    def kernel_params(self) -> tuple[int, float, float, float]:
        return (99, 0.005, 0.05, 0.0)


@dataclasses.dataclass(frozen=True)
class _UnknownUniformNoise(NoNoise):
    def kernel_noise(self, dt_s: float):
        from horolab.model.noise import RAW_UNIFORM, KernelNoise

        return KernelNoise(9, RAW_UNIFORM, np.zeros(8), np.zeros(0))


def test_kernels_refuse_unknown_codes():
    """An unknown escapement or noise code (a uniform one included, which no longer
    falls through to the table) is refused before any kernel runs, on every path; the
    rules themselves give NaN for one, never a silent zero."""
    with pytest.raises(ValueError, match="escapement code 99"):
        kernel_args(Clock(escapement=_UnknownEscapement()))
    with pytest.raises(ValueError, match="noise code 9"):
        kernel_args(Clock(noise=_UnknownUniformNoise()))
    with pytest.raises(ValueError, match="noise code 9"):
        simulate(Clock(noise=_UnknownUniformNoise()), periods=2, seed=0)
    with pytest.raises(ValueError, match="noise code 9"):
        L.kernels(1, 9)
    with pytest.raises(ValueError, match="raw kind"):
        R.check_codes(1, 3, 1)
    R.check_codes(6, 3, 2)  # a known pair passes
    table = np.zeros(1)
    assert np.isnan(R.escapement_torque(99, 1.0, 0.1, 0.0, 0.05, 1.0, 1.0))
    assert R.escapement_torque(0, 1.0, 0.1, 0.0, 0.05, 1.0, 1.0) == 0.0
    assert np.isnan(R.noise_torque_scalar(9, 1.0, 0.0, 0.0, 0.0, 0.0, table, 0.5))
    assert np.isnan(R.noise_torque_lane(9, 1.0, 0.0, 0.0, 0.0, 0.0, table, 0.5))


def event_lanes_run(clock: Clock, seeds: list[int], steps: int, alpha0: float = 0.3):
    """Run ``clock`` once per seed in the event scheme's lane kernel (one group), from
    rest at alpha0, on raw numbers drawn from each seed's stream. Returns per lane
    (crossings, ticks) and its raw numbers."""
    m = len(seeds)
    kn = kernel_args(clock)[6]
    widths, lane = lane_layout(m, 1)
    S = pack_event_lanes([clock] * m, [alpha0] * m, lane)
    lanes = len(widths) * L.WIDTH
    raw = np.zeros((lanes, steps))
    for i, s in enumerate(seeds):
        draw_raw(seed_state(np.random.default_rng(s)), kn, steps, out=raw[lane[i]])
    cross = np.empty((lanes, 1000, K.C_COLS))
    ticks = np.empty((lanes, 1000, 2))
    nc = np.zeros(lanes, dtype=np.int64)
    nt = np.zeros(lanes, dtype=np.int64)
    done = np.zeros(1, dtype=np.int64)
    cols = np.zeros(1, dtype=np.int64)
    code = int(clock.escapement.kernel_params()[0])
    bounds = np.array([0, len(widths)])
    LE.integrate_groups(
        bounds, np.ones(1, bool), code, widths, done, cols, steps, S, raw, kn.code, kn.table,
        cross, ticks, nc, nt,
    )  # fmt: skip
    assert done[0] == cols[0] == steps
    q = lane[:m]
    return [(cross[j, : nc[j]], ticks[j, : nt[j]]) for j in q], [raw[j] for j in q]


@pytest.mark.parametrize(
    "esc",
    [
        GrasshopperEscapement(0.01, 0.1, "driving"),
        ChronometerEscapement(0.05, 0.05, "both"),
        DeadbeatEscapement(0.05, 0.2, 0.1),
    ],
    ids=lambda e: repr(e),
)
@pytest.mark.parametrize(
    "noise",
    [WhiteNoise(std_Nm=0.05), MaxwellBoltzmannNoise(amplitude_Nm=0.5, sign="random")],
    ids=lambda n: type(n).__name__,
)
def test_event_lanes_equal_reference(esc, noise):
    """Nine clocks of the Δt-invariant scheme in its lane kernel (a vector of eight and
    one in scalar code) against the naive reference, each on its own raw numbers."""
    dt, steps = SCHEMES["rk4-events"][2:]
    clock = Clock(
        Pendulum(length_m=0.25, quality_factor=50.0),
        esc,
        noise,
        Integration(dt_s=dt, scheme="rk4-events"),
    )
    relay0 = initial_state(clock, 0.3)[0][K.RELAY]
    runs, raws = event_lanes_run(clock, list(range(30, 39)), steps)
    for (got_c, got_t), raw in zip(runs, raws, strict=True):
        ref_c, ref_t = reference_run_events(clock, raw, 0.3, relay0)
        assert len(ref_c) >= 3
        _agree(got_c, ref_c)
        _agree(got_t, ref_t)
