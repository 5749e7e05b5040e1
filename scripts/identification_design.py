#!/usr/bin/env python3
"""What an identification protocol can tell, before any fit (issue 21,
docs/identification.md section 3): the Cramer-Rao 1-sigma of each of the 11
keys for a protocol table, on the synthetic "true" patient of
scripts/identification_demo.py, with 0.3 deg white noise on theta_deg.

    scripts/identification_design.py [--table config/identification_protocol.csv]
        [--duration-s S] [--patient truth|paper] [--build build/default]

It runs knee_sim on the protocol (config/identification.yaml with the table),
then once more with each key moved by +-0.01 % (central differences of
theta_deg), and inverts the Fisher information J^T J / sigma^2. That is the
covariance knee_fit reports at its optimum when the residual is the noise,
so a design can be compared in seconds instead of fitted on ten seeds. It
also prints what the supervisor saw: the knee's range and speed, and any
fault or status bit, on the chosen patient. Standard library only.
"""
import argparse
import csv
import io
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from identification_demo import KEYS, PAPER, PAPER_STIMULATOR, SRC, TRUTH, sets  # noqa: E402

NOISE_DEG = 0.3
STEP = 1e-4  # relative: each key at value * e^(+-STEP), as knee_fit's start * e^q


def run(build, table, duration_s, values):
    args = [os.path.join(build, "apps", "knee_sim"), "--config", os.path.join(SRC, "config", "identification.yaml"),
            *sets(values), *PAPER_STIMULATOR]
    if table:
        args += ["--set", f"controller.open_loop.table_file={os.path.abspath(table)}"]
    if duration_s:
        args += ["--set", f"simulation.duration_s={duration_s}"]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(r.stderr.strip())
    return list(csv.DictReader(io.StringIO(r.stdout)))


def invert(a):
    """Gauss-Jordan with partial pivoting (the matrix is small and symmetric positive definite)."""
    n = len(a)
    m = [row[:] + [float(i == j) for j in range(n)] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        piv = m[c][c]
        m[c] = [x / piv for x in m[c]]
        for r in range(n):
            if r != c and m[r][c] != 0.0:
                f = m[r][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [row[n:] for row in m]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", help="protocol CSV (default: identification.yaml's)")
    ap.add_argument("--duration-s", type=float, help="simulation.duration_s (default: identification.yaml's)")
    ap.add_argument("--patient", choices=("truth", "paper"), default="truth")
    ap.add_argument("--build", default=os.path.join(SRC, "build", "default"))
    a = ap.parse_args()
    patient = TRUTH if a.patient == "truth" else PAPER

    rows = run(a.build, a.table, a.duration_s, patient)
    theta = [float(r["theta_deg"]) for r in rows]
    omega = [abs(float(r["omega_deg_s"])) for r in rows]
    faults = {r["fault"] for r in rows} - {"0"}
    status = 0
    for r in rows:
        status |= int(r["status"])
    print(f"{a.patient} patient: {len(rows)} rows, theta {min(theta):.2f} .. {max(theta):.2f} deg, "
          f"max |omega| {max(omega):.1f} deg/s, status bits 0x{status:x}, faults {sorted(faults) or 'none'}")
    if a.patient != "truth":
        return

    columns = []
    for k in KEYS:
        up = dict(patient, **{k: patient[k] * math.exp(STEP)})
        down = dict(patient, **{k: patient[k] * math.exp(-STEP)})
        tu = [float(r["theta_deg"]) for r in run(a.build, a.table, a.duration_s, up)]
        td = [float(r["theta_deg"]) for r in run(a.build, a.table, a.duration_s, down)]
        columns.append([(x - y) / (2 * STEP) for x, y in zip(tu[1:], td[1:])])
    n = len(KEYS)
    fisher = [[sum(x * y for x, y in zip(columns[i], columns[j])) / NOISE_DEG ** 2 for j in range(n)]
              for i in range(n)]
    cov = invert(fisher)
    print(f"{'key':42s} {'rel 1-sigma':>11s}  largest |correlation|")
    for i, k in enumerate(KEYS):
        corr = [(abs(cov[i][j]) / math.sqrt(cov[i][i] * cov[j][j]), KEYS[j].split(".")[-1]) for j in range(n) if j != i]
        c, other = max(corr)
        print(f"{k:42s} {100 * math.sqrt(cov[i][i]):9.3f} %  {c:.3f} ({other})")


if __name__ == "__main__":
    main()
