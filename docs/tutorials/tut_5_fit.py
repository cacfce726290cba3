"""
Fit a twin to a recording
=========================

``horolab fit`` calibrates a clock model to a measured clock: its Q, the strength of
the noise its train puts in, and its length from the mean period. Here the "measured"
clock is a simulated one whose truth we know — a 1 s pendulum (L = 0.25 m) with
Q = 300 and white torque noise of 0.01 N m per 20 µs step — rendered into a recording
by ``synth-audio``. The fit starts from a model three times off in both, reads the
recording as ``listen`` does, and reports each parameter with its 90 % interval and the
twin's statistics beside the measured ones.
"""

# %%
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

work = Path(tempfile.mkdtemp(prefix="horolab-fit-"))


def horolab(*args: str) -> str:
    """Run ``horolab ARGS...``; returns its standard output (it must exit 0)."""
    done = subprocess.run(
        [sys.executable, "-m", "horolab", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=work,
    )
    if done.returncode != 0:
        raise RuntimeError(f"horolab {' '.join(args)} exited {done.returncode}: {done.stderr}")
    return done.stdout


clock = [
    "--preset",
    "fig5",
    "--set",
    "pendulum.length_m=0.25",
    "--set",
    "escapement.torque_Nm=0.001",
]
truth = ["--set", "pendulum.quality_factor=300", "--set", "noise.std_Nm=0.01"]
horolab("simulate", *clock, *truth, "--periods", "300", "--seed", "8", "--ticks-out", "ticks.csv")
horolab("synth-audio", "clock.wav", "--ticks", "ticks.csv", "--seed", "1")

# %%
# The fit, as a person reads it
# -----------------------------
# The starting model is three times off: Q = 100 and 0.03 N m.
start = ["--set", "pendulum.quality_factor=100", "--set", "noise.std_Nm=0.03"]
print(horolab("fit", "clock.wav", *clock, *start, "--seed", "3", "--twins", "8",
              "--out", "twin.toml", "--plot", "plots"))  # fmt: skip

# %%
# The same as JSON
# ----------------
# Each parameter has its estimate (the posterior median), its 90 % interval, and
# whether the data bound it. The twin's statistics are the mean and spread over the
# twin clocks, each simulated in full for as many periods as were measured.
r = json.loads(horolab("fit", "clock.wav", *clock, *start, "--seed", "3", "--twins", "8",
                       "--json"))  # fmt: skip
for key, true in (("noise.std_Nm", 0.01), ("pendulum.quality_factor", 300)):
    p = r["parameters"][key]
    print(f"{key:24} {p['estimate']:.4g}  [{p['ci_low']:.4g}, {p['ci_high']:.4g}]  truth {true}")
g = r["goodness_of_fit"]
print(f"goodness of fit: chi2 = {g['statistic']:.1f} on {g['dof']} dof, p = {g['p_value']:.2f}")

# %%
# The twin is a complete configuration: ``horolab simulate --config twin.toml`` runs it.
print((work / "twin.toml").read_text())

# %%
# Measured against twin: the Allan deviation of the rate, with the twins' 5–95 % band.
img = plt.imread(work / "plots" / "fit_adev.png")
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
ax.imshow(img)
ax.set_axis_off()
