"""``horolab simulate`` end to end: outputs, sidecars, overwrite protection, errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from horolab.cli import main
from horolab.io import read_table

FAST = ["--set", "integration.dt_s=2e-4", "--set", "integration.transient_periods=2"]


def test_json_summary_agrees_with_its_table_and_with_the_energy_balance(tmp_path, capsys):
    """The summary's numbers against what is independent of it: the per-period table the
    same run wrote (N from its periods), and the noiseless energy budget of the model —
    the grasshopper relay does 4·M_F0·α_r of work a period, and in the steady state all of
    it leaves as heat, so T·ΔS = 4·M_F0·α_r (the paper's W = T ΔS)."""
    out = tmp_path / "run.csv"
    argv = ["simulate", "--preset", "fig5", "--periods", "20", "--seed", "4", "--json", *FAST]
    assert main([*argv, "--out", str(out)]) == 0
    s = json.loads(capsys.readouterr().out)
    for key in (
        "periods",
        "mean_period_s",
        "std_period_s",
        "mean_amplitude_rad",
        "accuracy_N",
        "energy_in_per_period_J",
        "energy_dissipated_per_period_J",
        "entropy_per_period_J_per_K",
        "entropy_paper_J_per_K",
        "seed",
    ):
        assert key in s
    assert s["periods"] == 20 and s["seed"] == 4
    table = read_table(out)
    per = table["period_s"]
    assert per.size == 20
    assert s["accuracy_N"] == pytest.approx((per.mean() / per.std(ddof=1)) ** 2, rel=1e-12)
    # the energy budget: the relay switches when |α| first exceeds α_r within a step, so
    # each of its two switches a period is late by at most ω0·A·Δt in angle, and the work
    # per period is off by at most 2·M_F0·ω0·A·Δt, relative ω0·A·Δt / (2 α_r)
    esc = {"torque_Nm": 0.002, "alpha_r_rad": 0.05}  # the fig5 preset
    work = 4 * esc["torque_Nm"] * esc["alpha_r_rad"]
    omega0, dt = math.sqrt(9.81), 2e-4
    step_rel = omega0 * s["mean_amplitude_rad"] * dt / (2 * esc["alpha_r_rad"])
    assert s["energy_in_per_period_J"] == pytest.approx(work, rel=step_rel)
    # steady state: what comes in leaves as heat at 300 K, up to the energy the pendulum
    # gains or loses over the run and the noise's work (the table's energy_change_J and
    # energy_noise_J, each a column of its own) and the step error above
    change = abs(float(np.mean(table["energy_change_J"])))
    noise = abs(float(np.mean(table["energy_noise_J"])))
    heat = s["entropy_per_period_J_per_K"] * 300.0
    assert heat == pytest.approx(work, rel=2 * step_rel + (change + noise) / work)
    # and the damping's loss agrees with the analytic loss of a free orbit of that
    # amplitude, up to the escapement's distortion of the orbit (its torque against
    # gravity's, M_F0 / (m g L A)), the spread of the amplitudes (D ∝ A²) and the step
    from horolab.config import load_preset
    from horolab.model import Pendulum

    pend = Pendulum(**load_preset("fig5")["pendulum"])
    amp = s["mean_amplitude_rad"]
    expected = pend.dissipation_per_cycle_J(amp)
    spread = float(np.std(table["amplitude_rad"]) / amp)
    distortion = esc["torque_Nm"] / (pend.gravity_torque_Nm * amp)
    assert s["energy_dissipated_per_period_J"] == pytest.approx(
        expected, rel=distortion + 2 * spread + spread**2 + 2 * step_rel
    )


def test_out_writes_table_and_sidecar_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "run.csv"
    ticks = tmp_path / "ticks.csv"
    args = [
        "simulate",
        "--preset",
        "lego",
        "--periods",
        "12",
        "--seed",
        "9",
        *FAST,
        "--out",
        str(out),
        "--ticks-out",
        str(ticks),
    ]
    assert main(args) == 0
    table = read_table(out)
    for col in ("start_s", "period_s", "amplitude_rad", "energy_in_J", "energy_dissipated_J"):
        assert col in table and len(table[col]) == 12
    meta = json.loads((tmp_path / "run.csv.json").read_text())
    assert meta["seed"]["entropy"] == 9
    assert meta["config"]["pendulum"]["mass_kg"] == 0.3
    assert meta["config"]["integration"]["dt_s"] == 2e-4
    tk = read_table(ticks)
    assert set(np.unique(tk["side"])) == {-1, 1}
    before = out.read_text()
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "exists; pass --force" in err and len(err.strip().splitlines()) == 1
    assert out.read_text() == before
    assert main([*args, "--force"]) == 0
    assert out.read_text() == before  # same seed, same result


def test_parquet_output(tmp_path):
    out = tmp_path / "run.parquet"
    assert main(["simulate", "--periods", "5", "--seed", "1", *FAST, "--out", str(out)]) == 0
    assert len(read_table(out)["period_s"]) == 5


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--set", "pendulum.length_m=-1"],
        ["simulate", "--set", "escapement.kind=anchor"],
        ["simulate", "--set", "noise.shade=3"],
        ["simulate", "--preset", "nope"],
        ["simulate", "--periods", "1"],
        ["simulate", "--periods", "many"],
        ["simulate", "--seed", "-1"],
        ["simulate", "--config", "missing.toml"],
        [
            "simulate",
            "--set",
            'integration.start="amplitude"',
            "--set",
            "integration.initial_amplitude_rad=0.01",
        ],
        ["nonsense"],
    ],
)
def test_user_errors_are_one_line_and_exit_2(argv, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("horolab: error:")


def test_malformed_toml_via_cli(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("[pendulum]\nlength_m = = 1\n")
    assert main(["simulate", "--config", str(f)]) == 2
    assert "malformed TOML" in capsys.readouterr().err


def test_human_summary(capsys):
    assert main(["simulate", "--periods", "5", "--seed", "2", *FAST]) == 0
    out = capsys.readouterr().out
    assert "accuracy N" in out and "mean period" in out
