#!/usr/bin/env python3
"""Issue 21's figures (docs/identification.md), rerunnable:

    scripts/identification_demo.py [--build build/default] [--work /tmp/kneectl_fit] [--seeds N]

1. a synthetic identification trial: config/identification.yaml on a hidden
   "true" patient (5-60 % off the paper's on 11 keys), 0.3 deg noise (seed 1);
2. knee_fit of the 11 keys (timed), each against the truth;
3. prediction: a closed-loop paper-controller run of the same patient
   (config/paper.yaml), noise-free, as knee_fit --validate;
4. mismatch: plant.shank.mass_kg +5 % and plant.muscle.c3 +60 % left out of --fit;
5. what the fitted model buys: config/smooth_handover.yaml with the fatigue
   estimator, on the true patient, with the paper model and with the fitted
   model as the controller's: hand-over error and fatigue-estimate error;
6. with --seeds N: the 11-key fit on noise seeds 1..N (keys within 1 % and 3 sigma),
   and each key's worst error and largest 1-sigma over them.
Standard library only.
"""
import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys
import time

SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KEYS = ["plant.passive.phi0_rad", "plant.passive.d1", "plant.passive.d2", "plant.muscle.activation_tau_s",
        "plant.stimulator.threshold_current_mA", "plant.stimulator.saturation_current_mA",
        "plant.muscle.fatigue_tau_s", "plant.muscle.recovery_tau_s", "plant.shank.mass_kg", "plant.muscle.c3",
        "plant.muscle.strength"]
PAPER_C = {"c0": 95.95, "c1": 278.11, "c2": -139.05}
TRUTH = {"plant.passive.phi0_rad": 1.32, "plant.passive.d1": 2.6, "plant.passive.d2": 3.0,
         "plant.muscle.activation_tau_s": 0.2, "plant.stimulator.threshold_current_mA": 19.5,
         "plant.stimulator.saturation_current_mA": 52, "plant.muscle.fatigue_tau_s": 22,
         "plant.muscle.recovery_tau_s": 65, "plant.shank.mass_kg": 4.5, "plant.muscle.c3": 0.15,
         "plant.muscle.strength": 0.8}
PAPER = {"plant.passive.phi0_rad": 1.2, "plant.passive.d1": 2.0, "plant.passive.d2": 4.0,
         "plant.muscle.activation_tau_s": 0.26, "plant.stimulator.threshold_current_mA": 18.1,
         "plant.stimulator.saturation_current_mA": 60, "plant.muscle.fatigue_tau_s": 29.17,
         "plant.muscle.recovery_tau_s": 48.09, "plant.shank.mass_kg": 4.23, "plant.muscle.c3": 0.1,
         "plant.muscle.strength": 1.0}


def sets(values, prefix="plant."):
    """--set arguments putting `values` (keys as in KEYS) under `prefix`."""
    out = []
    for k, v in values.items():
        leaf = k[len("plant."):]
        if leaf == "muscle.strength":
            for c, base in PAPER_C.items():
                out += ["--set", f"{prefix}muscle.{c}={base * v!r}"]
        else:
            out += ["--set", f"{prefix}{leaf}={v!r}"]
    return out


# The controller keeps the paper's eq 4 unless told (a lab's belief).
PAPER_STIMULATOR = ["--set", "controller.model.stimulator.threshold_current_mA=18.1",
                    "--set", "controller.model.stimulator.saturation_current_mA=60"]


def knee_sim(build, config, args, out_path=None):
    r = subprocess.run([os.path.join(build, "apps", "knee_sim"), "--config", config, *args], capture_output=True,
                       text=True, check=True)
    if out_path:
        with open(out_path, "w") as f:
            f.write(r.stdout)
    return r.stdout, r.stderr


def noise(build, src, dst, seed=1):
    subprocess.run([sys.executable, os.path.join(SRC, "scripts", "add_angle_noise.py"), src, dst, "--seed", str(seed)],
                   check=True)


def knee_fit(build, config, trial, keys, extra=()):
    report = trial + ".report.json"
    t0 = time.perf_counter()
    r = subprocess.run([os.path.join(build, "apps", "knee_fit"), "--config", config, "--trial", trial, "--fit",
                        ",".join(keys), "--report-json", report, *extra], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 4):
        sys.exit(r.stderr)
    with open(report) as f:
        return json.load(f), wall, r.stdout


def block_lags(build, ident, trial, report, blocks=(1, 2, 5, 10, 20, 50)):
    """The lag-1 autocorrelation of the fit's residual means over blocks of
    1..50 rows: the fitted patient rerun by knee_sim on the trial's protocol,
    against the trial's theta_deg (why knee_fit's whiteness check uses 0.1 s)."""
    fitted = {p["key"]: p["value"] for p in report["parameters"]}
    out, _ = knee_sim(build, ident, sets(fitted) + PAPER_STIMULATOR)
    model = [float(r["theta_deg"]) for r in csv.DictReader(io.StringIO(out))]
    with open(trial, newline="") as f:
        data = [float(r["theta_deg"]) for r in csv.DictReader(f)]
    r = [m - d for m, d in zip(model[1:], data[1:])]
    rows = []
    for b in blocks:
        means = [sum(r[i * b:(i + 1) * b]) / b for i in range(len(r) // b)]
        lag = sum(means[i] * means[i - 1] for i in range(1, len(means))) / sum(x * x for x in means)
        rows.append((b, len(means), lag))
    return rows


def session_figures(text_csv, summary):
    rows = list(csv.DictReader(io.StringIO(text_csv)))
    err = [float(r["fatigue_estimate"]) - float(r["fatigue"]) for r in rows]
    rms_mu = math.sqrt(sum(e * e for e in err) / len(err))
    ho = next((l for l in summary.splitlines() if "max |error| at hand-overs" in l), "").split()
    rms = next((l for l in summary.splitlines() if "RMS error" in l), "").split()
    return float(ho[4]) if len(ho) > 4 and ho[4] != "n/a" else float("nan"), rms_mu, float(rms[2])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(SRC, "build", "default"))
    ap.add_argument("--work", default="/tmp/kneectl_fit")
    ap.add_argument("--seeds", type=int, default=0,
                    help="also fit the 11 keys on noise seeds 1..N and count the keys within 1 %% and 3 sigma")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    ident = os.path.join(SRC, "config", "identification.yaml")
    truth_sets = sets(TRUTH) + PAPER_STIMULATOR

    # 1-2. the identification trial and the 11-key fit
    true_csv, trial = os.path.join(a.work, "true.csv"), os.path.join(a.work, "trial.csv")
    knee_sim(a.build, ident, truth_sets, true_csv)
    noise(a.build, true_csv, trial, 1)
    closed = os.path.join(a.work, "closed_loop_truth.csv")
    knee_sim(a.build, os.path.join(SRC, "config", "paper.yaml"), truth_sets, closed)
    rep, wall, table = knee_fit(a.build, ident, trial, KEYS,
                                ["--validate", closed, "--out", os.path.join(a.work, "patient.yaml")])
    print(table)
    print(f"knee_fit wall time {wall:.2f} s (report: {rep['wall_time_s']:.2f} s, {rep['evaluations']} evaluations)")
    within1 = within3 = 0
    print(f"{'key':42s} {'truth':>9s} {'fitted':>12s} {'error %':>9s} {'error/sigma':>11s}")
    for p in rep["parameters"]:
        t = TRUTH[p["key"]]
        e = (p["value"] - t) / t
        z = (p["value"] - t) / p["sigma"] if p["sigma"] else float("inf")
        within1 += abs(e) <= 0.01
        within3 += abs(z) <= 3
        print(f"{p['key']:42s} {t:9.4g} {p['value']:12.6g} {100 * e:+9.3f} {z:+11.2f}")
    print(f"within 1 %: {within1}/11; within 3 sigma: {within3}/11")
    v = rep["validate"][0]
    print(f"prediction, closed-loop paper-controller run of the true patient: RMS {v['rms_deg']:.4f} deg fitted, "
          f"{v['start_rms_deg']:.4f} deg with the paper's parameters")

    # 4. mismatch: mass +5 %, c3 +60 % in the truth, both left out of --fit
    mis = dict(TRUTH, **{"plant.shank.mass_kg": 4.23 * 1.05, "plant.muscle.c3": 0.1 * 1.6})
    mis_true, mis_trial = os.path.join(a.work, "mismatch_true.csv"), os.path.join(a.work, "mismatch.csv")
    knee_sim(a.build, ident, sets(mis) + PAPER_STIMULATOR, mis_true)
    noise(a.build, mis_true, mis_trial, 2)
    keys9 = [k for k in KEYS if k not in ("plant.shank.mass_kg", "plant.muscle.c3")]
    mrep, _, _ = knee_fit(a.build, ident, mis_trial, keys9)
    rec = next(p for p in mrep["parameters"] if p["key"] == "plant.muscle.recovery_tau_s")
    print(f"mismatch: residual RMS {mrep['residual_rms_deg']:.4f} deg, lag-1 autocorrelation "
          f"{mrep['residual_lag1_autocorrelation']:.3f} per row, "
          f"{mrep['residual_block_lag1_autocorrelation']:.3f} of the {mrep['residual_block_s']:g} s means; "
          f"recovery_tau_s {rec['value']:.4g} "
          f"({100 * (rec['value'] / 65 - 1):+.1f} % off); warnings:")
    for w in mrep["warnings"]:
        print("  -", w)
    print("lag-1 autocorrelation of the residual's block means (knee_sim rerun of each fitted patient):")
    right = block_lags(a.build, ident, trial, rep)
    wrong = block_lags(a.build, ident, mis_trial, mrep)
    for (b, n, lag_right), (_, _, lag_wrong) in zip(right, wrong):
        print(f"  {b:3d} rows ({b / 100:g} s), {n:5d} blocks: right model {lag_right:+.3f}, "
              f"mismatch {lag_wrong:+.3f} (white: 0 +- {n ** -0.5:.3f})")

    # 5. the controller's model: paper's against fitted, on the true patient
    session = os.path.join(SRC, "config", "smooth_handover.yaml")
    base = truth_sets + ["--set", "controller.fatigue_source=estimator"]
    fitted = {p["key"]: p["value"] for p in rep["parameters"]}
    for label, model in (("paper model ", PAPER), ("fitted model", fitted)):
        model_sets = sets(model, "controller.model.")
        out, err = knee_sim(a.build, session, base + model_sets)
        ho, mu, rms = session_figures(out, err)
        print(f"{label}: max |error| at hand-overs {ho:.3f} deg, fatigue-estimate RMS error {mu:.4f}, "
              f"tracking RMS {rms:.3f} deg")

    # 6. the same 11-key fit on other noise draws
    all_pass = 0
    worst = {k: (0.0, 0.0, 0.0) for k in KEYS}  # largest |error| %, its seed, largest relative 1-sigma %
    for seed in range(1, a.seeds + 1):
        seeded = os.path.join(a.work, f"trial_seed{seed}.csv")
        noise(a.build, true_csv, seeded, seed)
        srep, swall, _ = knee_fit(a.build, ident, seeded, KEYS)
        errors = {p["key"]: (p["value"] - TRUTH[p["key"]]) / TRUTH[p["key"]] for p in srep["parameters"]}
        n1 = sum(abs(e) <= 0.01 for e in errors.values())
        n3 = sum(abs(p["value"] - TRUTH[p["key"]]) <= 3 * p["sigma"] for p in srep["parameters"])
        all_pass += n1 == 11
        for p in srep["parameters"]:
            e, s_seed, rel = worst[p["key"]]
            err = abs(errors[p["key"]]) * 100
            worst[p["key"]] = (max(e, err), seed if err > e else s_seed, max(rel, 100 * p["rel_sigma"]))
        misses = ", ".join(f"{k.split('.')[-1]} {100 * e:+.2f} %" for k, e in errors.items() if abs(e) > 0.01)
        print(f"seed {seed}: {n1}/11 within 1 %, {n3}/11 within 3 sigma, {srep['evaluations']} evaluations, "
              f"{srep['wall_time_s']:.2f} s; block lag-1 {srep['residual_block_lag1_autocorrelation']:+.3f}"
              + (f"; over 1 %: {misses}" if misses else ""))
    if a.seeds:
        print(f"all 11 within 1 % on {all_pass} of {a.seeds} seeds")
        print(f"{'key':42s} {'worst |error|':>13s} {'(seed)':>6s} {'largest 1-sigma':>15s}")
        for k, (e, s_seed, rel) in worst.items():
            print(f"{k:42s} {e:11.3f} % {s_seed:6d} {rel:13.3f} %")


if __name__ == "__main__":
    main()
