#!/usr/bin/python3
"""Times a shell command over repeated runs (the fallback when hyperfine is
missing, and the Python peer's timer). Writes hyperfine-like JSON:
{"results": [{"median": s, "times": [...], "cpu_median": s (user + sys),
"loop_median": s?}]}.
With --loop-key KEY, also collects "KEY seconds" lines the command prints on
stderr (the peer's in-process loop time)."""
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
ap.add_argument("cmd", nargs="+")
a = ap.parse_args()
cmd = " ".join(a.cmd[1:] if a.cmd[0] == "--" else a.cmd)
times, cpus, loops = [], [], []
for i in range(a.warmup + a.runs):
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    p = subprocess.run(cmd, shell=True, check=True, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if i < a.warmup:
        continue
    times.append(elapsed)
    cpus.append((ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime))
    if a.loop_key:
        for line in p.stderr.splitlines():
            if line.startswith(a.loop_key + " "):
                loops.append(float(line.split()[1]))
result = {"command": cmd, "median": statistics.median(times), "times": times,
          "cpu_median": statistics.median(cpus), "cpu_times": cpus}
if loops:
    result["loop_median"] = statistics.median(loops)
    result["loop_times"] = loops
with open(a.json, "w", encoding="utf-8") as f:
    json.dump({"results": [result]}, f, indent=1)
