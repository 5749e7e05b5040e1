#!/usr/bin/python3
"""Plot a knee_sim run as the paper's Figures 5, 6 and 7 (Ghajari et al. 2022).

    scripts/plot_run.py out.csv -o fig.png                      # Figs 5 + 6 stacked
    scripts/plot_run.py out.csv --fes-only fes.csv -o fig.png   # Figs 5 + 6 + 7
    scripts/plot_run.py out.csv --figure 5 -o fig5.png          # one figure
    scripts/plot_run.py out.csv --fes-only fes.csv --figure 7 -o fig7.png

Figure 5: knee angle theta with the reference (top) and the tracking error
          e = r - theta (bottom), degrees.
Figure 6: fatigue mu (plant) and the controller's estimate mu_hat with the
          threshold mu_th (top), and the switch signal delta = mode
          (1 motor, 2 FES) (bottom).
Figure 7: fatigue of the FES-only run (--fes-only CSV, or the main CSV if it
          never leaves FES), with the PDT run's fatigue for comparison.

Every panel marks the stage boundaries (every dwell + period seconds) and the
dwell ends (stage start + dwell). --figure all (the default) stacks 5, 6 and,
when an FES-only run is available, 7 in one image.

Reads the CSV of spec section 7 (header by name, so column order does not
matter). Uses the Agg backend: no display needed. Needs numpy and matplotlib
(Debian: python3-numpy, python3-matplotlib for /usr/bin/python3).
"""

import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend must be chosen first)
import numpy as np  # noqa: E402

REQUIRED_COLUMNS = ("t_s", "ref_deg", "theta_deg", "error_deg", "fatigue", "fatigue_estimate", "mode", "stage")
MODE_MOTOR = 1
MODE_FES = 2


def load_run(path):
    """Reads a knee_sim CSV into a dict of numpy arrays keyed by column name."""
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise SystemExit(f"plot_run.py: {path}: not a knee_sim CSV, missing column(s) {', '.join(missing)}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[0] == 0:
        raise SystemExit(f"plot_run.py: {path}: no data rows")
    if data.shape[1] != len(header):
        raise SystemExit(f"plot_run.py: {path}: {data.shape[1]} fields per row, header has {len(header)}")
    return {name: data[:, i] for i, name in enumerate(header)}


def is_fes_only(run):
    return bool(np.all(run["mode"] == MODE_FES))


def mark_stages(ax, t_end, dwell_s, period_s, label=True):
    """Stage boundaries (solid grey) and dwell ends (dotted grey)."""
    stage_s = dwell_s + period_s
    if stage_s <= 0:
        return
    k = 0
    while k * stage_s <= t_end + 1e-9:
        start = k * stage_s
        if start > 0:
            ax.axvline(start, color="0.45", lw=0.8, ls="-",
                       label="stage boundary" if label and k == 1 else None)
        if dwell_s > 0 and start + dwell_s <= t_end:
            ax.axvline(start + dwell_s, color="0.45", lw=0.8, ls=":",
                       label="dwell end" if label and k == 0 else None)
        k += 1


def plot_fig5(axes, run, args):
    ax_angle, ax_err = axes
    t = run["t_s"]
    ax_angle.plot(t, run["ref_deg"], color="k", lw=1.0, ls="--", label="reference r")
    ax_angle.plot(t, run["theta_deg"], color="tab:blue", lw=1.2, label=r"knee angle $\theta$")
    mark_stages(ax_angle, t[-1], args.dwell_s, args.period_s)
    ax_angle.set_ylabel("angle (deg)")
    ax_angle.set_title("Figure 5: knee angle and reference (top), tracking error (bottom)")
    ax_angle.legend(loc="lower right", fontsize=8)

    rms = float(np.sqrt(np.mean(run["error_deg"] ** 2)))
    ax_err.plot(t, run["error_deg"], color="tab:red", lw=1.0,
                label=rf"error $e = r - \theta$ (RMS {rms:.3f} deg; paper 0.79 deg)")
    ax_err.axhline(0.0, color="k", lw=0.5)
    mark_stages(ax_err, t[-1], args.dwell_s, args.period_s, label=False)
    ax_err.set_ylabel("error (deg)")
    ax_err.set_xlabel("time (s)")
    ax_err.legend(loc="upper center", fontsize=8)  # t = 40-55 s: motor phase, error ~0


def plot_fig6(axes, run, args):
    ax_mu, ax_mode = axes
    t = run["t_s"]
    ax_mu.plot(t, run["fatigue"], color="tab:green", lw=1.4, label=r"fatigue $\mu$ (plant)")
    ax_mu.plot(t, run["fatigue_estimate"], color="k", lw=0.8, ls="--", label=r"estimate $\hat\mu$ (observer)")
    ax_mu.axhline(args.threshold, color="tab:orange", lw=1.0, label=rf"threshold $\mu_{{th}}$ = {args.threshold:g}")
    mark_stages(ax_mu, t[-1], args.dwell_s, args.period_s)
    ax_mu.set_ylabel(r"fatigue $\mu$ (-)")
    ax_mu.set_title("Figure 6: muscle fatigue (top) and switch signal (bottom)")
    ax_mu.legend(loc="lower left", fontsize=8)

    ax_mode.step(t, run["mode"], where="post", color="tab:purple", lw=1.2)
    mark_stages(ax_mode, t[-1], args.dwell_s, args.period_s, label=False)
    ax_mode.set_yticks([MODE_MOTOR, MODE_FES])
    ax_mode.set_yticklabels(["1 motor", "2 FES"])
    ax_mode.set_ylim(0.5, 2.5)
    ax_mode.set_ylabel(r"switch signal $\delta$")
    ax_mode.set_xlabel("time (s)")


def plot_fig7(ax, fes_run, pdt_run, args):
    t = fes_run["t_s"]
    ax.plot(t, fes_run["fatigue"], color="tab:red", lw=1.4,
            label=rf"FES only: $\mu$ ({fes_run['fatigue'][-1]:.4f} at {t[-1]:g} s; paper about 0.92)")
    if pdt_run is not None:
        ax.plot(pdt_run["t_s"], pdt_run["fatigue"], color="tab:green", lw=1.0, ls="--",
                label=r"PDT (paper scenario): $\mu$")
    ax.axhline(args.threshold, color="tab:orange", lw=1.0, label=rf"threshold $\mu_{{th}}$ = {args.threshold:g}")
    mark_stages(ax, t[-1], args.dwell_s, args.period_s)
    ax.set_ylabel(r"fatigue $\mu$ (-)")
    ax.set_xlabel("time (s)")
    ax.set_title("Figure 7: muscle fatigue with FES only")
    ax.legend(loc="lower left", fontsize=8)


def build_figure(which, run, fes_run, args):
    """Returns a matplotlib Figure with the requested panels."""
    pdt_run = None if is_fes_only(run) else run
    if which == "7":
        if fes_run is None:
            raise SystemExit("plot_run.py: --figure 7 needs an FES-only run: pass --fes-only FILE "
                             "(knee_sim --set controller.scheduler.type=fes_only)")
        fig, ax = plt.subplots(1, 1, figsize=(9, 4.2))
        plot_fig7(ax, fes_run, pdt_run, args)
        return fig
    if which == "5":
        fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
        plot_fig5(axes, run, args)
        return fig
    if which == "6":
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
        plot_fig6(axes, run, args)
        return fig
    # all
    rows = [2, 1, 2, 1] + ([2] if fes_run is not None else [])
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 3.0 * len(rows)), gridspec_kw={"height_ratios": rows})
    plot_fig5(axes[0:2], run, args)
    plot_fig6(axes[2:4], run, args)
    if fes_run is not None:
        plot_fig7(axes[4], fes_run, pdt_run, args)
    for ax in axes[:4]:
        ax.sharex(axes[0])
    return fig


def save(fig, path):
    fig.tight_layout()
    # No software/version metadata, so the same data give the same bytes
    # across matplotlib builds where possible.
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("csv", help="knee_sim CSV of the run to plot (the paper scenario for Figs 5/6)")
    p.add_argument("-o", "--output", required=True, help="PNG file to write")
    p.add_argument("--figure", choices=["5", "6", "7", "all"], default="all",
                   help="which of the paper's figures to draw (default: all available, stacked)")
    p.add_argument("--fes-only", metavar="CSV", help="knee_sim CSV of the fes_only run, for Figure 7")
    p.add_argument("--threshold", type=float, default=0.95, help="fatigue threshold mu_th drawn (default 0.95)")
    p.add_argument("--dwell-s", type=float, default=10.0, help="dwell tau in s, for the dwell-end marks (default 10)")
    p.add_argument("--period-s", type=float, default=20.0, help="period T in s; stages last tau + T (default 20)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    run = load_run(args.csv)
    fes_run = load_run(args.fes_only) if args.fes_only else (run if is_fes_only(run) else None)
    save(build_figure(args.figure, run, fes_run, args), args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
