"""``horolab fit``: recovery of known parameters, honest intervals, the twin, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from horolab.cli import main
from horolab.config import apply_set, clock_from_config, load_config_file, load_preset
from horolab.fit import fit, linear_period_model

TRUTH = {"noise.std_Nm": 1e-3, "pendulum.quality_factor": 4000.0}


def _config(*sets: str) -> dict:
    cfg = load_preset("fig5")
    for s in sets:
        cfg = apply_set(cfg, s)
    return cfg


def test_intervals_cover_the_truth_on_the_models_own_law():
    """Twelve series from the linear model (an independent ARMA generator) at the
    truth, each fitted from a start away from it: each 90 % interval holds the truth
    in at least 8 of 12 (P(≤ 7) = 0.4 % for honest intervals), and every interval is
    constrained (the fig5 clock's amplitude channel makes Q identifiable)."""
    cfg = _config()
    model = linear_period_model(clock_from_config(cfg))
    start = _config("noise.std_Nm=0.003", "pendulum.quality_factor=1000")
    covered = dict.fromkeys(TRUTH, 0)
    for trial in range(12):
        periods = model.simulate(1000, np.random.default_rng(100 + trial))
        r = fit(periods, start, seed=trial, steps=200, walkers=12, simulate_twin=False)
        for key, truth in TRUTH.items():
            p = r.parameters[key]
            assert p["constrained"], (key, p)
            covered[key] += p["ci_low"] <= truth <= p["ci_high"]
    assert min(covered.values()) >= 8, covered


def test_the_interval_is_the_posteriors_widened_about_its_median(monkeypatch):
    """The reported interval is the posterior's 5–95 % interval widened by the
    calibration factor about the median on the prior's scale, each side by its own
    length, and clipped to the prior; a fit's intervals are exactly that."""
    from horolab.fit import api

    monkeypatch.setattr(api, "INTERVAL_WIDENING", 1.5)
    assert api.widened_interval(0.0, -1.0, 2.0, (-10.0, 10.0)) == (-1.5, 3.0)
    assert api.widened_interval(0.0, -1.0, 2.0, (-1.2, 2.5)) == (-1.2, 2.5)
    cfg = _config()
    periods = linear_period_model(clock_from_config(cfg)).simulate(600, np.random.default_rng(3))
    r = fit(periods, cfg, seed=2, steps=60, walkers=8, simulate_twin=False, gof_replicas=0)
    for key in TRUTH:
        p = r.parameters[key]
        m, lo, hi = (math.log(p[k]) for k in ("estimate", "posterior_q05", "posterior_q95"))
        assert math.log(p["ci_low"]) == pytest.approx(m - 1.5 * (m - lo), abs=1e-12)
        assert math.log(p["ci_high"]) == pytest.approx(m + 1.5 * (hi - m), abs=1e-12)
        assert "1.5x" in r.method["interval"]


def test_an_unidentifiable_parameter_says_so():
    """A chronometer (no escapement error) with a small swing at low Q: the amplitude's
    memory (≈ Q/2π periods) feeds too little into the period through the circular
    error alone, so only q/A*² is seen, and Q's interval is the prior's."""
    cfg = _config(
        "escapement.kind=chronometer",
        "escapement.torque_Nm=0.01",
        "escapement.half_width_rad=0.02",
        "pendulum.quality_factor=100",
        "noise.std_Nm=0.003",
    )
    model = linear_period_model(clock_from_config(cfg))
    ac = model.autocovariance(1)
    assert ac[1] / ac[0] < 1e-3  # the periods are all but independent
    periods = model.simulate(1000, np.random.default_rng(5))
    free = ["noise.std_Nm", "pendulum.quality_factor=50:500"]
    r = fit(periods, cfg, free, seed=1, steps=200, walkers=12, simulate_twin=False)
    q = r.parameters["pendulum.quality_factor"]
    assert not q["constrained"] and "prior" in q["note"]


def test_goodness_of_fit_rejects_a_wrong_model():
    """Periods with a slow wander the model cannot make (a drift of the rate) are
    rejected, while the model's own series is not."""
    cfg = _config()
    model = linear_period_model(clock_from_config(cfg))
    rng = np.random.default_rng(9)
    good = model.simulate(2000, rng)
    sd = math.sqrt(model.period_variance_s2())
    bad = good + 3 * sd * np.sin(np.arange(2000) * 2 * np.pi / 50)
    ok = fit(good, cfg, seed=1, steps=150, walkers=12, simulate_twin=False).goodness_of_fit
    ko = fit(bad, cfg, seed=1, steps=150, walkers=12, simulate_twin=False).goodness_of_fit
    assert ok["p_value"] > 0.01
    assert ko["p_value"] == pytest.approx(1 / (ko["replicas"] + 1))  # beyond every replica


def test_the_refitted_bootstrap_gives_uniform_p_values_on_the_models_own_law():
    """Forty series of the linear model (its own ARMA generator), each fitted by its
    maximum and tested with the refitted bootstrap: the share of p < 0.25 is within
    three binomial standard errors of 0.25, and the p-values pass a KS test against
    the uniform law. Scoring the replicas against the measured series' own fit
    instead (no refit) gives a higher mean p-value on the same series: that is the
    conservatism the refit removes."""
    from scipy import stats

    from horolab.fit.api import (
        _log_expected_jacobian,
        _maximise,
        _Posterior,
        calibrate_length,
        spectral_test,
    )
    from horolab.fit.lna import Periodogram
    from horolab.fit.params import clip_inside, free_parameters, get_value

    cfg = _config("pendulum.quality_factor=1000")
    model = linear_period_model(clock_from_config(cfg))
    params = free_parameters(cfg, None)
    refit, fixed = [], []
    for trial in range(40):
        periods = model.simulate(800, np.random.default_rng(500 + trial))
        c = calibrate_length(cfg, float(periods.mean()))
        pg = Periodogram(periods)
        post = _Posterior(c, params, pg)
        u0 = clip_inside(
            params, np.array([q.to_internal(float(get_value(c, q.key))) for q in params])
        )
        u = _maximise(post, u0)
        jac = _log_expected_jacobian(post, u)
        args = (pg, post.model(u), len(params))
        refit.append(spectral_test(*args, np.random.default_rng(trial), 59, jac)["p_value"])
        fixed.append(spectral_test(*args, np.random.default_rng(trial), 59)["p_value"])
    refit = np.array(refit)
    share = float(np.mean(refit < 0.25))
    assert abs(share - 0.25) <= 3 * math.sqrt(0.25 * 0.75 / refit.size), share
    assert stats.kstest(refit, "uniform").pvalue > 0.01
    assert np.mean(fixed) > np.mean(refit)


@pytest.fixture(scope="module")
def small_clock(tmp_path_factory):
    """A quick clock (T ≈ 1 s, Q = 300, strong noise) simulated in full: the 'measured' data."""
    d = tmp_path_factory.mktemp("fit")
    sets = [
        "pendulum.length_m=0.25",
        "pendulum.quality_factor=300",
        "noise.std_Nm=0.01",
        "escapement.torque_Nm=0.001",
    ]
    args = ["simulate", "--preset", "fig5", "--periods", "400", "--seed", "3"]
    for s in sets:
        args += ["--set", s]
    assert main([*args, "--out", str(d / "m.csv")]) == 0
    return d, sets


def test_fit_command_end_to_end(small_clock, capsys):
    """The full path: a simulated clock fitted from a starting model 3x off, the truth
    inside the intervals, the twin's statistics within the twins' spread of the
    measured ones, and a TOML twin that simulate reads."""
    d, sets = small_clock
    start = [s for s in sets if not s.startswith(("noise", "pendulum.quality"))]
    start += ["noise.std_Nm=0.03", "pendulum.quality_factor=100"]
    args = ["fit", str(d / "m.csv"), "--preset", "fig5", "--seed", "2", "--twins", "8"]
    args += ["--steps", "200", "--json", "--out", str(d / "twin.toml"), "--plot", str(d / "plots")]
    for s in start:
        args += ["--set", s]
    capsys.readouterr()
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    std = out["parameters"]["noise.std_Nm"]
    assert std["ci_low"] <= 0.01 <= std["ci_high"]
    q = out["parameters"]["pendulum.quality_factor"]
    assert q["ci_low"] <= 300 <= q["ci_high"]
    assert out["parameters"]["pendulum.length_m"]["estimate"] == pytest.approx(0.25, rel=1e-3)
    names = {row["name"] for row in out["statistics"]}
    assert {"mean_period_s", "std_period_s", "excess_kurtosis", "lag1_autocorrelation"} <= names
    assert sum(n.startswith("adev_m") for n in names) >= 3
    # the measured value inside the twins' prediction interval: their spread is estimated
    # from the 8 twins, so Student's t with 7 degrees of freedom at the two-sided level
    # of 4 standard deviations (6.3e-5), times sqrt(1 + 1/8) (8.98 spreads; a bare 4
    # spreads would fail a clock drawn from the model 0.7 % of the time per statistic)
    limit = stats.t.isf(stats.norm.sf(4.0), 7) * math.sqrt(1 + 1 / 8)
    for row in out["statistics"]:
        if row["name"] in ("std_period_s", "adev_m1", "adev_m4"):
            assert abs(row["measured"] - row["twin"]) < limit * row["twin_sd"], row
    assert {"statistic", "dof", "p_value"} <= set(out["goodness_of_fit"])
    assert sorted(p.name for p in (d / "plots").iterdir()) == [
        "fit_adev.png",
        "fit_histogram.png",
        "fit_posterior.png",
    ]
    twin = load_config_file(d / "twin.toml")
    assert twin["noise"]["std_Nm"] == pytest.approx(std["estimate"])
    assert main(["simulate", "--config", str(d / "twin.toml"), "--periods", "5", "--json"]) == 0


def test_same_seed_same_fit_with_workers(small_clock, capsys):
    """The twins through local worker processes give the same numbers as in-process."""
    d, _ = small_clock
    base = ["fit", str(d / "m.csv"), "--preset", "fig5", "--seed", "4", "--twins", "4"]
    base += ["--steps", "60", "--json", "--set", "pendulum.length_m=0.25"]
    outs = []
    for extra in ([], ["--workers", "2"]):
        capsys.readouterr()
        assert main(base + extra) == 0
        outs.append(json.loads(capsys.readouterr().out))
    assert outs[0]["statistics"] == outs[1]["statistics"]
    assert outs[0]["parameters"] == outs[1]["parameters"]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--free", "noise.bogus"], "has no key 'bogus'"),
        (["--free", "pendulum.quality_factor=-5:10"], "outside what"),
        (["--free", "pendulum.quality_factor=10:5"], "LO < HI"),
        (["--free", "pendulum.quality_factor=a:5"], "not a number"),
        (["--free", "pendulum.length_m"], "--fixed-length"),
        (["--free", "noise.kind"], "has no key 'kind'"),
        (["--free", "escapement.form"], "is not a number"),
        (["--set", "noise.kind=none"], "no noise to fit"),
        (["--set", "noise.kind=gas"], "cannot be fitted"),
        (["--twins", "1"], "--twins"),
        (["--steps", "0"], "--steps"),
        (["--workers", "0"], "--workers"),
        (["--reference-period", "-1"], "--reference-period"),
        (["--free", "pendulum.quality_factor", "--free", "pendulum.quality_factor"], "twice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(small_clock, capsys, extra, needle):
    d, _ = small_clock
    capsys.readouterr()
    assert main(["fit", str(d / "m.csv"), "--preset", "fig5", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


def test_too_few_periods_and_unwritable_outputs(tmp_path, capsys):
    short = tmp_path / "short.csv"
    short.write_text("period_s\n" + "\n".join(str(2 + 1e-6 * i) for i in range(50)) + "\n")
    cases = [
        ([str(short)], "too few to fit"),
        ([str(tmp_path / "missing.csv")], "missing.csv"),
        ([str(short), "--out", str(tmp_path / "no" / "twin.toml")], "does not exist"),
    ]
    (tmp_path / "plotfile").write_text("x")
    cases.append(([str(short), "--plot", str(tmp_path / "plotfile")], "not a folder"))
    for args, needle in cases:
        capsys.readouterr()
        assert main(["fit", *args]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and needle in err, err


def test_fit_reads_a_recording(small_clock, tmp_path, capsys):
    """A recording made from the simulated clock's own ticks (synth-audio) is read as
    listen reads it, and its fit finds the noise that made the ticks."""
    d, sets = small_clock
    args = ["simulate", "--preset", "fig5", "--periods", "300", "--seed", "8"]
    for s in sets:
        args += ["--set", s]
    ticks, wav = tmp_path / "ticks.csv", tmp_path / "clock.wav"
    assert main([*args, "--ticks-out", str(ticks)]) == 0
    assert main(["synth-audio", str(wav), "--ticks", str(ticks), "--seed", "1"]) == 0
    capsys.readouterr()
    fit_args = ["fit", str(wav), "--preset", "fig5", "--seed", "3", "--twins", "4"]
    fit_args += ["--steps", "150", "--json", "--set", "pendulum.length_m=0.25"]
    fit_args += ["--set", "escapement.torque_Nm=0.001"]
    assert main(fit_args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["measured"]["kind"].startswith("recording")
    assert out["method"]["periods"] >= 250
    std = out["parameters"]["noise.std_Nm"]
    assert std["ci_low"] <= 0.01 <= std["ci_high"]


@pytest.mark.parametrize(
    "sizes, needle",
    [
        ({"gof_replicas": -1}, "gof_replicas = -1"),
        ({"gof_replicas": 2.5}, "gof_replicas = 2.5"),
        ({"twins": 1}, "twins = 1"),
        ({"walkers": 10**6}, "walkers"),
        ({"steps": "many"}, "steps"),
    ],
)
def test_fit_refuses_sizes_outside_their_limits(sizes, needle):
    from horolab.errors import HorolabError

    periods = np.random.default_rng(1).normal(2.0, 1e-5, 300)
    with pytest.raises(HorolabError, match=needle) as info:
        fit(periods, _config(), simulate_twin=False, **sizes)
    assert "\n" not in str(info.value)
