"""
Measure a recording: rate and beat error
========================================

``horolab listen`` measures a clock from a recording of its ticks, the way a
timegrapher does. Here the recording is made first by ``horolab synth-audio``, so the
truth is known: a clock with a 1.8 s period (the paper's LEGO clock) that gains
12 s/day, with a beat error of 2 ms, a little jitter, background noise at 20 dB and
an occasional knock. Both commands run as a user would type them.
"""

# %%
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

work = Path(tempfile.mkdtemp(prefix="horolab-listen-"))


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


recording = work / "clock.wav"  # the commands run in `work`: relative names
horolab(
    "synth-audio",
    recording.name,
    *"--period 1.8 --rate-s-per-day 12 --beat-error-ms 2 --jitter-s 2e-4".split(),
    *"--duration 120 --snr-db 20 --knock-rate 0.05 --seed 3".split(),
)
truth = json.loads(recording.with_name(recording.name + ".json").read_text())
print("the truth the sidecar records:", truth["clock"])

# %%
# The summary, as a person reads it
# ---------------------------------
print(horolab("listen", recording.name, "--nominal-period", "1.8"))

# %%
# The same as JSON, for a script
# ------------------------------
# ``--json`` prints one flat object (its keys are listed on the :ref:`cli-listen`
# page). Rate is in seconds per day against the nominal
# period, beat error in milliseconds, each with its standard uncertainty.
periods_csv = work / "periods.csv"
args = ("listen", recording.name, "--nominal-period", "1.8", "--json")
s = json.loads(horolab(*args, "--periods-out", periods_csv.name))
print(
    f"rate        {s['rate_s_per_day']:+.2f} ± {s['rate_uncertainty_s_per_day']:.2f} s/day"
    "   (true +12)"
)
print(f"beat error  {s['beat_error_ms']:.3f} ± {s['beat_error_uncertainty_ms']:.3f} ms   (true 2)")
print(
    f"beats       {s['beats_found']} found, {s['beats_missed']} missed, "
    f"{s['beats_rejected']} rejected"
)

# %%
# The periods the recording gives are a table in the format of ``simulate --out``,
# so ``horolab analyze`` reads it like a simulated run.
table = np.genfromtxt(periods_csv, delimiter=",", names=True)
fig, ax = plt.subplots(figsize=(6, 3), layout="constrained")
ax.plot(table["start_s"], (table["period_s"] - 1.8) * 1e3, ".", ms=4)
ax.set_xlabel("time (s)")
ax.set_ylabel("period − 1.8 s (ms)")
ax.set_title("periods measured from the recording")
