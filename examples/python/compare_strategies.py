#!/usr/bin/env python3
"""Compares hand-over strategies on the paper patient with the kneectl module
and draws one figure: knee angle and tracking error of the paper controller
(instant hand-over), the blended hand-over with feed-forward, and FES alone.

    PYTHONPATH=build/default/python /usr/bin/python3 examples/python/compare_strategies.py [--out compare.png]
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import kneectl  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG = os.path.join(HERE, "..", "..", "config")

STRATEGIES = [
    ("paper: PDT, instant hand-over", "paper.yaml", {}),
    ("PDT, blended hand-over + feed-forward", "smooth_handover.yaml", {}),
    ("FES only", "paper.yaml", {"controller.scheduler.type": "fes_only"}),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="compare_strategies.png", help="figure file (PNG)")
    args = parser.parse_args()
    fig, (ax_theta, ax_err) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    runs = [(label, kneectl.simulate(os.path.join(CONFIG, cfg), overrides=o)) for label, cfg, o in STRATEGIES]
    ax_theta.plot(runs[0][1]["t_s"], runs[0][1]["ref_deg"], "k--", lw=1, label="reference")
    for label, r in runs:
        s = r["summary"]
        ax_theta.plot(r["t_s"], r["theta_deg"], lw=1, label=label)
        ax_err.plot(r["t_s"], r["error_deg"], lw=1,
                    label=f"{label}: RMS {s['rms_error_deg']:.2f} deg, max after ramp "
                          f"{s['max_abs_error_after_ramp_deg']:.2f} deg")
        print(f"{label:40s} RMS {s['rms_error_deg']:.3f} deg  charge {s['stimulation_charge_mC']:.0f} mC  "
              f"motor {s['motor_energy_J']:.2f} J  switches {len(s['switches'])}")
    ax_theta.set_ylabel("knee angle (deg)")
    ax_err.set_ylabel("error (deg)")
    ax_err.set_xlabel("t (s)")
    ax_theta.legend(fontsize=8)
    ax_err.legend(fontsize=8)
    ax_theta.set_title("Hand-over strategies on the paper patient (kneectl.simulate)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
