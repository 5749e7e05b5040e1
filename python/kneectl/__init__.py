"""kneectl: the knee hybrid neuroprosthesis controller of Ghajari et al. 2022.

simulate(config_path, overrides={}, integrator="rk4", decimate=1)
    One scenario, as knee_sim runs it: a dict of numpy arrays with the CSV's
    columns (plus theta_rad, the exact knee angle) and "summary".
Controller(config_path, overrides={})
    The C++ controller, ticked from Python: .tick(theta_rad, ...) -> dict.
sweep(config_path, sweep_path, jobs=1, shard=(0, 1), overrides={})
    A sweep, as knee_sweep runs it: a dict of columns (numpy arrays for the
    numbers, lists of str for status and reason) and "failed".

fit(config, trials=[...], fit=[...], validate=[...])
    knee_fit in process (docs/identification.md): the report as a dict, the
    same as knee_fit --report-json writes. Raises FitError on a bad trial or
    key, ConfigError on a bad config.

simulate and sweep release the GIL while they run. See docs/python.md.
"""
import csv
import io
import json

import numpy as np

from . import _kneectl
from ._kneectl import ConfigError, Controller, SweepError, run_sweep, simulate

__all__ = ["ConfigError", "Controller", "SweepError", "simulate", "sweep", "run_sweep", "fit"]
if hasattr(_kneectl, "FitError"):  # built with Ceres
    FitError = _kneectl.FitError
    __all__.append("FitError")


def fit(config, trials, fit, validate=(), max_iterations=100):
    """Fits the config keys `fit` to the recorded `trials` (CSV paths) as
    knee_fit does; returns its report (the --report-json document) as a dict.
    max_iterations caps each stage's LM iterations (knee_fit --max-iterations);
    a fit the cap stops has "converged": false (knee_fit's exit 4)."""
    if not hasattr(_kneectl, "run_fit"):
        raise RuntimeError("kneectl was built without Ceres (libceres-dev): no fit()")
    if isinstance(trials, (str, bytes)) or isinstance(fit, (str, bytes)):
        raise TypeError("trials and fit are lists (of paths, of config keys)")
    text = _kneectl.run_fit(str(config), [str(t) for t in trials], [str(k) for k in fit],
                            [str(v) for v in validate], int(max_iterations))
    return json.loads(text)

_TEXT_COLUMNS = ("status", "reason")


def sweep(config_path, sweep_path, jobs=1, shard=(0, 1), overrides=None, integrator="rk4-adaptive", batched=True):
    """Runs every scenario of sweep_path on config_path; returns its columns.

    integrator: simulation.integrator of every scenario ("base": the base
    file's); batched: the batched simulator (the same rows as one at a time)."""
    text, failed = run_sweep(str(config_path), str(sweep_path), jobs, shard[0], shard[1], dict(overrides or {}),
                             integrator, batched)
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    out = {"failed": failed, "csv": text}
    for i, name in enumerate(header):
        cells = [r[i] for r in body]
        if name in _TEXT_COLUMNS:
            out[name] = cells
        elif name in ("index", "seed", "rows", "mode_switches", "fault"):
            out[name] = np.array([int(c) if c else 0 for c in cells], dtype=np.uint64 if name == "seed" else np.int64)
        else:
            try:
                out[name] = np.array([float(c) if c else np.nan for c in cells], dtype=np.float64)
            except ValueError:  # a grid of names (e.g. scheduler types)
                out[name] = cells
    return out
