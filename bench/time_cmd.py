#!/usr/bin/python3
"""Times a shell command over repeated runs (the fallback when hyperfine is
missing, and the Python peer's timer). Writes hyperfine-like JSON:
{"results": [{"median": s, "times": [...], "cpu_median": s (user + sys),
"loop_median": s?}]}.
With --loop-key KEY, also collects "KEY seconds" lines the command prints on
stderr (the peer's in-process loop time). With --companion CMD2, runs CMD2
--companion-runs times just before every run of the command and reports its
medians too ("companion_median", "companion_cpu_median"), so a ratio of the
two is taken under the same machine load (bench.sh: peer vs knee_sim)."""
import argparse
import json
import resource
import statistics
import subprocess
import time

ap = argparse.ArgumentParser()
ap.add_argument("--runs", type=int, default=10)
ap.add_argument("--warmup", type=int, default=3)
ap.add_argument("--json", required=True)
ap.add_argument("--loop-key", default=None)
ap.add_argument("--companion", default=None)
ap.add_argument("--companion-runs", type=int, default=5)
ap.add_argument("cmd", nargs="+")
a = ap.parse_args()
cmd = " ".join(a.cmd[1:] if a.cmd[0] == "--" else a.cmd)
times, cpus, loops = [], [], []
comp_times, comp_cpus = [], []


def timed(command):
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    p = subprocess.run(command, shell=True, check=True, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return p, elapsed, (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)


for i in range(a.warmup + a.runs):
    if a.companion and i >= a.warmup:
        timed(a.companion)  # warm-up of the companion
        for _ in range(a.companion_runs):
            _, e, c = timed(a.companion)
            comp_times.append(e)
            comp_cpus.append(c)
    p, elapsed, cpu = timed(cmd)
    if i < a.warmup:
        continue
    times.append(elapsed)
    cpus.append(cpu)
    if a.loop_key:
        for line in p.stderr.splitlines():
            if line.startswith(a.loop_key + " "):
                loops.append(float(line.split()[1]))
result = {"command": cmd, "median": statistics.median(times), "times": times,
          "cpu_median": statistics.median(cpus), "cpu_times": cpus}
if comp_times:
    result.update({"companion": a.companion, "companion_median": statistics.median(comp_times),
                   "companion_cpu_median": statistics.median(comp_cpus), "companion_times": comp_times})
if loops:
    result["loop_median"] = statistics.median(loops)
    result["loop_times"] = loops
with open(a.json, "w", encoding="utf-8") as f:
    json.dump({"results": [result]}, f, indent=1)
