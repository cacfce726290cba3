"""Time-error logs (phase data) read by ``load_period_record`` and ``horolab analyze``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from horolab.analysis.loading import load_period_record
from horolab.analysis.stability import stability
from horolab.cli import main
from horolab.errors import HorolabError
from horolab.io import write_table

RATE = 12.0  # s/day gained
TAU0 = 60.0  # one reading a minute


def clock_log(path, n=1500, seed=3, sigma_y=2e-6, ms=False):
    """A clock gaining RATE s/day with white frequency noise, logged every TAU0 s."""
    rng = np.random.default_rng(seed)
    t = 1.7e9 + TAU0 * np.arange(n)  # Unix time: any origin is fine
    y = RATE / 86400.0 + sigma_y * rng.standard_normal(n - 1)
    x = np.concatenate([[0.25], 0.25 + np.cumsum(y * TAU0)])  # + = ahead
    cols = {"time_s": t, ("time_error_ms" if ms else "time_error_s"): x * (1e3 if ms else 1)}
    cols["amplitude_deg"] = 280.0 + rng.standard_normal(n)
    write_table(path, cols)
    return t, x, y


def test_periods_are_the_time_to_count_one_interval(tmp_path):
    t, x, y = clock_log(tmp_path / "log.csv")
    rec = load_period_record(tmp_path / "log.csv", input="phase")
    dt, dx = np.diff(t), np.diff(x)
    np.testing.assert_allclose(rec.periods_s, TAU0 * dt / (dt + dx), rtol=1e-12)
    assert rec.reference_period_s == TAU0
    assert rec.input == "time-error log"
    np.testing.assert_allclose(rec.start_s, t[:-1] - t[0])
    assert "amplitude_deg" in rec.table
    # the same file is recognised without --input
    auto = load_period_record(tmp_path / "log.csv")
    np.testing.assert_array_equal(auto.periods_s, rec.periods_s)


def test_analyze_reads_a_gaining_clock_as_gaining(tmp_path, capsys):
    t, x, y = clock_log(tmp_path / "log.csv", ms=True)
    assert main(["analyze", str(tmp_path / "log.csv"), "--input", "phase", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # rate: the mean fractional frequency; its standard error σ_y/√n
    se = 86400.0 * 2e-6 / np.sqrt(y.size)
    assert d["rate_s_per_day"] == pytest.approx(RATE, abs=4 * se)
    assert d["reference_period_s"] == TAU0
    # Allan deviation: that of the logged phase, to first order in the rate (1.4e-4)
    ref = stability(x, TAU0)
    got = {round(r["tau_s"] / TAU0): r["adev"] for r in d["adev"]}
    for m, v in zip(ref.adev.af, ref.adev.value, strict=True):
        if int(m) in got:
            assert got[int(m)] == pytest.approx(v, rel=1e-3)
    assert got[1] == pytest.approx(2e-6, rel=4 / np.sqrt(y.size))


def test_a_losing_clock_has_a_negative_rate(tmp_path, capsys):
    t = np.arange(200) * 10.0
    y = -5.0 / 86400 + 1e-7 * np.random.default_rng(1).standard_normal(t.size - 1)
    x = np.r_[0.0, np.cumsum(10.0 * y)]  # loses 5 s/day
    write_table(tmp_path / "lose.csv", {"timestamp_s": t, "x_s": x})
    assert main(["analyze", str(tmp_path / "lose.csv"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["rate_s_per_day"] == pytest.approx(-5.0, abs=4 * 86400 * 1e-7 / np.sqrt(y.size))


@pytest.mark.parametrize(
    ("cols", "message"),
    [
        ({"time_s": [0.0, 1.0, 1.0, 2.0], "time_error_s": [0.0] * 4}, "increase strictly"),
        ({"time_s": [0.0, 1.0, 2.0, 3.0], "time_error_s": [0, 0, -5.0, 0]}, "went backwards"),
        ({"time_s": [0.0, 1.0, 2.0, 3.0], "error": [0.0] * 4}, "time-error column"),
        ({"time_s": [0.0, 1.0], "time_error_s": [0.0, 0.1]}, "at least 3"),
    ],
)
def test_bad_logs_are_user_errors(tmp_path, cols, message):
    write_table(tmp_path / "bad.csv", {k: np.asarray(v, float) for k, v in cols.items()})
    with pytest.raises(HorolabError, match=message):
        load_period_record(tmp_path / "bad.csv", input="phase")


def test_uneven_readings_are_noted(tmp_path):
    t = np.cumsum(np.r_[0.0, np.full(50, 10.0), [15.0], np.full(50, 10.0)])
    write_table(tmp_path / "u.csv", {"time_s": t, "time_error_s": np.zeros(t.size)})
    rec = load_period_record(tmp_path / "u.csv")
    assert any("vary" in n for n in rec.notes)
