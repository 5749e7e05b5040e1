#!/usr/bin/python3
"""Regenerate docs/reproduction.md and docs/figures/*.png from knee_sim.

    scripts/make_reproduction.py [--knee-sim PATH]          # write doc + figures
    scripts/make_reproduction.py [--knee-sim PATH] --check  # compare doc, write nothing

Runs knee_sim on config/paper.yaml three times (paper = PDT, fes_only,
robot_only), computes every figure of tests/data/paper_bands.psv from the CSVs
(the same band file and the same definitions as
tests/regression/paper_bands_test.cpp, so the table and the tests agree), and
writes the "paper vs kneectl" table, the switch list and the three figures.

The document holds no dates, paths or versions, so it only changes when
knee_sim's results change; --check (run by ctest) fails when the committed
document is stale and prints the diff.

knee_sim: --knee-sim, else $KNEE_SIM, else build/default/apps/knee_sim, else the
newest of build/*/apps/knee_sim. The binary used is printed.
"""

import argparse
import difflib
import glob
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "scripts"))
import plot_run  # noqa: E402  (same directory; shares the CSV reader and the figures)

BANDS = os.path.join(REPO, "tests", "data", "paper_bands.psv")
DOC = os.path.join(REPO, "docs", "reproduction.md")
FIG_DIR = os.path.join(REPO, "docs", "figures")
CONFIG = "config/paper.yaml"
SCENARIOS = ("paper", "fes_only", "robot_only")
INTEGRATORS = ("rk4", "cvode")  # the default, and the reference integrator (spec §6)
FIGURES = (  # (file under docs/figures, --figure, needs the fes_only run)
    ("fig5_knee_angle_error.png", "5", False),
    ("fig6_fatigue_switch.png", "6", False),
    ("fig7_fes_only_fatigue.png", "7", True),
    ("fig5_fig6_paper_run.png", "all", False),  # the README's image
)


# ---- band file -------------------------------------------------------------------

def read_bands(path=BANDS):
    bands = []
    with open(path, encoding="utf-8") as f:
        for line_no, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = [x.strip() for x in line.split("|")]
            if len(fields) != 8:
                raise SystemExit(f"{path}:{line_no}: expected 8 '|'-separated fields, got {len(fields)}")
            ident, scenario, source, figure, paper, low, high, unit = fields
            bands.append(dict(id=ident, scenario=scenario, source=source, figure=figure, paper=paper,
                              low=-math.inf if low == "-" else float(low),
                              high=math.inf if high == "-" else float(high),
                              low_text=low, high_text=high, unit=unit))
    return bands


def band_text(b):
    lo, hi = b["low"], b["high"]
    unit = {"s": " s", "deg": "°"}.get(b["unit"], "")
    if lo == -math.inf and hi == math.inf:
        return "reported, no band"
    if lo == hi:
        return f"exactly {b['low_text']}{unit}"
    if lo == -math.inf:
        return f"≤ {b['high_text']}{unit}"
    if hi == math.inf:
        return f"≥ {b['low_text']}{unit}"
    if b["unit"] == "s":
        return f"{b['low_text']}–{b['high_text']} s"
    return f"within [{b['low_text']}, {b['high_text']}]{unit}"


def verdict(b, value):
    lo, hi = b["low"], b["high"]
    if lo == -math.inf and hi == math.inf:
        return "reported" if math.isfinite(value) else "**FAIL** (missing)"
    ok = (value == lo) if lo == hi else (lo <= value <= hi)
    return "pass" if ok else "**FAIL**"


# ---- figures of a run (definitions as in tests/regression/run_table.hpp) ----------

def mode_changes(run, frm=None, to=None):
    mode = run["mode"]
    rows = np.nonzero(mode[1:] != mode[:-1])[0] + 1
    if frm is not None:
        rows = [r for r in rows if mode[r - 1] == frm and mode[r] == to]
    return list(rows)


def metric(run, ident):
    """Returns (value, note); value is NaN when the run does not have the figure."""
    t = run["t_s"]
    nan = float("nan")

    def extreme(column, t_from, fn):
        sel = t >= t_from
        if not np.any(sel):
            return nan, "no rows"
        v = run[column][sel]
        i = int(fn(v))
        return float(v[i]), f"at t = {t[sel][i]:.2f} s"

    if ident == "rms_error_deg":
        return float(np.sqrt(np.mean(run["error_deg"] ** 2))), f"over {len(t)} rows"
    if ident == "fatigue_min_from_30s":
        return extreme("fatigue", 30.0, np.argmin)
    if ident == "fatigue_max_from_30s":
        return extreme("fatigue", 30.0, np.argmax)
    if ident == "fatigue_min":
        return extreme("fatigue", -math.inf, np.argmin)
    if ident == "fatigue_estimate_min":
        return extreme("fatigue_estimate", -math.inf, np.argmin)
    if ident == "fatigue_end":
        return float(run["fatigue"][-1]), f"at t = {t[-1]:g} s"
    if ident == "max_error_from_5s_deg":
        sel = t >= 5.0
        if not np.any(sel):
            return nan, "no rows"
        e = np.abs(run["error_deg"][sel])
        i = int(np.argmax(e))
        return float(e[i]), f"at t = {t[sel][i]:.2f} s"
    if ident == "switch_count":
        return float(len(mode_changes(run))), ""
    if ident == "first_fes_to_motor_s":
        rows = mode_changes(run, 2, 1)
        return (float(t[rows[0]]), f"tick {rows[0]}") if rows else (nan, "no FES->motor switch")
    if ident == "motor_to_fes_count":
        rows = mode_changes(run, 1, 2)
        return float(len(rows)), ", ".join(f"{t[r]:.2f} s" for r in rows)
    if ident.startswith("motor_to_fes_") and ident.endswith("_s"):
        k = int(ident[len("motor_to_fes_"):-2])
        rows = mode_changes(run, 1, 2)
        if not 1 <= k <= len(rows):
            return nan, f"only {len(rows)} motor->FES switches"
        return float(t[rows[k - 1]]), f"tick {rows[k - 1]}"
    if ident.startswith("stage") and ident.endswith("_fes_to_motor_s"):
        n = int(ident[len("stage"):-len("_fes_to_motor_s")])
        for r in mode_changes(run, 2, 1):
            if run["stage"][r] == n - 1:
                return float(t[r]), f"tick {r}"
        return nan, f"no FES->motor switch in stage {n}"
    raise SystemExit(f"make_reproduction.py: unknown figure id '{ident}' in {BANDS}")


def self_test():
    """The synthetic run of tests/regression/paper_bands_test.cpp (FigureDefinitions),
    with the same expected figures, so the two implementations cannot drift apart."""
    cols = ("t_s", "error_deg", "fatigue", "fatigue_estimate", "mode", "stage")
    rows = [(0, 3, 1, 1, 2, 0), (0.5, -4, 0.99, 0.99, 2, 0), (1, 0, 0.98, 0.98, 1, 0), (1.5, 0, 0.97, 0.97, 2, 1),
            (2, 0, 0.96, 0.96, 1, 1), (2.5, 0, 0.97, 0.97, 1, 1), (3, 0, 0.975, 0.975, 2, 2)]
    run = {c: np.array([r[i] for r in rows], dtype=float) for i, c in enumerate(cols)}
    expected = {"rms_error_deg": math.sqrt(25.0 / 7.0), "first_fes_to_motor_s": 1.0, "motor_to_fes_count": 2.0,
                "motor_to_fes_1_s": 1.5, "motor_to_fes_2_s": 3.0, "motor_to_fes_3_s": math.nan,
                "stage2_fes_to_motor_s": 2.0, "stage3_fes_to_motor_s": math.nan, "switch_count": 4.0,
                "fatigue_end": 0.975, "fatigue_min": 0.96, "max_error_from_5s_deg": math.nan,
                "fatigue_min_from_30s": math.nan}
    for ident, want in expected.items():
        got, _ = metric(run, ident)
        same = (math.isnan(got) and math.isnan(want)) or abs(got - want) <= 1e-12 * max(1.0, abs(want))
        if not same:
            raise SystemExit(f"make_reproduction.py: self-test: {ident} = {got}, expected {want}")


def value_text(b, value):
    if not math.isfinite(value):
        return "missing"
    if b["id"].endswith("_count") or b["id"] == "switch_count":
        return f"{value:.0f}"
    if b["unit"] == "s":
        return f"{value:.2f} s"
    if b["unit"] == "deg":
        return f"{value:.4f}°"
    return f"{value:.4f}"


def paper_text(b):
    p = b["paper"]
    if b["unit"] == "s" and p[:1].isdigit():
        first, _, rest = p.partition(" ")
        return f"{first} s {rest}".strip()
    if b["unit"] == "deg" and p[:1].isdigit():
        return f"{p}°"
    return p


# ---- knee_sim --------------------------------------------------------------------

def find_knee_sim(arg):
    if arg:
        return arg
    if os.environ.get("KNEE_SIM"):
        return os.environ["KNEE_SIM"]
    default = os.path.join(REPO, "build", "default", "apps", "knee_sim")
    if os.access(default, os.X_OK):
        return default
    candidates = [p for p in glob.glob(os.path.join(REPO, "build", "*", "apps", "knee_sim")) if os.access(p, os.X_OK)]
    if not candidates:
        raise SystemExit("make_reproduction.py: no knee_sim found; build it (cmake --build build/default) "
                         "or pass --knee-sim PATH")
    return max(candidates, key=os.path.getmtime)


def knee_sim_args(scenario, integrator="rk4"):
    args = ["--config", CONFIG]
    if scenario != "paper":
        args += ["--set", f"controller.scheduler.type={scenario}"]
    if integrator != "rk4":
        args += ["--integrator", integrator]
    return args


def run_scenarios(knee_sim, work_dir):
    """Every scenario with the default rk4 (runs, paths) and with cvode (cvode_runs)."""
    runs, paths, cvode_runs = {}, {}, {}
    for integrator in INTEGRATORS:
        for scenario in SCENARIOS:
            path = os.path.join(work_dir, f"{scenario}_{integrator}.csv")
            argv = knee_sim_args(scenario, integrator)
            with open(path, "wb") as out:
                proc = subprocess.run([knee_sim] + argv, cwd=REPO, stdout=out, stderr=subprocess.PIPE, check=False)
            if proc.returncode != 0:
                raise SystemExit(f"make_reproduction.py: knee_sim {' '.join(argv)} exited "
                                 f"{proc.returncode}:\n{proc.stderr.decode(errors='replace')}")
            if integrator == "rk4":
                runs[scenario] = plot_run.load_run(path)
                paths[scenario] = path
            else:
                cvode_runs[scenario] = plot_run.load_run(path)
    return runs, paths, cvode_runs


# ---- document --------------------------------------------------------------------

def render(runs, cvode_runs, bands):
    scen_label = {"paper": "PDT", "fes_only": "fes_only", "robot_only": "robot_only"}
    out = []
    w = out.append
    w("# Reproduction: paper vs kneectl")
    w("")
    w("<!-- Generated by scripts/make_reproduction.py from knee_sim runs; do not edit by hand.")
    w("     Regenerate: scripts/make_reproduction.py  (ctest checks this file is current). -->")
    w("")
    w("This report compares kneectl's paper scenario with the figures of Ghajari et al. 2022")
    w("(paper §3, Figures 5–7) under the bands of [spec.md](spec.md) §8. Every number")
    w("below is computed from knee_sim's CSV by `scripts/make_reproduction.py`; the bands come")
    w("from `tests/data/paper_bands.psv`, the same file the regression test")
    w("`tests/regression/paper_bands_test.cpp` asserts line by line, so a pass here is a passing")
    w("ctest there and vice versa. The model and every deviation from the paper are described in")
    w("[model.md](model.md).")
    w("")
    w("Runs (from the repository root; 10,001 rows each, t = 0 … 100 s at 100 Hz):")
    w("")
    w("```sh")
    for s in SCENARIOS:
        w(f"knee_sim {' '.join(knee_sim_args(s))} > {s}.csv")
    w("```")
    w("")
    w("The default integrator is RK4 with 10 substeps per tick; each run is repeated with")
    w("`--integrator cvode` (SUNDIALS BDF, rtol 1e-10, atol 1e-12), the reference integrator of")
    w("spec §6, and must meet the same bands (the cvode columns; the regression suite asserts both).")
    w("Figures and the switch list below are from the rk4 runs.")
    w("")
    w("## Spec §8 figures")
    w("")
    w("| figure | run | paper | band (spec §8) | kneectl (rk4) | result | cvode | result |")
    w("|---|---|---|---|---|---|---|---|")
    results = []

    def judged(source):
        """The bands of one source, each with its rk4 and cvode figures and verdicts."""
        for b in bands:
            if b["source"] != source:
                continue
            value, note = metric(runs[b["scenario"]], b["id"])
            cv_value, _ = metric(cvode_runs[b["scenario"]], b["id"])
            v, cv = verdict(b, value), verdict(b, cv_value)
            results.extend([v, cv])
            yield b, value, note, v, cv_value, cv

    for b, value, note, v, cv_value, cv in judged("spec8"):
        shown = value_text(b, value) + (f" ({note})" if note and b["id"] in ("max_error_from_5s_deg",
                                                                             "motor_to_fes_count") else "")
        w(f"| {b['figure'].replace('->', '→')} | {scen_label[b['scenario']]} | {paper_text(b)} | {band_text(b)} "
          f"| {shown} | {v} | {value_text(b, cv_value)} | {cv} |")
    w("")
    w("## Project bounds beyond §8")
    w("")
    w("Not in the paper; they pin the two degenerate schedulers. `robot_only`")
    w("(`--set controller.scheduler.type=robot_only`) must hold the knee far better than the paper's")
    w("PDT run (0.79° RMS) because the motor loop has no activation lag and no saturation, and")
    w("must never stimulate, so μ stays exactly 1.")
    w("")
    w("| figure | run | bound | kneectl (rk4) | result | cvode | result |")
    w("|---|---|---|---|---|---|---|")
    for b, value, _, v, cv_value, cv in judged("project"):
        w(f"| {b['figure'].replace('->', '→')} | {scen_label[b['scenario']]} | {band_text(b)} "
          f"| {value_text(b, value)} | {v} | {value_text(b, cv_value)} | {cv} |")
    w("")
    failed = sum(1 for r in results if "FAIL" in r)
    w(f"**{len(results) - failed} of {len(results)} checks (rows × integrators) pass or are reported; "
      f"{failed} fail.**")
    w("")

    paper = runs["paper"]
    w("## Mode changes of the paper run")
    w("")
    w("| tick | t (s) | stage | direction | μ at the switch |")
    w("|---|---|---|---|---|")
    for r in mode_changes(paper):
        direction = "FES → motor" if paper["mode"][r] == 1 else "motor → FES"
        w(f"| {r} | {paper['t_s'][r]:.2f} | {int(paper['stage'][r]) + 1} | {direction} | "
          f"{paper['fatigue'][r]:.4f} |")
    w("")
    w("Stages are numbered from 1 (stage n covers 30(n−1) … 30n s; the CSV's `stage` column is")
    w("n − 1). The paper prints its switch times as 27.33, 29.73, 39.72, 59.97, 71.37 and 89.99 s")
    w("and mixes up their directions; spec §9.2 reads 27.33, 39.72 and 71.37 s as FES→motor and")
    w("29.73, 59.97, 89.99 s as the stage boundaries, where the PDT rule forces FES on at exactly")
    w("30, 60 and 90 s. The last FES→motor change at tick 10000 starts stage 4's period with μ")
    w("already below the threshold.")
    w("")
    w("## Where kneectl differs from the paper, and why")
    w("")
    rms, _ = metric(paper, "rms_error_deg")
    emax, emax_note = metric(paper, "max_error_from_5s_deg")
    s2, _ = metric(paper, "stage2_fes_to_motor_s")
    s3, _ = metric(paper, "stage3_fes_to_motor_s")
    fes_end, _ = metric(runs["fes_only"], "fatigue_end")
    # The first motor->FES hand-over, measured: sag while activation builds, then overshoot.
    r0 = mode_changes(paper, 1, 2)[0]
    t0 = paper["t_s"][r0]
    win = (paper["t_s"] >= t0) & (paper["t_s"] <= t0 + 2.0)
    sag = float(np.max(paper["error_deg"][win]))
    over = float(np.min(paper["error_deg"][win]))
    t_over = float(paper["t_s"][win][np.argmin(paper["error_deg"][win])])
    a_peak = float(np.max(paper["activation"][win]))
    u_peak = float(np.max(paper["u_fes"][win]))
    motor_before = float(paper["tau_motor_Nm"][r0 - 1])
    # Share of the squared error in the 5 s after each motor->FES hand-over, and in the ramp.
    t_all, e2 = paper["t_s"], paper["error_deg"] ** 2
    after = np.zeros_like(t_all, dtype=bool)
    for r in mode_changes(paper, 1, 2):
        after |= (t_all >= t_all[r]) & (t_all < t_all[r] + 5.0)
    share_after = float(e2[after].sum() / e2.sum())
    share_ramp = float(e2[t_all < 5.0].sum() / e2.sum())
    rms_rest = float(np.sqrt(np.mean(e2[~after])))
    w(f"- **RMS {rms:.3f}° vs 0.79°, max error {emax:.2f}° ({emax_note}) vs 2.5°.** "
      f"{100 * share_after:.0f} % of the")
    w(f"  squared error falls in the 5 s after the motor→FES hand-overs and {100 * share_ramp:.0f} % in the")
    w(f"  0–5 s ramp; without those hand-over windows the RMS would be {rms_rest:.3f}°.")
    w(f"  At {t0:.2f} s the motor's {motor_before:.1f} N·m")
    w(f"  vanishes while the rested muscle's activation is still ≈ 0; the knee sags (error up to")
    w(f"  +{sag:.2f}°) during the T_a = 0.26 s activation lag, the FES PID answers the fall with")
    w(f"  u up to {u_peak:.2f}, activation overshoots to {a_peak:.3f} (about twice the ≈ 0.073 that")
    w(f"  holds 60°, spec §9.5) and the knee overshoots the target by {-over:.2f}° at {t_over:.2f} s, then")
    w("  settles over several seconds. The paper reports about 1° at its switches (paper §3), but")
    w("  its muscle and passive constants c0…c3, d1…d6 are not published; the size of this")
    w("  transient follows from this project's calibration (spec §9.4, §9.5), not from the paper.")
    def mu_at(t_s):
        return float(paper["fatigue_estimate"][int(np.argmin(np.abs(paper["t_s"] - t_s)))])
    w(f"- **Stage-2 FES→motor at {s2:.2f} s vs 39.72 s.** The scheduler's μ̂ at the end of the")
    w(f"  stage-2 dwell (40 s) is {mu_at(40.0):.4f}, already below 0.95, so the PDT rule hands over")
    w("  at the first tick of the period; the paper's 39.72 s would be inside the dwell, where")
    w("  eq 12 forces FES.")
    w(f"- **Stage-3 FES→motor at {s3:.2f} s vs 71.37 s.** Same reason: μ̂ at the end of the stage-3")
    w(f"  dwell (70 s) is {mu_at(70.0):.4f}, so the switch lands on the dwell end.")
    w(f"- **fes_only μ(100 s) = {fes_end:.4f} vs about 0.92.** Inside the band of spec §8; the paper")
    w("  gives only a reading of its Figure 7.")
    # The FES loop's ripple: peak to peak of the error in 1 s windows (quadratic trend removed).
    p2p = []
    for a in range(0, 100):
        m = (t_all >= a) & (t_all < a + 1)
        if a < 8 or not np.all(paper["mode"][m] == 2) or np.any(after[m]):
            continue
        x = paper["error_deg"][m] - np.polyval(np.polyfit(t_all[m], paper["error_deg"][m], 2), t_all[m])
        p2p.append(float(x.max() - x.min()))
    if p2p:
        w(f"- **A ripple in every FES phase.** The error carries a ~5 Hz ripple of {min(p2p):.2f}–{max(p2p):.2f}°")
        w("  peak to peak while FES drives (1 s windows after t = 8 s outside the hand-over windows,")
        w("  quadratic trend removed), none while the motor drives: the thick trace in Figure 5. The")
        w("  paper's FES gains with the assumed passive damping d2 = 4 N·m·s/rad leave the loop")
        w("  lightly damped (spec §9.4 chose d2 to suppress a ~3° limit cycle at d2 = 0.41); it adds")
        w("  little to the RMS but is visible in the plots.")
    w("")
    w("## Figures")
    w("")
    w("Drawn by `scripts/plot_run.py` from the runs above; solid grey lines are stage boundaries")
    w("(every 30 s), dotted grey lines the dwell ends (stage start + 10 s), orange the fatigue")
    w("threshold μ_th = 0.95.")
    w("")
    w("**Figure 5** (paper Fig. 5): knee angle θ with the reference, and the tracking error.")
    w("")
    w("![Figure 5: knee angle and error](figures/fig5_knee_angle_error.png)")
    w("")
    w("**Figure 6** (paper Fig. 6): fatigue μ and the observer's estimate μ̂, and the switch")
    w("signal δ (1 motor, 2 FES).")
    w("")
    w("![Figure 6: fatigue and switch signal](figures/fig6_fatigue_switch.png)")
    w("")
    w("**Figure 7** (paper Fig. 7): fatigue with FES only, the PDT run's fatigue for comparison.")
    w("")
    w("![Figure 7: fatigue with FES only](figures/fig7_fes_only_fatigue.png)")
    w("")
    w("## Regenerating")
    w("")
    w("```sh")
    w("cmake --build build/default --target knee_sim")
    w("/usr/bin/python3 scripts/make_reproduction.py            # this file and docs/figures/*.png")
    w("/usr/bin/python3 scripts/make_reproduction.py --check    # what ctest runs: fails if stale")
    w("```")
    w("")
    w("A deliberate behaviour change also changes the answer file of the regression suite:")
    w("regenerate it with `scripts/regenerate_answers.sh` and review both diffs together.")
    w("")
    return "\n".join(out), failed


def write_figures(paths):
    os.makedirs(FIG_DIR, exist_ok=True)
    for name, which, needs_fes in FIGURES:
        argv = [paths["paper"], "--figure", which, "-o", os.path.join(FIG_DIR, name)]
        if needs_fes:
            argv += ["--fes-only", paths["fes_only"]]
        plot_run.main(argv)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("--knee-sim", help="knee_sim binary")
    p.add_argument("--check", action="store_true",
                   help="regenerate in memory and compare with docs/reproduction.md; write nothing")
    args = p.parse_args()
    self_test()
    knee_sim = find_knee_sim(args.knee_sim)
    bands = read_bands()
    with tempfile.TemporaryDirectory(prefix="kneectl_repro_") as work:
        runs, paths, cvode_runs = run_scenarios(knee_sim, work)
        text, failed = render(runs, cvode_runs, bands)
        if args.check:
            try:
                with open(DOC, encoding="utf-8") as f:
                    committed = f.read()
            except FileNotFoundError:
                committed = ""
            if committed != text:
                sys.stdout.writelines(difflib.unified_diff(committed.splitlines(True), text.splitlines(True),
                                                           "docs/reproduction.md (committed)",
                                                           "docs/reproduction.md (from knee_sim now)"))
                print("\nmake_reproduction.py: docs/reproduction.md is stale; run scripts/make_reproduction.py")
                return 1
            print(f"make_reproduction.py: docs/reproduction.md is current ({knee_sim})")
            return 0
        os.makedirs(os.path.dirname(DOC), exist_ok=True)
        with open(DOC, "w", encoding="utf-8") as f:
            f.write(text)
        write_figures(paths)
    print(f"make_reproduction.py: wrote docs/reproduction.md and {len(FIGURES)} figures in docs/figures "
          f"using {knee_sim}; {failed} band(s) failed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
