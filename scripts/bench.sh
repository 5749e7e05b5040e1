#!/usr/bin/env bash
# Builds the benchmarks (Release, -DKNEECTL_BUILD_BENCH=ON, in build/bench),
# runs all of them and prints one table (docs/performance.md explains it):
#   - Google Benchmark medians over repetitions (wall and CPU time, items/s)
#   - callgrind instruction counts: one controller tick, observer, RHS, RK4
#     tick (N vs 2N units, difference / N, so start-up cancels) and whole
#     scenarios (1 vs 2 runs) over durations 10/100/1000 s and substeps 1/2/4/10
#   - knee_sim end to end (process, YAML, simulation, CSV to a file) with
#     hyperfine, or a loop with the median when hyperfine is missing
#   - the Python peer (scripts/peer_knee_sim.py) on the same scenario in the
#     same run, and the ratios
# Environment: BENCH_REPS (Google Benchmark repetitions, default 9),
# BENCH_MIN_TIME (s per repetition, default 0.2), E2E_RUNS (default 30),
# PEER_RUNS (default 3); BENCH_SKIP_GBENCH=1, BENCH_SKIP_CALLGRIND=1,
# BENCH_SKIP_E2E=1, BENCH_SKIP_PEER=1 skip a part and keep its last results.
# Output: the table on stdout and in build/bench/results/table.md, raw data
# (JSON, callgrind summaries) next to it.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
build=$root/build/bench
results=$build/results
mkdir -p "$results"
reps=${BENCH_REPS:-9}
min_time=${BENCH_MIN_TIME:-0.2}
e2e_runs=${E2E_RUNS:-30}
peer_runs=${PEER_RUNS:-3}
python=/usr/bin/python3  # Debian's, with numpy/scipy/yaml (the first python3 on PATH may lack them)
config=$root/config/paper.yaml

echo "== configure + build ($build, Release)" >&2
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DKNEECTL_BUILD_BENCH=ON -DKNEECTL_BUILD_TESTS=OFF >"$results/configure.log" 2>&1 ||
  { cat "$results/configure.log" >&2; exit 1; }
targets=(kneectl_bench_core kneectl_instr)
for t in kneectl_bench_cvode kneectl_bench_csv kneectl_bench_sweep kneectl_bench_fit knee_sim; do
  if cmake --build "$build" --target help 2>/dev/null | grep -q "^$t:"; then targets+=("$t"); fi
done
cmake --build "$build" -j2 --target "${targets[@]}" >&2
mkdir -p "$results"
# Fresh results for every part that runs (a part skipped keeps its old ones).
[ "${BENCH_SKIP_GBENCH:-0}" = 1 ] || rm -f "$results"/core.json "$results"/csv.json "$results"/sweep.json "$results"/cvode.json "$results"/fit.json
[ "${BENCH_SKIP_CALLGRIND:-0}" = 1 ] || rm -f "$results"/cg.* "$results"/instr.txt
[ "${BENCH_SKIP_E2E:-0}" = 1 ] || rm -f "$results"/e2e_*
[ "${BENCH_SKIP_PEER:-0}" = 1 ] || rm -f "$results"/peer.*

gbench() {  # program, output name, extra args...
  local prog=$1 name=$2
  shift 2
  [ -x "$build/bench/$prog" ] || { echo "   ($prog not built, skipped)" >&2; return 0; }
  echo "== $prog" >&2
  "$build/bench/$prog" --benchmark_repetitions="$reps" --benchmark_min_time="$min_time" \
    --benchmark_report_aggregates_only=true --benchmark_out="$results/$name.json" \
    --benchmark_out_format=json "$@" >&2
}
if [ "${BENCH_SKIP_GBENCH:-0}" != 1 ]; then
  gbench kneectl_bench_core core
  gbench kneectl_bench_csv csv
  gbench kneectl_bench_sweep sweep
  # CVODE is slow (a 1000 s run takes seconds): fewer repetitions, no minimum time.
  reps_saved=$reps
  reps=$(( reps < 5 ? reps : 5 ))
  gbench kneectl_bench_cvode cvode --benchmark_min_time=0
  # knee_fit's 11-key fit takes seconds per run: the same few repetitions (docs/identification.md).
  gbench kneectl_bench_fit fit --benchmark_min_time=0
  reps=$reps_saved
fi

# ---- callgrind instruction counts ----------------------------------------------
instr() {  # label, kneectl_instr args... ; prints the Ir total
  valgrind --tool=callgrind --callgrind-out-file="$results/cg.$1" "$build/bench/kneectl_instr" "${@:2}" \
    >"$results/cg.$1.stdout" 2>"$results/cg.$1.log"
  awk '/^summary:/ {print $2; exit}' "$results/cg.$1"
}
if [ "${BENCH_SKIP_CALLGRIND:-0}" != 1 ] && command -v valgrind >/dev/null; then
  echo "== callgrind" >&2
  : >"$results/instr.txt"
  n=10000
  for what in tick tick_float observer rhs rk4tick; do
    a=$(instr "$what.1" "$what" $n)
    b=$(instr "$what.2" "$what" $((2 * n)))
    allocs=$(awk '{print $4}' "$results/cg.$what.2.stdout")
    echo "unit $what $(( (b - a) / n )) $allocs" >>"$results/instr.txt"
  done
  for ds in "100 10" "10 10" "1000 10" "100 1" "100 2" "100 4"; do
    set -- $ds
    a=$(instr "scn.$1.$2.1" scenario 1 "$1" "$2")
    b=$(instr "scn.$1.$2.2" scenario 2 "$1" "$2")
    allocs=$(awk '{print $4}' "$results/cg.scn.$1.$2.2.stdout")
    echo "scenario $1 $2 $((b - a)) $allocs" >>"$results/instr.txt"
  done
  a=$(instr none.1 scenario 0)  # set-up only: what start-up and the set-up cost
  echo "setup 0 $a 0" >>"$results/instr.txt"
fi

# ---- knee_sim end to end ---------------------------------------------------------
knee_sim=$build/apps/knee_sim
e2e() {  # label, knee_sim args... (CSV to a file, summary discarded)
  local label=$1
  shift
  local cmd="$knee_sim --config $config $* > $results/e2e_$label.csv 2> /dev/null"
  if command -v hyperfine >/dev/null; then
    # hyperfine runs it through a shell and subtracts the shell's own start-up.
    hyperfine --warmup 3 --runs "$e2e_runs" --export-json "$results/e2e_$label.json" "$cmd" >/dev/null
  else
    "$python" "$root/bench/time_cmd.py" --runs "$e2e_runs" --json "$results/e2e_$label.json" -- "$cmd"
  fi
}
if [ "${BENCH_SKIP_E2E:-0}" != 1 ] && [ -x "$knee_sim" ]; then
  echo "== knee_sim end to end ($e2e_runs runs)" >&2
  e2e rk4
  e2e cvode --integrator cvode
  e2e rk4_10s --set simulation.duration_s=10
  e2e rk4_1000s --set simulation.duration_s=1000
fi

# ---- the Python peer, same run -----------------------------------------------------
if [ "${BENCH_SKIP_PEER:-0}" != 1 ] && "$python" -c "import numpy, scipy, yaml" 2>/dev/null; then
  echo "== Python peer ($peer_runs runs of the 100 s scenario)" >&2
  # knee_sim runs 10 times just before every peer run, so their ratio is taken
  # under the same load (the machine may be shared).
  companion=()
  [ -x "$knee_sim" ] && companion=(--companion "$knee_sim --config $config > $results/e2e_companion.csv" --companion-runs 10)
  "$python" "$root/bench/time_cmd.py" --runs "$peer_runs" --warmup 0 --json "$results/peer.json" --loop-key peer_loop_s \
    "${companion[@]}" -- "$python scripts/peer_knee_sim.py --config $config --out $results/peer.csv --timing"
fi

# ---- the table -------------------------------------------------------------------
"$python" "$root/bench/report.py" "$results" | tee "$results/table.md"
