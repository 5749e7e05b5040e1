#!/usr/bin/python3
"""kneectl.sweep's throughput (issue 23): scenarios per core-second of this
process's CPU time, jobs=1, repeated; prints each run and the median.

Usage: python_sweep_rate.py PYTHON_MODULE_DIR CONFIG SWEEP [REPEATS]
e.g.   /usr/bin/python3 bench/python_sweep_rate.py build/bench/python config/paper.yaml cohort300.yaml 3"""
import sys
import time

sys.path.insert(0, sys.argv[1])
import kneectl  # noqa: E402

config, sweep = sys.argv[2], sys.argv[3]
repeats = int(sys.argv[4]) if len(sys.argv) > 4 else 3
rates = []
for rep in range(repeats):
    start = time.process_time()
    columns = kneectl.sweep(config, sweep, jobs=1)
    cpu_s = time.process_time() - start
    n = len(columns["index"])
    rates.append(n / cpu_s)
    print(f"run {rep}: {n} scenarios ({columns['failed']} failed), {cpu_s:.3f} CPU s, "
          f"{n / cpu_s:.1f} scenarios per core-second")
rates.sort()
print(f"median {rates[len(rates) // 2]:.1f} scenarios per core-second")
