"""The Python module against the programs it wraps (ctest python_module).

- simulate() equals knee_sim's CSV, every column, bit for bit (the CSV's
  shortest round-trip text reads back to the same double);
- Controller, fed the simulation's knee angle tick by tick, commands what
  ClosedLoop commanded;
- sweep() equals knee_sweep's CSV.
Environment: KNEE_SIM, KNEE_SWEEP (the programs), KNEECTL_SOURCE_DIR, WORK_DIR.
"""
import csv
import io
import json
import os
import subprocess
import threading
import unittest

import numpy as np

import kneectl

SRC = os.environ["KNEECTL_SOURCE_DIR"]
PAPER = os.path.join(SRC, "config", "paper.yaml")
WORK = os.environ["WORK_DIR"]


def knee_sim_csv(*args):
    out = subprocess.run([os.environ["KNEE_SIM"], "--config", PAPER, *args], check=True,
                         capture_output=True, text=True).stdout
    rows = list(csv.reader(io.StringIO(out)))
    return rows[0], np.array(rows[1:], dtype=np.float64)


class Simulate(unittest.TestCase):
    def check_equal(self, result, header, table):
        for i, name in enumerate(header):
            np.testing.assert_array_equal(result[name].astype(np.float64), table[:, i], err_msg=name)

    def test_equals_knee_sim_csv(self):
        header, table = knee_sim_csv()
        r = kneectl.simulate(PAPER)
        self.assertEqual(len(r["t_s"]), 10001)
        self.check_equal(r, header, table)
        s = r["summary"]
        self.assertEqual(s["status"], "completed")
        self.assertEqual(len(s["switches"]), 7)
        self.assertEqual(s["switches"][0][0], 2762)

    def test_overrides_and_decimate_equal_knee_sim(self):
        header, table = knee_sim_csv("--set", "controller.fes_pid.kp=2.5", "--set", "simulation.duration_s=30",
                                     "--decimate", "7")
        r = kneectl.simulate(PAPER, overrides={"controller.fes_pid.kp": 2.5, "simulation.duration_s": 30},
                             decimate=7)
        self.check_equal(r, header, table)

    def test_cvode_equals_knee_sim(self):
        header, table = knee_sim_csv("--integrator", "cvode", "--set", "simulation.duration_s=5")
        r = kneectl.simulate(PAPER, overrides={"simulation.duration_s": 5}, integrator="cvode")
        self.check_equal(r, header, table)

    def test_bad_config_is_one_line_config_error(self):
        with self.assertRaises(kneectl.ConfigError) as e:
            kneectl.simulate(PAPER, overrides={"controller.fes_pid.kp": "abc"})
        self.assertIn("controller.fes_pid.kp: expected a finite number", str(e.exception))
        self.assertNotIn("\n", str(e.exception))
        with self.assertRaises(ValueError):
            kneectl.simulate(PAPER, integrator="euler")

    def test_gil_is_released(self):
        # With the switch interval at an hour, a thread gives up the GIL only by
        # releasing it. The worker sets `entering` and calls simulate (a 2000 s
        # run, ~0.2 s); this thread, woken by the event, can only get the GIL
        # back while the worker is still inside simulate if simulate released it.
        import sys
        old = sys.getswitchinterval()
        sys.setswitchinterval(3600)
        try:
            entering = threading.Event()
            def run():
                entering.set()
                kneectl.simulate(PAPER, overrides={"simulation.duration_s": 2000})
            t = threading.Thread(target=run)
            t.start()
            entering.wait()
            still_inside = t.is_alive()
            t.join()
        finally:
            sys.setswitchinterval(old)
        self.assertTrue(still_inside, "simulate held the GIL")


class ControllerTicks(unittest.TestCase):
    def test_equals_closed_loop(self):
        r = kneectl.simulate(PAPER)
        c = kneectl.Controller(PAPER)
        self.assertEqual(c.rate_hz, 100.0)
        for k, theta in enumerate(r["theta_rad"]):
            cmd = c.tick(float(theta))
            self.assertEqual(cmd["tick"], k)
            self.assertEqual(cmd["u_fes"], r["u_fes"][k], k)
            self.assertEqual(cmd["motor_torque_Nm"], r["tau_motor_Nm"][k], k)
            self.assertEqual(cmd["current_mA"], r["current_mA"][k], k)
            self.assertEqual(cmd["fatigue_estimate"], r["fatigue_estimate"][k], k)
            self.assertEqual(cmd["mode"], r["mode"][k], k)
            self.assertEqual(cmd["status"], r["status"][k], k)
        c.reset()
        self.assertEqual(c.tick(0.0)["tick"], 0)

    def test_estimator_config_equals_closed_loop(self):
        # fatigue_source: estimator reaches the Controller too (not only simulate).
        tired = os.path.join(SRC, "config", "tired_patient.yaml")
        r = kneectl.simulate(tired)
        c = kneectl.Controller(tired)
        for k, theta in enumerate(r["theta_rad"]):
            cmd = c.tick(float(theta))
            self.assertEqual(cmd["fatigue_estimate"], r["fatigue_estimate"][k], k)
            self.assertEqual(cmd["fatigue_std"], r["fatigue_std"][k], k)
            self.assertEqual(cmd["disturbance_estimate_Nm"], r["disturbance_estimate_Nm"][k], k)
            self.assertEqual(cmd["u_fes"], r["u_fes"][k], k)
        self.assertTrue(np.all(np.isfinite(r["fatigue_std"])))

    def test_emergency_stop_faults(self):
        c = kneectl.Controller(PAPER)
        c.tick(0.0)
        c.emergency_stop()
        cmd = c.tick(0.0)
        self.assertEqual(cmd["fault"], 1)
        self.assertEqual(cmd["u_fes"], 0.0)


class Sweep(unittest.TestCase):
    def test_equals_knee_sweep(self):
        path = os.path.join(WORK, "py_sweep.yaml")
        os.makedirs(WORK, exist_ok=True)
        with open(path, "w") as f:
            f.write("seed: 4\nsamples: 3\nparameters:\n"
                    "  plant.muscle.c0: {uniform: {min: 70, max: 120}}\n"
                    "  controller.scheduler.type: {grid: [pdt, fes_only]}\n")
        cli = subprocess.run([os.environ["KNEE_SWEEP"], "--config", PAPER, "--sweep", path, "--set",
                              "simulation.duration_s=20"], check=True, capture_output=True, text=True).stdout
        r = kneectl.sweep(PAPER, path, jobs=2, overrides={"simulation.duration_s": 20})
        self.assertEqual(r["csv"], cli)
        self.assertEqual(list(r["index"]), list(range(6)))
        self.assertEqual(r["controller.scheduler.type"], ["pdt"] * 3 + ["fes_only"] * 3)
        self.assertEqual(r["status"], ["completed"] * 6)
        self.assertEqual(r["failed"], 0)
        part = kneectl.sweep(PAPER, path, shard=(1, 2), overrides={"simulation.duration_s": 20})
        self.assertEqual(list(part["index"]), [1, 3, 5])
        with self.assertRaises(kneectl.SweepError):
            kneectl.sweep(PAPER, os.path.join(SRC, "config", "paper.yaml"))


@unittest.skipUnless(os.environ.get("KNEE_FIT") and hasattr(kneectl, "FitError"), "built without Ceres")
class Fit(unittest.TestCase):
    """kneectl.fit() returns knee_fit's --report-json document (issue 21)."""

    def test_equals_knee_fit_report(self):
        os.makedirs(WORK, exist_ok=True)
        ident = os.path.join(SRC, "config", "identification.yaml")
        trial = os.path.join(WORK, "fit_trial.csv")
        out = subprocess.run([os.environ["KNEE_SIM"], "--config", ident, "--set", "simulation.duration_s=20",
                              "--set", "plant.passive.d2=3.5", "--set", "plant.muscle.activation_tau_s=0.3"],
                             check=True, capture_output=True, text=True).stdout
        with open(trial, "w") as f:
            f.write(out)
        keys = ["plant.passive.d2", "plant.muscle.activation_tau_s"]
        report = os.path.join(WORK, "fit_report.json")
        subprocess.run([os.environ["KNEE_FIT"], "--config", ident, "--trial", trial, "--fit", ",".join(keys),
                        "--validate", trial, "--report-json", report], check=True, capture_output=True)
        with open(report) as f:
            cli = json.load(f)
        py = kneectl.fit(ident, trials=[trial], fit=keys, validate=[trial])
        for doc in (cli, py):
            del doc["wall_time_s"]
        self.assertEqual(py, cli)
        self.assertAlmostEqual(py["parameters"][0]["value"], 3.5, places=6)
        self.assertAlmostEqual(py["parameters"][1]["value"], 0.3, places=6)
        capped = kneectl.fit(ident, trials=[trial], fit=keys, max_iterations=1)
        self.assertFalse(capped["converged"])
        self.assertTrue(any(w.startswith("no convergence: ") for w in capped["warnings"]))

    def test_bad_trial_raises(self):
        with self.assertRaises(kneectl.FitError):
            kneectl.fit(os.path.join(SRC, "config", "identification.yaml"),
                        trials=[os.path.join(SRC, "config", "paper.yaml")], fit=["plant.passive.d2"])


if __name__ == "__main__":
    unittest.main()
