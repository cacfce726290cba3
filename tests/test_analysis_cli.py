"""``horolab analyze`` end to end: simulated and measured inputs, JSON, plots, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from horolab.analysis import analyze_periods
from horolab.cli import main
from horolab.io import to_json, write_table

REQUIRED = {
    "periods",
    "mean_period_s",
    "std_period_s",
    "skewness",
    "excess_kurtosis",
    "accuracy_N",
    "rate_s_per_day",
    "box_dimension",
    "higuchi_dimension",
    "hurst_dfa",
    "hurst_rs",
    "adev",
    "mdev",
    "tdev",
}
PLOTS = {
    "histogram.png",
    "total_error.png",
    "box_counting.png",
    "dimension_vs_length.png",
    "allan_deviation.png",
}


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    path = tmp_path_factory.mktemp("sim") / "run.csv"
    rc = main(
        ["simulate", "--preset", "fig5", "--periods", "200", "--seed", "4", "--out", str(path)]
    )
    assert rc == 0
    return path


def _run(capsys, *argv):
    rc = main(["analyze", *map(str, argv)])
    out, err = capsys.readouterr()
    return rc, out, err


def test_simulated_run_agrees_with_its_summary(simulated, capsys):
    rc, out, err = _run(capsys, simulated, "--json")
    assert rc == 0, err
    rep = json.loads(out)
    assert REQUIRED <= set(rep)
    assert rep["periods"] == 200
    summary = json.loads(simulated.with_name("run.csv.json").read_text())["summary"]
    assert rep["mean_period_s"] == pytest.approx(summary["mean_period_s"], rel=1e-12)
    assert rep["accuracy_N"] == pytest.approx(summary["accuracy_N"], rel=1e-9)
    check = rep["summary_check"]
    assert check["agrees"], check
    assert {r["key"] for r in check["rows"]} >= {"mean_period_s", "entropy_per_period_J_per_K"}
    ent = rep["entropy"]
    # small amplitude (0.23 rad): the measured dissipation per period is the paper's
    # formula times 2 pi to within the pendulum's anharmonicity (A^2/16 ~ 0.3 %)
    assert ent["measured_over_paper_per_period"] == pytest.approx(1.0, abs=0.01)
    assert abs(ent["balance_residual_relative"]) < 1e-6
    for rec in rep["adev"]:
        assert rec["ci_low"] <= rec["adev"] <= rec["ci_high"]
    assert rep["adev"][0]["tau_s"] == pytest.approx(rep["mean_period_s"])
    assert rep["skipped"] == {}


def test_text_report_and_plots(simulated, tmp_path, capsys):
    plots = tmp_path / "plots"
    rc, out, err = _run(capsys, simulated, "--plot", plots, "--reference-period", 2.0)
    assert rc == 0, err
    assert "Accuracy" in out and "box counting" in out and "Stability" in out
    assert {p.name for p in plots.iterdir()} == PLOTS
    for p in plots.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rc, out, err = _run(capsys, simulated, "--plot", plots)
    assert rc == 2 and "--force" in err and len(err.strip().splitlines()) == 1
    rc, _, err = _run(capsys, simulated, "--plot", plots, "--force")
    assert rc == 0, err


def test_one_column_inputs(tmp_path, capsys):
    rng = np.random.default_rng(0)
    periods = 1.8 + 0.009 * rng.standard_normal(300)
    ticks = 100.0 + np.concatenate([[0.0], np.cumsum(periods)])

    def lines(values):
        return "\n".join(repr(float(v)) for v in values) + "\n"

    (tmp_path / "ticks.csv").write_text(lines(ticks))
    (tmp_path / "periods.csv").write_text(lines(periods))
    (tmp_path / "named.csv").write_text("tick_time_s\n" + lines(ticks))
    for name in ("ticks.csv", "periods.csv", "named.csv"):
        rc, out, err = _run(capsys, tmp_path / name, "--json", "--surrogates", 0)
        assert rc == 0, err
        rep = json.loads(out)
        assert rep["periods"] == 300
        assert rep["mean_period_s"] == pytest.approx(periods.mean(), rel=1e-12)
    rc, out, err = _run(capsys, tmp_path / "ticks.csv", "--json", "--input", "periods")
    assert rc == 0 and json.loads(out)["periods"] == 301
    rc, out, _ = _run(capsys, tmp_path / "ticks.csv", "--json", "--ticks-per-period", 2)
    assert json.loads(out)["mean_period_s"] == pytest.approx(2 * periods.mean(), rel=1e-2)


@pytest.mark.parametrize(
    "content, message",
    [
        ("period_s\n1.0\n1.1\n0.9\n", "at least 10 periods"),
        ("period_s\n" + "1.0\n" * 20 + "-1.0\n", "zero or negative"),
        ("period_s\n" + "1.0\n" * 20 + "nan\n", "NaN"),
        ("start_s,period_s\n" + "0,1.0\n" * 20 + "21,\n", "NaN"),
        ("a,b\n1,2\n3,4\n", "no period column"),
        ("speed\n1\n2\n3\n", "periods or tick times"),
        ("period_s\n1.0\nabc\n", "not numeric"),
        ("", "empty"),
    ],
)
def test_bad_files_give_one_line_and_exit_2(tmp_path, capsys, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    rc, out, err = _run(capsys, path)
    assert rc == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and message in err, err


def test_bad_options_and_missing_file(tmp_path, capsys):
    rc, _, err = _run(capsys, tmp_path / "nope.csv")
    assert rc == 2 and "no such file" in err
    path = tmp_path / "p.csv"
    write_table(path, {"period_s": 1.0 + 0.01 * np.random.default_rng(1).standard_normal(100)})
    for argv, msg in (
        (["--reference-period", "0"], "--reference-period"),
        (["--box-k-max", "0"], "k_max"),
        (["--bins", "0"], "--bins"),
        (["--ticks-per-period", "0"], "--ticks-per-period"),
    ):
        rc, _, err = _run(capsys, path, *argv)
        assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1, err


def test_short_records_say_how_much_each_part_needs():
    p = 1.0 + 0.01 * np.random.default_rng(2).standard_normal(30)
    rep = analyze_periods(p, n_surrogates=0)
    assert "needs at least 64" in rep.skipped["hurst_dfa"]
    assert "needs at least 128" in rep.skipped["hurst_rs"]
    assert rep.box_counting is not None and rep.stability is not None
    d = json.loads(to_json(rep.to_dict()))
    assert d["hurst_dfa"] is None and d["periods"] == 30


@pytest.mark.parametrize("n", [30, 60_000])
def test_two_threads_give_the_report_of_one(n, monkeypatch):
    """The sections computed on two threads (long series) give the very report of one
    thread, skips in the order of SECTIONS; 30 periods (several skips) are forced onto
    two threads, with the histogram slowed so that the other thread, from the end,
    computes (and skips) first."""
    import dataclasses
    import time

    import horolab.analysis.report as R

    p = 2.0 + 1e-5 * np.random.default_rng(4).standard_normal(n)
    if n < R.THREADED_FROM:
        monkeypatch.setattr(R, "THREADED_FROM", 1)
        first = R._BY_NAME["histogram"]  # nothing depends on it

        def slow(i, s, compute=first.compute):
            time.sleep(0.3)
            return compute(i, s)

        monkeypatch.setitem(R._BY_NAME, first.name, dataclasses.replace(first, compute=slow))
    both = analyze_periods(p, n_surrogates=4)
    monkeypatch.setattr(R, "THREADED_FROM", 10**12)
    one = analyze_periods(p, n_surrogates=4)
    assert to_json(both.to_dict()) == to_json(one.to_dict())
    order = [sec.name for sec in R.SECTIONS if sec.name in one.skipped]
    assert list(both.skipped) == list(one.skipped) == order
    assert len(one.skipped) >= (3 if n == 30 else 1)  # (entropy needs a simulated run)
