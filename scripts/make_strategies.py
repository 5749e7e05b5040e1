#!/usr/bin/python3
"""Regenerate docs/strategies.md and docs/figures/strategies*.png from knee_sim.

    scripts/make_strategies.py [--knee-sim PATH]          # write doc + figures
    scripts/make_strategies.py [--knee-sim PATH] --check  # compare doc, write nothing

Runs every strategy (scheduler + hand-over) on every scenario (patient and
task), each a knee_sim run with --summary-json, and tabulates the run metrics
(issue 12 item 4). The figures come from the same runs. Like
make_reproduction.py the document holds no dates, paths or versions; --check
(run by ctest) fails when the committed document is stale and prints the diff.

knee_sim: --knee-sim, else $KNEE_SIM, else build/default/apps/knee_sim, else
the newest of build/*/apps/knee_sim.
"""

import argparse
import difflib
import json
import os
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "scripts"))
import make_reproduction  # noqa: E402  (same directory; finds knee_sim the same way)
import plot_run  # noqa: E402  (the CSV reader)

DOC = os.path.join(REPO, "docs", "strategies.md")
FIG_DIR = os.path.join(REPO, "docs", "figures")
FIG_BARS = "strategies_metrics.png"
FIG_RUNS = "strategies_paper_run.png"

BLEND = ["controller.handover.type=blend", "controller.handover.preactivate_s=0.5",
         "controller.handover.fade_s=0.5", "controller.feedforward=true"]
HYSTERESIS = ["controller.scheduler.type=hysteresis", "controller.scheduler.fatigue_threshold=0.95",
              "controller.scheduler.recovery_threshold=0.98"]

# (key, label, --set overrides). The gains, limits and observer are the
# scenario's own; a strategy changes only who is asked to hold the knee and how
# the hand-over is made.
STRATEGIES = (
    ("pdt", "PDT (paper)", []),
    ("pdt_blend", "PDT + blend", BLEND),
    ("hysteresis", "hysteresis", HYSTERESIS),
    ("hysteresis_blend", "hysteresis + blend", HYSTERESIS + BLEND),
    ("fes_only", "FES only", ["controller.scheduler.type=fes_only"]),
    ("motor_only", "motor only", ["controller.scheduler.type=motor_only"]),
)

# (key, title, config, overrides, what it tests). In "tired" the patient tires
# faster and recovers slower than the paper's and the controller's model knows
# it (controller.fatigue_observer.* default to plant.*), so the comparison is
# of strategies, not of a wrong model (issue 15 is about that).
SCENARIOS = (
    ("paper", "Paper scenario", "config/paper.yaml", [],
     "paper §2.3: 60° ramp-and-hold over 5 s, PDT τ = 10 s, T = 20 s, μ_th = 0.95, 100 s"),
    ("tired", "Tired patient", "config/paper.yaml",
     ["plant.muscle.fatigue_tau_s=18", "plant.muscle.recovery_tau_s=70"],
     "the paper scenario with T_f = 18 s (paper 29.17 s) and T_r = 70 s (paper 48.09 s)"),
    ("fast_stages", "Faster stages", "config/paper.yaml",
     ["controller.scheduler.dwell_s=5", "controller.scheduler.period_s=10"],
     "the paper scenario with τ = 5 s and T = 10 s: twice as many PDT hand-overs"),
    ("sine", "Sine reference", "config/sine_tracking.yaml", [],
     "config/sine_tracking.yaml: 40° ± 20° at 0.05 Hz over 60 s, the paper's gains and PDT. The knee starts "
     "hanging at 0° against a reference that starts at 40°, so RMS, ISE and IAE carry that start-up step for "
     "every strategy alike; the \"after ramp\" maximum is taken for t ≥ 10 s (`--settle-s 10`)"),
)

# Extra knee_sim arguments per scenario.
SETTLE = {"sine": ["--settle-s", "10"]}

# (label, summary-json key, format, unit)
METRICS = (
    ("RMS error", "rms_error_deg", "{:.3f}", "°"),
    ("max \\|e\\| after ramp", "max_abs_error_after_ramp_deg", "{:.2f}", "°"),
    ("max \\|e\\| at hand-overs", "max_abs_error_handover_deg", "{:.2f}", "°"),
    ("ISE", "ise_deg2_s", "{:.1f}", "deg²·s"),
    ("IAE", "iae_rad_s", "{:.3f}", "rad·s"),
    ("charge ∫i dt", "stimulation_charge_mC", "{:.0f}", "mC"),
    ("motor energy ∫\\|τω\\| dt", "motor_energy_J", "{:.2f}", "J"),
    ("FES duty", "fes_duty_fraction", "{:.2f}", ""),
    ("min μ (t ≥ 30 s)", "fatigue_min_in_window", "{:.3f}", ""),
    ("mode changes", "switches", "{:d}", ""),
)


def fmt(value, pattern):
    if value is None:
        return "–"
    return pattern.format(value)


def run_all(knee_sim, tmp):
    """{(scenario, strategy): (summary dict, csv path)}"""
    results = {}
    for sc_key, _, config, sc_over, _ in SCENARIOS:
        for st_key, _, st_over in STRATEGIES:
            csv = os.path.join(tmp, f"{sc_key}_{st_key}.csv")
            js = os.path.join(tmp, f"{sc_key}_{st_key}.json")
            argv = ["--config", config, "--summary-json", js] + SETTLE.get(sc_key, [])
            for o in sc_over + st_over:
                argv += ["--set", o]
            with open(csv, "wb") as out:
                proc = subprocess.run([knee_sim] + argv, cwd=REPO, stdout=out, stderr=subprocess.PIPE, check=False)
            if proc.returncode != 0:
                raise SystemExit(f"make_strategies.py: knee_sim {' '.join(argv)} exited {proc.returncode}:\n"
                                 f"{proc.stderr.decode(errors='replace')}")
            with open(js, encoding="utf-8") as f:
                summary = json.load(f)
            summary["switches"] = len(summary["mode_switches"])
            results[(sc_key, st_key)] = (summary, csv)
    return results


def best(results, sc_key, metric):
    """The strategy keys with the smallest value of metric in a scenario."""
    values = {st: results[(sc_key, st)][0][metric] for st, _, _ in STRATEGIES}
    finite = [v for v in values.values() if v is not None]
    return {st for st, v in values.items() if v is not None and v == min(finite)}


def table(results, sc_key):
    header = "| strategy | " + " | ".join(f"{label}{' (' + unit + ')' if unit else ''}"
                                          for label, _, _, unit in METRICS) + " |"
    rule = "|---|" + "---|" * len(METRICS)
    lines = [header, rule]
    winners = {key: best(results, sc_key, key) for _, key, _, _ in METRICS[:3]}
    for st_key, st_label, _ in STRATEGIES:
        summary = results[(sc_key, st_key)][0]
        cells = []
        for _, key, pattern, _ in METRICS:
            cell = fmt(summary[key], pattern)
            if key in winners and st_key in winners[key]:
                cell = f"**{cell}**"
            cells.append(cell)
        lines.append(f"| {st_label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def blend_verdict(results):
    """One line per scenario: does pdt + blend beat pdt on the three error figures?"""
    lines = []
    for sc_key, title, _, _, _ in SCENARIOS:
        p = results[(sc_key, "pdt")][0]
        b = results[(sc_key, "pdt_blend")][0]
        parts = []
        for label, key, pattern, unit in METRICS[:3]:
            ratio = b[key] / p[key] if p[key] else float("nan")
            parts.append(f"{label} {fmt(p[key], pattern)} → {fmt(b[key], pattern)}{unit} (×{ratio:.2f})")
        charge = b["stimulation_charge_mC"] / p["stimulation_charge_mC"]
        lines.append(f"- **{title}**: " + "; ".join(parts) + f"; charge ×{charge:.2f}.")
    return "\n".join(lines)


def findings(results):
    """What the tables say, with the figures they say it with."""
    def m(sc, st, key):
        return results[(sc, st)][0][key]
    lines = []
    lines.append(
        "- **The motor alone tracks best everywhere** (paper scenario RMS "
        f"{m('paper', 'motor_only', 'rms_error_deg'):.3f}°, against {m('paper', 'pdt', 'rms_error_deg'):.3f}° for "
        "PDT): it is a stiff, fast actuator with the paper's high gains. It also gives the muscle no work at all "
        "(FES duty 0), which is what a hybrid neuroprosthesis is for; it is the tracking floor, not a therapy.")
    lines.append(
        "- **FES alone** tracks the hold without hand-overs, but stimulates on "
        f"{100 * m('paper', 'fes_only', 'fes_duty_fraction'):.0f} % of the ticks and lets the muscle tire to μ = "
        f"{m('paper', 'fes_only', 'fatigue_min_in_window'):.3f} in the paper scenario "
        f"({m('tired', 'fes_only', 'fatigue_min_in_window'):.3f} for the tired patient), far below μ_th = 0.95.")
    lines.append(
        "- **The instant hand-over is the largest error of every hybrid run**: the paper's motor→FES switch gives "
        f"{m('paper', 'pdt', 'max_abs_error_handover_deg'):.2f}° (hysteresis "
        f"{m('paper', 'hysteresis', 'max_abs_error_handover_deg'):.2f}°). The blend removes it in every scenario: "
        f"{m('paper', 'pdt_blend', 'max_abs_error_handover_deg'):.2f}° for PDT, where the stage boundary is known "
        f"and FES pre-activates, {m('paper', 'hysteresis_blend', 'max_abs_error_handover_deg'):.2f}° for hysteresis, "
        "whose switches are not known in advance, so only the bumpless start and the fade act.")
    lines.append(
        "- **PDT's dwell stimulates a tired muscle on a schedule; hysteresis does not.** PDT forces FES for τ at "
        "every stage start whatever μ̂ says, so the lowest μ is "
        f"{m('paper', 'pdt', 'fatigue_min_in_window'):.3f} in the paper scenario and "
        f"{m('tired', 'pdt', 'fatigue_min_in_window'):.3f} for the tired patient; hysteresis rests the muscle until "
        f"μ̂ ≥ 0.98 and keeps μ ≥ {m('tired', 'hysteresis', 'fatigue_min_in_window'):.3f}. The price is less muscle "
        f"work: FES duty {m('paper', 'hysteresis', 'fes_duty_fraction'):.2f} against "
        f"{m('paper', 'pdt', 'fes_duty_fraction'):.2f} (paper scenario), with long rests (the recovery from 0.95 to "
        "0.98 takes about T_r · ln(0.05/0.02) ≈ 0.9 T_r of motor time).")
    lines.append(
        "- **Faster stages double the PDT hand-overs** and so double the cost of the instant switch (RMS "
        f"{m('fast_stages', 'pdt', 'rms_error_deg'):.3f}° against {m('paper', 'pdt', 'rms_error_deg'):.3f}°); with "
        f"the blend the RMS stays {m('fast_stages', 'pdt_blend', 'rms_error_deg'):.3f}°, at "
        f"{m('fast_stages', 'pdt_blend', 'stimulation_charge_mC') / m('fast_stages', 'pdt', 'stimulation_charge_mC'):.2f}"
        "× the charge.")
    lines.append(
        "- **On the sine the start-up step dominates RMS** for every strategy, and the blend does not lower it "
        f"(×{m('sine', 'pdt_blend', 'rms_error_deg') / m('sine', 'pdt', 'rms_error_deg'):.2f}): there the blend "
        "only removes the hand-over error "
        f"({m('sine', 'pdt', 'max_abs_error_handover_deg'):.2f}° → {m('sine', 'pdt_blend', 'max_abs_error_handover_deg'):.2f}°) "
        "and lowers the maximum after the start-up "
        f"({m('sine', 'pdt', 'max_abs_error_after_ramp_deg'):.2f}° → {m('sine', 'pdt_blend', 'max_abs_error_after_ramp_deg'):.2f}°).")
    return "\n".join(lines)


def document(results):
    out = []
    out.append("# Strategies: who holds the knee, and how the hand-over is made\n")
    out.append("Generated by `scripts/make_strategies.py` from `knee_sim` runs; do not edit by hand "
               "(ctest `regression_strategies_doc_up_to_date` fails when it is stale). Each cell is a "
               "figure of `knee_sim --summary-json` (the run metrics, `src/sim/run_metrics.hpp`), over the "
               "whole run (100 s; the sine 60 s).\n")
    out.append("## The strategies\n")
    out.append("- **PDT (paper)**: the persistent-dwell-time scheduler of paper eq 12 (docs/model.md section 6) with "
               "the paper's instant hand-over: at a switch the outgoing actuator's command is 0 at once.")
    out.append("- **PDT + blend**: the same switch times, with `controller.handover.type: blend`, 0.5 s "
               "pre-activation, 0.5 s fade and feed-forward (docs/model.md section 10; this is "
               "`config/smooth_handover.yaml`).")
    out.append("- **hysteresis**: `controller.scheduler.type: hysteresis`, the classic threshold switch of the "
               "Kirsch/Sharma line of work: FES holds the knee until μ̂ < 0.95 (`fatigue_threshold`), the motor "
               "until μ̂ ≥ 0.98 (`recovery_threshold`), then FES again. No dwell and no stages, so no "
               "hand-over is known in advance; with blend the FES→motor fade and the bumpless FES start "
               "still apply, the pre-activation does not.")
    out.append("- **FES only** and **motor only**: one actuator all the time (paper Fig. 7, and the "
               "motor baseline).\n")
    out.append("Metrics: RMS and max |e| over the run, max |e| after the reference's ramp (t ≥ 5 s; "
               "t ≥ 0 for the sine), max |e| within 1 s after any mode change (– when there is none), "
               "ISE ∫e² dt (the paper's cost, eq 9 and 11), IAE ∫|e| dt, stimulation charge ∫i dt, motor "
               "energy ∫|τ ω| dt, FES duty (fraction of ticks with stimulation), the lowest true fatigue "
               "μ for t ≥ 30 s, and the number of mode changes. Bold: the lowest of the first three error "
               "figures in that scenario.\n")
    for sc_key, title, config, sc_over, what in SCENARIOS:
        out.append(f"## {title}\n")
        over = "".join(f" {a}" for a in SETTLE.get(sc_key, [])) + "".join(f" --set {o}" for o in sc_over)
        out.append(f"{what}. Command: `knee_sim --config {config}{over}` plus the strategy's `--set`s.\n")
        out.append(table(results, sc_key) + "\n")
    out.append("## Reading the tables\n")
    out.append(findings(results) + "\n")
    out.append("## Does the blend win everywhere?\n")
    out.append("PDT + blend against PDT, same scenario (error figures and charge; ×: blend / paper):\n")
    out.append(blend_verdict(results) + "\n")
    out.append("## Figures\n")
    out.append(f"![metrics per scenario and strategy](figures/{FIG_BARS})\n")
    out.append(f"![the paper scenario under each strategy](figures/{FIG_RUNS})\n")
    out.append("Regenerate: `/usr/bin/python3 scripts/make_strategies.py` after building knee_sim.\n")
    return "\n".join(out)


def figures(results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    # Bars: the error figures and the effort per scenario.
    shown = (("rms_error_deg", "RMS error (°)"), ("max_abs_error_after_ramp_deg", "max |e| after ramp (°)"),
             ("stimulation_charge_mC", "stimulation charge (mC)"), ("motor_energy_J", "motor energy (J)"))
    fig, axes = plt.subplots(len(shown), 1, figsize=(10, 11), sharex=True)
    x = np.arange(len(SCENARIOS))
    width = 0.8 / len(STRATEGIES)
    for ax, (key, label) in zip(axes, shown):
        for i, (st_key, st_label, _) in enumerate(STRATEGIES):
            vals = [results[(sc, st_key)][0][key] or 0.0 for sc, *_ in SCENARIOS]
            ax.bar(x + (i - (len(STRATEGIES) - 1) / 2) * width, vals, width, label=st_label)
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(ncol=3, fontsize=8)
    axes[-1].set_xticks(x, [title for _, title, *_ in SCENARIOS])
    fig.suptitle("Strategies across scenarios (knee_sim; 100 s runs, the sine 60 s)")
    fig.tight_layout()
    plot_run.save(fig, os.path.join(FIG_DIR, FIG_BARS))

    # Time series of the paper scenario: error and true fatigue.
    fig, (ax_e, ax_mu) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for st_key, st_label, _ in STRATEGIES:
        run = plot_run.load_run(results[("paper", st_key)][1])
        ax_e.plot(run["t_s"], run["error_deg"], lw=0.8, label=st_label)
        ax_mu.plot(run["t_s"], run["fatigue"], lw=0.8, label=st_label)
    ax_e.set_ylabel("error r − θ (°)")
    ax_e.set_ylim(-8, 8)
    ax_mu.set_ylabel("fatigue μ (plant)")
    ax_mu.axhline(0.95, color="k", lw=0.5, ls="--")
    ax_mu.set_xlabel("t (s)")
    for ax in (ax_e, ax_mu):
        ax.grid(alpha=0.3)
    ax_e.legend(ncol=3, fontsize=8)
    fig.suptitle("Paper scenario under each strategy")
    fig.tight_layout()
    plot_run.save(fig, os.path.join(FIG_DIR, FIG_RUNS))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--knee-sim", help="knee_sim binary")
    p.add_argument("--check", action="store_true", help="compare docs/strategies.md, write nothing")
    args = p.parse_args(argv)
    knee_sim = make_reproduction.find_knee_sim(args.knee_sim)
    print(f"make_strategies.py: knee_sim {knee_sim}", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        results = run_all(knee_sim, tmp)
        doc = document(results)
        if args.check:
            with open(DOC, encoding="utf-8") as f:
                have = f.read()
            if have != doc:
                sys.stdout.writelines(difflib.unified_diff(have.splitlines(True), doc.splitlines(True),
                                                           "docs/strategies.md", "generated"))
                print("make_strategies.py: docs/strategies.md is stale; rerun scripts/make_strategies.py",
                      file=sys.stderr)
                return 1
            return 0
        with open(DOC, "w", encoding="utf-8") as f:
            f.write(doc)
        figures(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
