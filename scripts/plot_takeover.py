#!/usr/bin/python3
"""The fail-operational take-over of issue 22 (docs/safety.md section 10):
the paper scenario with the electrode coming off at 65 s, while FES holds the
knee (config/stim_electrode_error.yaml), under
controller.safety.on_stimulator_fault: motor_takes_over and all_off.

    /usr/bin/python3 scripts/plot_takeover.py [build/default/apps/knee_sim] [docs/figures/stimulator_takeover.png]

Prints the figures the targets are judged on and writes the figure (Agg).
Needs numpy and matplotlib (Debian python3-numpy, python3-matplotlib)."""
import io
import subprocess
import sys

import numpy as np

KNEE_SIM = sys.argv[1] if len(sys.argv) > 1 else "build/default/apps/knee_sim"
OUT = sys.argv[2] if len(sys.argv) > 2 else "docs/figures/stimulator_takeover.png"
CONFIG = "config/stim_electrode_error.yaml"
FAULT_S = 65.0


def run(policy):
    csv = subprocess.run([KNEE_SIM, "--config", CONFIG, "--set", "simulation.duration_s=75",
                          "--set", "controller.safety.on_stimulator_fault=" + policy],
                         check=True, capture_output=True, text=True).stdout
    return np.genfromtxt(io.StringIO(csv), delimiter=",", names=True)


runs = {p: run(p) for p in ("motor_takes_over", "all_off")}
for policy, d in runs.items():
    after = d["t_s"] >= FAULT_S - 1e-9
    two = after & (d["t_s"] < FAULT_S + 2 - 1e-9)
    err = d["error_deg"]  # r - theta: positive = below the target
    print(f"{policy}: max |error| in the 2 s after the fault {np.max(np.abs(err[two])):.3f} deg, "
          f"most below the target after it {np.max(err[after]):.3f} deg, "
          f"max current from the fault's tick {np.max(d['current_mA'][after]):.1f} mA")

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
window = lambda d: (d["t_s"] >= 62) & (d["t_s"] <= 72)  # noqa: E731
for policy, style in (("motor_takes_over", "-"), ("all_off", "--")):
    d = runs[policy]
    w = window(d)
    ax[0].plot(d["t_s"][w], d["theta_deg"][w], style, label=f"θ, {policy}")
    ax[1].plot(d["t_s"][w], d["current_mA"][w], style, label=policy)
    ax[2].plot(d["t_s"][w], d["tau_motor_Nm"][w], style, label=policy)
d = runs["motor_takes_over"]
w = window(d)
ax[0].plot(d["t_s"][w], d["ref_deg"][w], ":", color="k", label="reference")
ax[0].set_ylabel("knee angle (deg)")
ax[1].set_ylabel("current (mA)")
ax[2].set_ylabel("motor torque (N·m)")
ax[2].set_xlabel("t (s)")
for a in ax:
    a.axvline(FAULT_S, color="r", lw=0.8)
    a.grid(alpha=0.3)
    a.legend(loc="best", fontsize=8)
ax[0].set_title("electrode off at 65 s while FES holds the knee (paper scenario)")
fig.tight_layout()
fig.savefig(OUT, dpi=110)
print("wrote", OUT)
