#!/usr/bin/env python3
"""Adds seeded Gaussian noise to a knee_sim CSV's theta_deg column (issue 21:
synthetic identification trials, docs/identification.md). Only the standard
library, so it runs wherever python3 does.

    add_angle_noise.py IN.csv OUT.csv [--sigma-deg 0.3] [--seed 1]
"""
import argparse
import csv
import random
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--sigma-deg", type=float, default=0.3)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    with open(a.input, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or "theta_deg" not in rows[0]:
        sys.exit(f"{a.input}: expected a CSV with a theta_deg column")
    col = rows[0].index("theta_deg")
    for row in rows[1:]:
        row[col] = repr(float(row[col]) + rng.gauss(0.0, a.sigma_deg))
    with open(a.output, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)


if __name__ == "__main__":
    main()
