#!/usr/bin/python3
"""Turns scripts/bench.sh's raw results (build/bench/results) into the
markdown tables of docs/performance.md: medians, ratios, instruction counts
and each issue-7 target with its verdict."""
import json
import os
import platform
import re
import subprocess
import sys

res = sys.argv[1]


def load_gbench(name):
    path = os.path.join(res, name + ".json")
    if not os.path.exists(path):
        return {}, {}
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    out = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        out[b["run_name"]] = {"real_s": b["real_time"] * scale, "cpu_s": b["cpu_time"] * scale,
                              "items_per_s": b.get("items_per_second"), "counters": b}
    return out, data.get("context", {})


bench, context = load_gbench("core")
for extra in ("cvode", "csv"):
    bench.update(load_gbench(extra)[0])

instr = {}
scen_instr = {}
setup_instr = None
path = os.path.join(res, "instr.txt")
if os.path.exists(path):
    for line in open(path, encoding="utf-8"):
        f = line.split()
        if f[0] == "unit":
            instr[f[1]] = (int(f[2]), int(f[3]))
        elif f[0] == "scenario":
            scen_instr[(int(f[1]), int(f[2]))] = (int(f[3]), int(f[4]))
        elif f[0] == "setup":
            setup_instr = int(f[2])


def e2e_result(label):
    p = os.path.join(res, f"e2e_{label}.json")
    if not os.path.exists(p):
        return None
    return json.load(open(p, encoding="utf-8"))["results"][0]


def e2e(label):
    r = e2e_result(label)
    return r["median"] if r else None


def e2e_cpu(label):
    """user + sys per run: hyperfine's per-run lists (or its means), or time_cmd.py's median."""
    r = e2e_result(label)
    if not r:
        return None
    if "cpu_median" in r:
        return r["cpu_median"]
    if "user" in r and "system" in r:
        if isinstance(r.get("times"), list) and isinstance(r.get("user"), (int, float)):
            return r["user"] + r["system"]
    return None


peer = None
p = os.path.join(res, "peer.json")
if os.path.exists(p):
    peer = json.load(open(p, encoding="utf-8"))["results"][0]


def fmt_t(s):
    if s is None:
        return "–"
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.2f} µs"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def fmt_rate(r):
    if r is None:
        return "–"
    for unit, div in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if r >= div:
            return f"{r / div:.2f} {unit}/s"
    return f"{r:.0f} /s"


def b(name):
    return bench.get(name)


def real(name):
    x = b(name)
    return x["real_s"] if x else None


def cpu(name):
    x = b(name)
    return x["cpu_s"] if x else None


SCN = "BM_ScenarioRk4<double>/duration_s:100/substeps:10"
rows = [
    ("controller tick, double", "BM_ControllerTick<double>", "tick", "tick"),
    ("controller tick, float", "BM_ControllerTick<float>", "tick_float", "tick"),
    ("  of which fatigue observer (10 RK4 substeps, 2 states), double", "BM_ObserverAdvance<double>", "observer", "advance"),
    ("  fatigue observer, float", "BM_ObserverAdvance<float>", None, "advance"),
    ("plant right-hand side, double", "BM_PlantDerivative<double>", "rhs", "evaluation"),
    ("plant right-hand side, float", "BM_PlantDerivative<float>", None, "evaluation"),
    ("RK4 plant tick (10 substeps = 40 RHS), double", "BM_Rk4Tick<double>", "rk4tick", "tick"),
    ("RK4 plant tick, float", "BM_Rk4Tick<float>", None, "tick"),
    ("400,000 bare RHS evaluations (the paper scenario's)", "BM_PaperRhsEvaluations", None, "run"),
    ("paper scenario, rk4 × 10, double (10,001 ticks)", SCN, ("scn", 100, 10), "run"),
    ("paper scenario, rk4 × 10, float", "BM_ScenarioRk4<float>/duration_s:100/substeps:10", None, "run"),
    ("paper scenario, cvode (rtol 1e-10, atol 1e-12)", "BM_ScenarioCvode/duration_s:100", None, "run"),
    ("CSV writer, 10,001 rows to /dev/null", "BM_CsvWriterDevNull", None, "run"),
    ("CSV writer, 10,001 rows to a temporary file", "BM_CsvWriterTmpFile", None, "run"),
]

print("## Results\n")
print(f"Google Benchmark medians of {context.get('num_cpus', '?')}-CPU runs "
      f"(library build type: {context.get('library_build_type', '?')}); callgrind counts are instructions "
      "per unit, start-up cancelled.\n")
print("| what | median wall | median CPU | items/s | instructions (callgrind) | allocations |")
print("|---|---|---|---|---|---|")
for label, name, ikey, unit in rows:
    x = b(name)
    if x is None:
        continue
    ins, allocs = "–", "–"
    if isinstance(ikey, tuple):
        v = scen_instr.get((ikey[1], ikey[2]))
        if v:
            ins, allocs = f"{v[0]:,} per run ({v[0] / (ikey[1] * 100 + 1):,.0f} per tick)", str(v[1])
    elif ikey in instr:
        ins, allocs = f"{instr[ikey][0]:,} per {unit}", f"{instr[ikey][1]} in 2×10⁴ {unit}s"
    extra = ""
    if name.startswith("BM_ScenarioCvode"):
        c = x["counters"]
        extra = f" ({c.get('rhs_evals', 0):,.0f} RHS, {c.get('bdf_steps', 0):,.0f} BDF steps)"
    print(f"| {label}{extra} | {fmt_t(x['real_s'])} | {fmt_t(x['cpu_s'])} | {fmt_rate(x['items_per_s'])} | {ins} | {allocs} |")

ks = e2e("rk4")
ks_cvode = e2e("cvode")
ks_cpu = e2e_cpu("rk4")
if ks is not None:
    print(f"| knee_sim end to end, rk4 (process, YAML, run, CSV to a file) | {fmt_t(ks)} | {fmt_t(ks_cpu)} (mean user+sys) | – | – | – |")
if ks_cvode is not None:
    print(f"| knee_sim end to end, cvode | {fmt_t(ks_cvode)} | {fmt_t(e2e_cpu('cvode'))} (mean user+sys) | – | – | – |")
if peer:
    print(f"| Python peer, whole process (imports, YAML, run, CSV) | {fmt_t(peer['median'])} | {fmt_t(peer.get('cpu_median'))} (user+sys) | – | – | – |")
    if "companion_median" in peer:
        print(f"| knee_sim end to end, rk4, interleaved with the peer runs | {fmt_t(peer['companion_median'])} | "
              f"{fmt_t(peer['companion_cpu_median'])} (user+sys) | – | – | – |")
    if "loop_median" in peer:
        print(f"| Python peer, simulation loop only | {fmt_t(peer['loop_median'])} | – | – | – | – |")
if setup_instr:
    print(f"\n(kneectl_instr start-up + set-up, cancelled above: {setup_instr:,} instructions.)")

print("\n## Ratios (same run)\n")
print("| ratio | value |")
print("|---|---|")


def ratio(label, a, c):
    if a is not None and c is not None and c > 0:
        print(f"| {label} | {a / c:.2f} |")
        return a / c
    return None


r_scn_rhs = ratio("paper scenario rk4 / its 400,000 bare RHS evaluations (wall)", real(SCN), real("BM_PaperRhsEvaluations"))
ratio("paper scenario rk4 / its 400,000 bare RHS evaluations (CPU)", cpu(SCN), cpu("BM_PaperRhsEvaluations"))
ratio("RK4 plant tick / 40 × one RHS (CPU)", cpu("BM_Rk4Tick<double>"),
      40 * cpu("BM_PlantDerivative<double>") if b("BM_PlantDerivative<double>") else None)
ratio("observer / controller tick, double (CPU)", cpu("BM_ObserverAdvance<double>"), cpu("BM_ControllerTick<double>"))
if "observer" in instr and "tick" in instr:
    ratio("observer / controller tick, double (instructions)", instr["observer"][0], instr["tick"][0])
ratio("paper scenario cvode / rk4 (wall)", real("BM_ScenarioCvode/duration_s:100"), real(SCN))
r_peer_e2e = r_peer_loop = r_peer_e2e_cpu = None
if peer:
    r_peer_e2e = ratio("Python peer process / knee_sim end to end (rk4), wall", peer["median"], ks)
    r_peer_e2e_cpu = ratio("Python peer process / knee_sim end to end (rk4), CPU (user+sys)", peer.get("cpu_median"), ks_cpu)
    if "companion_median" in peer:
        # The target's verdict uses these: both measured under the same load.
        r_peer_e2e = ratio("Python peer process / knee_sim, interleaved runs (same load), wall",
                           peer["median"], peer["companion_median"])
        r_peer_e2e_cpu = ratio("Python peer process / knee_sim, interleaved runs (same load), CPU (user+sys)",
                               peer.get("cpu_median"), peer["companion_cpu_median"])
    r_peer_loop = ratio("Python peer loop / in-process paper scenario rk4 (wall)", peer.get("loop_median"), real(SCN))
    ratio("Python peer loop / in-process paper scenario rk4 (CPU)", peer.get("loop_median"), cpu(SCN))

print("\n## Scaling\n")
print("In process (`BM_ScenarioRk4<double>`; plant and observer substeps changed together) and knee_sim end to end.\n")
print("| duration | substeps | ticks | median wall | wall per 1,000 ticks | instructions per tick | knee_sim end to end |")
print("|---|---|---|---|---|---|---|")
for d, s in ((10, 10), (100, 10), (1000, 10), (100, 1), (100, 2), (100, 4)):
    name = (SCN if (d, s) == (100, 10) else f"Scaling/ScenarioRk4<double>/duration_s:{d}/substeps:{s}")
    t = real(name)
    ticks = d * 100 + 1
    v = scen_instr.get((d, s))
    ins = f"{v[0] / ticks:,.0f}" if v else "–"
    e = {(10, 10): e2e("rk4_10s"), (100, 10): ks, (1000, 10): e2e("rk4_1000s")}.get((d, s))
    print(f"| {d} s | {s} | {ticks:,} | {fmt_t(t)} | {fmt_t(t / ticks * 1000) if t else '–'} | {ins} | {fmt_t(e) if e else '–'} |")
for d in (10, 1000):
    name = f"Scaling/ScenarioCvode/duration_s:{d}"
    if b(name):
        t = real(name)
        print(f"| {d} s | cvode | {d * 100 + 1:,} | {fmt_t(t)} | {fmt_t(t / (d * 100 + 1) * 1000)} | – | – |")
if b("BM_ScenarioCvode/duration_s:100"):
    t = real("BM_ScenarioCvode/duration_s:100")
    print(f"| 100 s | cvode | 10,001 | {fmt_t(t)} | {fmt_t(t / 10001 * 1000)} | – | {fmt_t(ks_cvode)} |")

obs_rows = [(n, b(f"BM_ControllerTickObserverSubsteps/observer_substeps:{n}")) for n in (1, 2, 4, 10)]
if all(x for _, x in obs_rows):
    print("\nController tick (double) against the observer's RK4 substeps (the paper needs 10):\n")
    print("| observer substeps | median wall | median CPU |")
    print("|---|---|---|")
    for n, x in obs_rows:
        print(f"| {n} | {fmt_t(x['real_s'])} | {fmt_t(x['cpu_s'])} |")

# Sweeps (issue 23): kneectl_bench_sweep's medians; items are scenarios, its
# CPU time the process's (the sweep runs on a worker thread).
sweep_bench = load_gbench("sweep")[0]
sweep_rows = [
    ("BM_SweepScenario/10", "one sweep scenario, rk4 x 10 (load, run, metrics, row)"),
    ("BM_SweepScenario/2", "one sweep scenario, rk4 x 2 (the old opt-in)"),
    ("BM_PaperBase/0/process_time", "paper base, rk4 x 10, scalar"),
    ("BM_PaperBase/1/process_time", "paper base, rk4-adaptive, alone in its batch (knee_sim)"),
    ("BM_PaperBase/2/process_time", "paper base, rk4-adaptive, batched"),
    ("BM_Cohort300/0/iterations:1/process_time", "300-patient cohort, rk4 x 10, one at a time (main's default)"),
    ("BM_Cohort300/1/iterations:1/process_time", "300-patient cohort, rk4-adaptive, one at a time (--scalar)"),
    ("BM_Cohort300/2/iterations:1/process_time", "300-patient cohort, rk4-adaptive, batched (the default)"),
]
if any(n in sweep_bench for n, _ in sweep_rows):
    print("\n## Sweeps\n")
    print("`kneectl_bench_sweep` (docs/performance.md, \"Sweeps\"): scenarios per second of process CPU, --jobs 1.\n")
    print("| what | scenarios per core-second | CPU per scenario | eqs 1–3 evaluations per scenario |")
    print("|---|---|---|---|")
    for n, label in sweep_rows:
        x = sweep_bench.get(n)
        if not x or not x["items_per_s"]:
            continue
        evals = x["counters"].get("torque_evals")
        print(f"| {label} | {x['items_per_s']:,.0f} | {fmt_t(1.0 / x['items_per_s'])} | "
              f"{f'{evals:,.0f}' if evals else '–'} |")

print("\n## Targets\n")
print("| target | measured | verdict |")
print("|---|---|---|")


def verdict(ok):
    return "met" if ok else "**missed**"


tick = b("BM_ControllerTick<double>")
if tick:
    print(f"| controller tick ≤ 100 ns median | {fmt_t(tick['real_s'])} wall, {fmt_t(tick['cpu_s'])} CPU | "
          f"{verdict(tick['real_s'] <= 100e-9)} |")
if "tick" in instr:
    print(f"| controller tick ≤ 600 instructions | {instr['tick'][0]:,} (double), "
          f"{instr.get('tick_float', (0, 0))[0]:,} (float) | {verdict(instr['tick'][0] <= 600)} |")
    print(f"| controller tick: zero allocations | {instr['tick'][1]} in 20,000 ticks "
          f"(also tests/realtime: 1e6 ticks) | {verdict(instr['tick'][1] == 0)} |")
if r_scn_rhs is not None:
    print(f"| paper scenario (rk4 × 10) ≤ 2 × its 400,000 bare RHS evaluations | {r_scn_rhs:.2f} × "
          f"({fmt_t(real(SCN))} vs {fmt_t(real('BM_PaperRhsEvaluations'))}) | {verdict(r_scn_rhs <= 2.0)} |")
if ks is not None:
    print(f"| knee_sim end to end ≤ 30 ms | {fmt_t(ks)} wall median, {fmt_t(ks_cpu)} CPU | {verdict(ks <= 0.030)} |")
if r_peer_e2e is not None:
    cpu_txt = f", end to end CPU {r_peer_e2e_cpu:.0f} × (interleaved)" if r_peer_e2e_cpu else ""
    which = " (interleaved)" if "companion_median" in peer else ""
    print(f"| ≥ 100 × faster than the Python peer | end to end wall {r_peer_e2e:.0f} ×{which}{cpu_txt}, "
          f"simulation loop {r_peer_loop:.0f} × | {verdict(r_peer_e2e >= 100)} |")
cohort = sweep_bench.get("BM_Cohort300/2/iterations:1/process_time")
if cohort and cohort["items_per_s"]:
    rate = cohort["items_per_s"]
    print(f"| sweep ≥ 1,000 scenarios per core-second (300-patient cohort, --jobs 1, rk4-adaptive batched; "
          f"stretch 3,000) | {rate:,.0f} | {verdict(rate >= 1000)} |")
pts = [(d, scen_instr[(d, 10)][0] / (d * 100 + 1)) for d in (10, 100, 1000) if (d, 10) in scen_instr]
if len(pts) == 3:
    spread = max(v for _, v in pts) / min(v for _, v in pts) - 1
    print(f"| cost linear in duration | instructions per tick at 10/100/1000 s: "
          f"{', '.join(f'{v:,.0f}' for _, v in pts)} (spread {spread * 100:.1f} %) | {verdict(spread < 0.05)} |")

print("\n## Machine\n")
try:
    lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    model = re.search(r"Model name:\s*(.*)", lscpu)
    cpus = re.search(r"^CPU\(s\):\s*(.*)", lscpu, re.M)
    print(f"- CPU: {model.group(1) if model else '?'}, {cpus.group(1) if cpus else '?'} CPUs "
          f"({context.get('mhz_per_cpu', '?')} MHz as Google Benchmark reads it)")
except OSError:
    pass
cxx = subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout.splitlines()
print(f"- compiler: {cxx[0] if cxx else '?'}, CMake Release: -O3 -DNDEBUG -std=c++20 (no -march, no FMA contraction)")
print(f"- kernel: {platform.release()}; load average at start: {context.get('load_avg', '?')}")
