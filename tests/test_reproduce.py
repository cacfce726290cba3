"""`horolab reproduce --quick` and `horolab report`: files, data, reuse, and errors.

The quick figures run once per session (module fixture, two seeds per figure); the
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
    assert main(["reproduce", "all", "--quick", "--out", str(d), "--seed", "7", "--seeds", "2"]) == 0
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
        seeded = getattr(figure_module(name), "SEEDED", True)
        assert meta["seeds"] == (2 if seeded else 1)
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


def test_chronometer_matches_grasshopper_within_noise(out):
    n = numbers(out, "escapements")
    assert 0.5 < n["N_ratio_chronometer_over_grasshopper_at_equal_entropy"] < 2


def test_histograms_widen_with_lower_q_and_higher_kt(out):
    n = numbers(out, "histogram-q-kt")
    sq = [n["Q"][k]["std_period_s"] for k in ("750", "1500", "3000")]
    assert sq[0] > sq[2]
    sk = [n["kT"][k]["std_period_s"] for k in ("0.45", "0.9", "1.8")]
    assert sk[2] > sk[0]


def test_dimension_vs_length(out):
    n = numbers(out, "dimension-vs-length")
    for name in ("Maxwell–Boltzmann", "Gaussian"):
        d = n[name]
        assert 1.0 < d["converged_dimension"] < 2.0
        assert d["dimension_at_shortest_length"] < d["converged_dimension"]
        assert 0 < d["hurst_dfa"] < 1


def test_gas_velocities(out):
    n = numbers(out, "gas-velocities")
    assert 2.4e4 < n["collisions"] < 3.6e4  # the paper: ≈ 3·10⁴
    assert n["best_fit"] in n["fits"]
    for f in n["fits"].values():
        assert 0 <= f["ks_pvalue_eff"] <= 1


def test_rerun_reuses_simulations_and_report(out, capsys):
    assert main(["reproduce", "escapements", "--quick", "--out", str(out), "--seed", "7"]) == 0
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
