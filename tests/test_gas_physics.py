"""Physics oracles of the Appendix A gas (fixed seeds; tolerances from measured spreads)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from horolab.gas import (
    PAPER_STEPS,
    GasParams,
    predicted_heating_time,
    predicted_temperature,
    simulate_gas,
)

LONG = 1_500_000  # steps of a steady-state run: kT to ~2.5 % (20 batch means of 75k steps)


def steady(params: GasParams, seeds=(0, 1, 2)):
    """Runs started at the predicted temperature (short transient) -> (mean kT, its s.e.)."""
    p = params.replace(steps=LONG, initial_kT=predicted_temperature(params))
    runs = [simulate_gas(p, s) for s in seeds]
    kts = np.array([r.temperature for r in runs])
    errs = np.array([r.temperature_error for r in runs])
    # standard error of the mean: the larger of the batch-means and the run-to-run estimate
    se = max(math.sqrt(np.sum(errs**2)) / len(runs), np.std(kts, ddof=1) / math.sqrt(len(runs)))
    return float(kts.mean()), se, runs


@pytest.fixture(scope="module")
def base():
    return steady(GasParams())


def test_paper_steps_still_give_the_calibrated_collision_count():
    """A regression of PAPER_STEPS, not a test of the paper.

    The paper gives no run length; PAPER_STEPS was chosen so that a run makes about
    3*10^4 collisions (100 seeds gave 30,150 +/- 1,850 sd). This checks that the gas
    kernel still makes that many in that many steps (a changed collision rule would
    fail it); the report does not judge the paper's count for the same reason.
    """
    counts = np.array([simulate_gas(GasParams(), s).collisions for s in range(16)])
    assert GasParams().steps == PAPER_STEPS == 72_000
    sd = counts.std(ddof=1)
    assert abs(counts.mean() - 3e4) < 4 * sd / math.sqrt(counts.size)
    assert np.all((counts > 2.2e4) & (counts < 3.8e4))  # each run: ~ +/- 4 sd


def test_steady_temperature_matches_energy_balance(base):
    kt, se, runs = base
    pred = predicted_temperature(GasParams())
    # Mean-field balance (Gaussian velocities, uncorrelated positions): measured +1 %.
    # Allow 4 s.e. plus 5 % for the mean-field approximation.
    assert abs(kt - pred) < 4 * se + 0.05 * pred
    for r in runs:
        # steady state: kick power = collision losses (relative to the energy put in)
        assert abs(r.kick_work - r.collision_loss - (r.final_energy - r.initial_energy)) < 1e-8
        assert r.collision_loss / r.kick_work == pytest.approx(1.0, abs=0.01)
        assert r.wall_loss == 0.0


def test_steady_temperature_scales_with_kick_variance(base):
    """kT ~ (kick_sd^2)^(2/3): halving kick_sd divides kT by 4^(2/3) = 2.52."""
    kt0, se0, _ = base
    kt1, se1, _ = steady(GasParams(kick_sd=0.005))
    ratio = kt1 / kt0
    se = ratio * math.hypot(se0 / kt0, se1 / kt1)
    assert abs(ratio - 4 ** (-2 / 3)) < 4 * se
    # and it is not the linear law kT ~ kick_sd^2 (ratio 0.25)
    assert abs(ratio - 0.25) > 4 * se


def test_steady_temperature_scales_with_inelasticity(base):
    """kT ~ (1 - eps^2)^(-2/3): eps 0.999 -> 0.996 divides kT by ~2.52."""
    kt0, se0, _ = base
    kt1, se1, _ = steady(GasParams(restitution=0.996))
    ratio = kt1 / kt0
    expected = ((1 - 0.999**2) / (1 - 0.996**2)) ** (2 / 3)
    se = ratio * math.hypot(se0 / kt0, se1 / kt1)
    assert abs(ratio - expected) < 4 * se
    assert abs(ratio - (1 - 0.999) / (1 - 0.996)) > 4 * se  # not kT ~ 1/(1 - eps)


def test_uniform_kicks_of_equal_variance_give_the_same_temperature(base):
    kt0, se0, _ = base
    kt1, se1, _ = steady(GasParams(kick="uniform"))
    assert abs(kt1 - kt0) < 4 * math.hypot(se0, se1)


def test_wall_hits_are_the_flux_weighted_gas_velocities(base):
    """Whatever the velocity distribution, hits sample it weighted by |v|:
    <u> = <v^2>/<|v|> and <u^2> = <|v|^3>/<|v|>. Measured agreement 0.1 %; the
    Gaussian shortcut <u^2> = 2 kT is off by ~5 % (the gas is platykurtic)."""
    _, _, runs = base
    for r in runs:
        u = r.escapement_speeds()
        a = np.abs(r.velocity_samples())
        assert u.size > 40_000
        assert np.mean(u) == pytest.approx(np.mean(a**2) / np.mean(a), rel=0.015)
        assert np.mean(u**2) == pytest.approx(np.mean(a**3) / np.mean(a), rel=0.015)


def test_gas_velocity_distribution_is_lighter_tailed_than_maxwell_boltzmann(base):
    """A finding, kept as a regression check: the kurtosis of the velocities is ~2.7,
    not 3. In 1-D, equal-mass collisions (nearly) just swap velocities, so they do
    not thermalise; each velocity diffuses under the kicks and loses energy at a rate
    that grows like |v|^3, which trims the tails."""
    _, _, runs = base
    for r in runs:
        v = r.velocity_samples()
        kurt = np.mean(v**4) / np.mean(v**2) ** 2
        assert 2.5 < kurt < 2.9


def test_free_cooling():
    """No kicks: energy never rises, the loss is exactly the collision loss, and the
    early decay follows Haff's law T = T0 / (1 + c sqrt(T0) t / 2)^2 with
    c = 2 (N - 1)(1 - eps^2) / (sqrt(pi) L'). Haff assumes Gaussian velocities; the
    1-D gas narrows and cools more slowly (+8 % at t = 10, 20-seed s.e. 6 %)."""
    p = GasParams(restitution=0.99, kick_sd=0.0, initial_kT=1.0, steps=1000)
    c = 2 * (p.n_particles - 1) * (1 - p.restitution**2) / (math.sqrt(math.pi) * p.free_length)
    ratios = []
    for seed in range(20):
        r = simulate_gas(p, seed, energy_every=1)
        assert np.all(np.diff(r.energy) <= 1e-15)
        assert r.final_energy == pytest.approx(r.initial_energy - r.collision_loss, rel=1e-12)
        e0 = r.initial_energy / p.n_particles
        t0 = 2 * e0  # kT at t = 0
        t = p.steps * p.dt
        haff = t0 / (1 + c * math.sqrt(t0) * t / 2) ** 2
        ratios.append(2 * r.energy[-1] / haff)
    assert 0.9 < np.mean(ratios) < 1.25
    assert np.mean(ratios) > 1.0 - 4 * np.std(ratios) / math.sqrt(len(ratios))


def test_equilibrium_time_matches_mean_field_heating():
    """Cold start: first entry of the running energy into +/-10 % of its steady value.
    Mean-field heating predicts t = 101; one run scatters by ~60 %, 30 runs averaged 95."""
    p = GasParams()
    times = np.array([simulate_gas(p, s).equilibrium_time for s in range(12)])
    pred = predicted_heating_time(p, 0.1)
    assert pred == pytest.approx(101.3, abs=0.5)
    se = times.std(ddof=1) / math.sqrt(times.size)
    assert abs(times.mean() - pred) < 4 * se + 0.15 * pred


def test_min_wall_hits_extends_the_run_deterministically():
    p = GasParams(steps=20_000)
    a = simulate_gas(p, 4, min_wall_hits=1500)
    b = simulate_gas(p, 4, min_wall_hits=1500)
    assert a.steps > p.steps and a.escapement_speeds().size >= 1500
    assert a.steps == b.steps and a.hit_velocities.tolist() == b.hit_velocities.tolist()
    # the first 20,000 steps are the same run as without the extension
    c = simulate_gas(p, 4)
    n = c.hit_steps.size
    assert a.hit_velocities[:n].tolist() == c.hit_velocities.tolist()


@pytest.mark.parametrize(
    "changes", [{"wall_restitution": 0.99}, {"wall_restitution": 0.9, "restitution": 1.0}]
)
def test_steady_temperature_with_inelastic_walls(changes):
    """The balance with wall losses b = [(N-1)(1-eps^2)/sqrt(pi) + sqrt(2/pi)(1-e_w^2)]/L'
    (measured within 3 %)."""
    p = GasParams(**changes)
    kt, se, runs = steady(p)
    pred = predicted_temperature(p)
    assert abs(kt - pred) < 4 * se + 0.05 * pred
    for r in runs:
        assert r.wall_loss > 0
        assert (r.collision_loss + r.wall_loss) / r.kick_work == pytest.approx(1.0, abs=0.01)


def test_no_steady_state_means_no_equilibrium_search():
    elastic = simulate_gas(GasParams(restitution=1.0, steps=20_000), 1)
    cooling = simulate_gas(GasParams(kick_sd=0.0, initial_kT=1.0, steps=20_000), 1)
    for r in (elastic, cooling):
        assert not r.equilibrium_reached and r.equilibrium_step == 0
        assert r.escapement_speeds().size == r.wall_hits
        assert r.temperature == pytest.approx(2 * np.mean(r.energy))
        assert r.to_dict()["steady_state_expected"] is False
