"""`horolab reproduce --quick` and `horolab report`: files, data, reuse, and errors.

The quick figures run once per session (module fixture: one seed, and Fig. 5 over two); the
tests check the numbers inside the JSON and CSV against what the physics or the
construction fixes, not only that files exist. The claim rules themselves are tried
on both sides of their thresholds in test_claims.py.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from horolab.cli import main
from horolab.figures import FIGURE_NAMES, available, figure_module
from horolab.io import read_table


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("figures")
    quick = ["--quick", "--out", str(d), "--seed", "7"]
    assert main(["reproduce", "all", *quick, "--seeds", "1"]) == 0
    # Fig. 5 again over two seeds: seed index 0 is reused, its figure is drawn over both
    assert main(["reproduce", "accuracy-vs-entropy", *quick, "--seeds", "2"]) == 0
    assert main(["report", "--out", str(d)]) == 0
    return d


def numbers(out, name):
    return json.loads((out / name / f"{name}.json").read_text())["numbers"]


def test_every_figure_exists_and_writes_png_csv_json(out):
    assert set(available()) == set(FIGURE_NAMES)
    for name in FIGURE_NAMES:
        for ext in ("png", "csv", "json"):
            f = out / name / f"{name}.{ext}"
            assert f.is_file() and f.stat().st_size > 0, f
        assert (out / name / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        meta = json.loads((out / name / f"{name}.json").read_text())
        assert meta["quick"] is True and meta["seed"] == 7 and meta["caption"]
        assert meta["seeds"] == (2 if name == "accuracy-vs-entropy" else 1)
        assert getattr(figure_module(name), "SEEDED", True) in (True, False)
        assert len(meta.get("numbers_by_seed", [None])) == meta["seeds"]
        assert len(read_table(out / name / f"{name}.csv")) >= 2


def test_period_minimum_is_where_the_first_order_theory_puts_it(out):
    n = numbers(out, "period-vs-torque")
    for q in ("1000", "2000", "4000"):
        m = n[f"Q={q}"]
        # describing-function estimate A_min² = α_r² + 16/(Qα_r)²: its first-order
        # error is O(A/(Qα_r)), a few per cent here
        assert m["torque_at_min_Nm"] == pytest.approx(m["predicted_torque_at_min_Nm"], rel=0.1)
        assert m["torque_at_min_Nm"] > m["threshold_torque_Nm"]
        assert m["amplitude_at_min_rad"] > 0.05  # above α_r: the clock runs there
        # the width compared is relative (in ln M_F0), with an error from the fit
        assert m["relative_width"] == pytest.approx(m["width_Nm"] / m["torque_at_min_Nm"])
        assert 0 < m["relative_width_stderr"] < m["relative_width"]


def test_accuracy_vs_entropy_regions_and_slope(out):
    n = numbers(out, "accuracy-vs-entropy")
    for q in ("Q=1000", "Q=4000"):
        assert n[q]["running_points"] >= 5
        assert math.isfinite(n[q]["slope_loglog"]) and n[q]["slope_loglog"] > 0
    # region 1 exists for Q = 1000 (threshold ≈ 0.0385 N cm) and ends at larger ΔS
    # than for Q = 4000 (threshold ≈ 0.0096 N cm), whose lowest torques also stop
    assert n["Q=1000"]["region1_end_J_per_K"] > n["Q=4000"]["region1_end_J_per_K"]
    table = read_table(out / "accuracy-vs-entropy" / "accuracy-vs-entropy.csv")
    ok = table["counts_time"] == 1
    s = table["entropy_per_period_J_per_K"][ok]
    # measured ΔS equals the escapement's 4 M_F0 α_r / T in steady state
    np.testing.assert_allclose(s, 4 * table["torque_Nm"][ok] * 0.05 / 300.0, rtol=2e-3)
    assert n["N_ratio_Q4000_over_Q1000_at_equal_entropy"] > 1


def test_linear_noise_theory_predicts_n_where_phase_diffusion_dominates(out):
    """Fig. 5's theory line: no fitted parameter, within N's error at small amplitude.

    Where the amplitude term is under 10 % the periods are nearly independent (phase
    diffusion is white), so each run's N error is honest; the mean of N_sim/N_theory
    over those points (seed 0, both Q) must be 1 within 3 standard errors (±12 %).
    """
    t = read_table(out / "accuracy-vs-entropy" / "accuracy-vs-entropy.csv")
    ok = (t["counts_time"] == 1) & np.isfinite(t["accuracy_N_theory"])
    ok &= t["accuracy_N_theory"] > 0.9 * t["accuracy_N_theory_phase_only"]
    assert ok.sum() >= 5
    logs = np.log(t["accuracy_N"][ok] / t["accuracy_N_theory"][ok])
    rel = t["accuracy_N_stderr"][ok] / t["accuracy_N"][ok]
    assert abs(float(np.mean(logs))) < 3 * math.sqrt(float(np.sum(rel**2))) / ok.sum()
    # and the error bars drawn are the spread over the seeds
    assert np.isfinite(t["accuracy_N_stderr_over_seeds"][ok]).all()


def test_chronometer_supplies_the_grasshoppers_energy_per_period(out):
    # its torques are set so that M_c·2δ = 4·M_F0·α_r: equal ΔS at every running point
    t = read_table(out / "escapements" / "escapements.csv")
    g, c = t["series"] == "grasshopper", t["series"] == "chronometer"
    both = (t["counts_time"][g] == 1) & (t["counts_time"][c] == 1)
    assert both.sum() >= 4
    s_g = t["entropy_per_period_J_per_K"][g][both]
    s_c = t["entropy_per_period_J_per_K"][c][both]
    np.testing.assert_allclose(s_c, s_g, rtol=0.02)


def test_dimension_estimator_is_calibrated_on_curves_of_known_dimension(out):
    n = numbers(out, "dimension-vs-length")
    cal = n["calibration"]
    rw, fbm = cal["random walk (D = 1.5)"], cal["fBm H = 0.8 (D = 1.2)"]
    # DFA recovers the Hurst exponent the calibration curves were made with
    assert rw["hurst_dfa"] == pytest.approx(0.5, abs=0.1)
    assert fbm["hurst_dfa"] == pytest.approx(0.8, abs=0.1)
    # a smoother curve (higher H) must come out with a lower box-counting D
    assert fbm["converged_dimension"] < rw["converged_dimension"] - 0.05
    for name in ("Maxwell–Boltzmann", "Gaussian"):
        d = n[name]
        assert d["dimension_at_shortest_length"] < d["converged_dimension"]


def test_gas_collision_count_is_reported_but_not_judged(out):
    n = numbers(out, "gas-velocities")
    assert n["collisions"] > 0 and n["best_fit"] in n["fits"]
    table = json.loads((out / "report.json").read_text())["claims"]
    (row,) = [r for r in table if "collisions" in r["statement"]]
    assert row["reproduced"] is None and row["basis"] == "gas run"


def test_report_json_verdicts_rest_on_what_supports_them(out):
    table = json.loads((out / "report.json").read_text())
    keys = {"figure", "statement", "paper_value", "value", "uncertainty", "reproduced",
            "rule", "basis", "seeds"}  # fmt: skip
    assert len(table["claims"]) >= 20
    for row in table["claims"]:
        assert keys <= set(row) and row["rule"]
        assert row["reproduced"] in (True, False, None)
        if row["basis"] == "measured clock":  # no --recording was given
            assert row["reproduced"] is None and "recording" in row["reason"]
        if row["reproduced"] is not None and row["basis"] == "simulation":
            assert row["seeds"] in (1, 2)
        if row["reproduced"] is False:
            assert row["reason"]


def test_rerun_reuses_simulations_and_report(out, capsys):
    args = ["reproduce", "escapements", "--quick", "--out", str(out), "--seed", "7", "--seeds", "1"]
    assert main(args) == 0
    meta = json.loads((out / "escapements" / "escapements.json").read_text())
    assert meta["simulations_run"] == 0 and meta["simulations_cached"] > 0
    assert main(["report", "--out", str(out)]) == 0
    html = (out / "report.html").read_text()
    for name in FIGURE_NAMES:
        assert f"id='{name}'" in html
    assert "reproduced?" in html and "data:image/png;base64," in html


def test_reproduce_errors(tmp_path, capsys):
    assert main(["reproduce", "nonsense", "--quick", "--out", str(tmp_path / "x")]) == 2
    (tmp_path / "user").mkdir()
    (tmp_path / "user" / "precious.txt").write_text("mine")
    assert main(["reproduce", "gas-velocities", "--quick", "--out", str(tmp_path / "user")]) == 2
    assert "not empty" in capsys.readouterr().err
    assert (tmp_path / "user" / "precious.txt").read_text() == "mine"
    assert main(["report", "--out", str(tmp_path / "empty")]) == 2
    assert (
        main(["reproduce", "escapements", "--quick", "--seeds", "0", "--out", str(tmp_path / "s")])
        == 2
    )
    assert "--seeds 0" in capsys.readouterr().err


def test_a_recording_gets_a_twin_for_the_simulated_panels(tmp_path):
    """With --recording, the simulated histogram runs the twin fitted to that recording
    (noise and Q of the LEGO model fitted, length from its mean period), not the preset."""
    wav = tmp_path / "clock.wav"
    assert main(["synth-audio", str(wav), "--period", "1.8", "--rate-s-per-day", "40",
                 "--jitter-s", "3e-4", "--duration", "400", "--seed", "2"]) == 0  # fmt: skip
    out = tmp_path / "r"
    args = ["reproduce", "period-histogram", "--quick", "--seeds", "1", "--out", str(out)]
    assert main([*args, "--recording", str(wav)]) == 0
    n = numbers(out, "period-histogram")
    assert n["simulated_model"] == "twin fitted to the recording"
    twin = n["twin_parameters"]
    assert {"noise.amplitude_Nm", "pendulum.quality_factor", "pendulum.length_m"} <= set(twin)
    # the twin's length gives the recording's (fast) mean period, not the preset's 1.8 s
    meas, sim = n["measured"]["mean_period_s"], n["simulated"]["mean_period_s"]
    assert sim == pytest.approx(meas, rel=2e-4) and abs(meas - 1.8) > 5e-4


def test_a_figure_asks_for_more_seeds_only_under_the_paper_grade_default(tmp_path):
    import types

    import matplotlib.pyplot as plt

    from horolab.figures.base import Context
    from horolab.figures.run import compute_seeds

    def compute(ctx):
        return types.SimpleNamespace(figure=plt.figure(), replicate=ctx.replicate)

    module = types.SimpleNamespace(compute=compute, PAPER_SEEDS=5)

    def seeds(**kw) -> list[int]:
        outs = compute_seeds(module, Context(tmp_path, **kw))
        for o in outs:
            plt.close(o.figure)
        return [o.replicate for o in outs]

    assert seeds(seeds=3, default_seeds=True) == [0, 1, 2, 3, 4]  # the figure's own
    assert seeds(seeds=3) == [0, 1, 2]  # the user's --seeds stands
    assert seeds(seeds=3, default_seeds=True, quick=True) == [0, 1, 2]
    assert seeds(seeds=1, default_seeds=True) == [0]  # one seed: no spread to judge on


def test_each_figure_says_how_its_clocks_were_integrated(out):
    """The manifest and each figure's JSON name the scheme and step of every clock the
    figure ran: Fig. 1b's steady states and Fig. 5 by RK4 with events, Fig. 3 at the
    paper's 20 µs, the gas figure no clock at all."""
    manifest = json.loads((out / ".horolab-reproduce.json").read_text())["figures"]
    assert manifest["period-vs-torque"]["integration"] == [
        "RK4 with events (Δt-invariant), Δt = 2 ms"
    ]
    assert manifest["accuracy-vs-entropy"]["integration"] == [
        "RK4 with events (Δt-invariant), Δt = 5 ms"
    ]
    assert manifest["period-histogram"]["integration"] == ["fixed-step Verlet, Δt = 20 µs"]
    assert manifest["gas-velocities"]["integration"] == []
    meta = json.loads((out / "escapements" / "escapements.json").read_text())
    assert meta["integration"] == manifest["escapements"]["integration"] != []
