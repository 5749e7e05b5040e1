#!/usr/bin/env bash
# Long libFuzzer runs of the fuzz/ targets (issue 11), with clang from Debian.
#
#   scripts/fuzz.sh [TARGET|all] [SECONDS]   fuzz each target for SECONDS (default 600)
#   scripts/fuzz.sh merge [TARGET|all]       minimise the scratch corpus into fuzz/corpus/
#
# TARGET is fuzz_config_text, fuzz_config_overrides, fuzz_capi or fuzz_sweep_file. Builds
# build/fuzz (clang, -fsanitize=fuzzer,address,undefined), then runs each
# target on one worker at nice 15 with -timeout=1 (an input over 1 s is a
# hang), -rss_limit_mb=2048 and -malloc_limit_mb=2048 (past 2 GB is an OOM).
# New inputs go to build/fuzz/runs/<target>/corpus (the checked-in
# fuzz/corpus/<target> is only read), crashes, hangs and OOMs to
# build/fuzz/runs/<target>/artifacts/, the log to build/fuzz/runs/<target>/log.
# At the end it prints each target's executions and libFuzzer's last line.
#
# max_len: the loader takes files up to 1 MiB, but libFuzzer spends its time
# in proportion to input size and mutates long inputs slowly; the scanner and
# schema bugs a config can hit show up in a few hundred bytes, so the text
# targets default to 64 KiB (still 16x paper.yaml), which runs several times
# more executions per second than 1 MiB and still lets deep nesting and alias
# bombs through. KNEECTL_FUZZ_MAX_LEN=1048576 fuzzes at the full limit. The C
# API target reads at most ~90 bytes of params and a few bytes per tick under
# a 1024-tick budget, so 16 KiB covers every input it can use.
#
# Environment: KNEECTL_FUZZ_BUILD (build dir), KNEECTL_FUZZ_WORK (runs dir),
# KNEECTL_FUZZ_MAX_LEN, KNEECTL_FUZZ_FLAGS (extra libFuzzer flags, e.g.
# -use_value_profile=1 or -seed=1), KNEECTL_FUZZ_BUILD_JOBS (default 2).
set -uo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=${KNEECTL_FUZZ_BUILD:-$root/build/fuzz}
work=${KNEECTL_FUZZ_WORK:-$build/runs}
all_targets=(fuzz_config_text fuzz_config_overrides fuzz_capi fuzz_sweep_file fuzz_sm4_reply)

mode=run
if [[ ${1:-} == merge ]]; then
  mode=merge
  shift
fi
target=${1:-all}
seconds=${2:-600}
if [[ $target == all ]]; then
  targets=("${all_targets[@]}")
elif [[ " ${all_targets[*]} " == *" $target "* ]]; then
  targets=("$target")
else
  echo "fuzz.sh: unknown target '$target' (one of: ${all_targets[*]}, all)" >&2
  exit 2
fi

command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

nice -n 10 cmake -S "$root" -B "$build" -G Ninja \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DKNEECTL_BUILD_FUZZERS=ON -DKNEECTL_BUILD_TESTS=OFF -DKNEECTL_BUILD_APPS=ON >/dev/null || exit 2
nice -n 10 cmake --build "$build" -j "${KNEECTL_FUZZ_BUILD_JOBS:-2}" --target "${targets[@]}" || exit 2

dict_of() {
  case $1 in
    fuzz_config_text | fuzz_sweep_file) echo "-dict=$root/fuzz/config.dict" ;;
    fuzz_config_overrides) echo "-dict=$root/fuzz/overrides.dict" ;;
  esac
}
max_len_of() {
  case $1 in
    fuzz_capi) echo "${KNEECTL_FUZZ_MAX_LEN:-16384}" ;;
    *) echo "${KNEECTL_FUZZ_MAX_LEN:-8192}" ;;
  esac
}

status=0
for t in "${targets[@]}"; do
  dir=$work/$t
  mkdir -p "$dir/corpus" "$dir/artifacts"
  common=(-timeout=1 -rss_limit_mb=2048 -malloc_limit_mb=2048 "-max_len=$(max_len_of "$t")")
  if [[ $mode == merge ]]; then
    # Adds to the checked-in corpus only the scratch inputs that reach new
    # edges (-use_counters=0: edges, not hit counts, so it stays a few hundred
    # files rather than thousands).
    nice -n 15 "$build/fuzz/$t" -merge=1 -use_counters=0 "${common[@]}" "$root/fuzz/corpus/$t" "$dir/corpus" 2>&1 |
      tail -n 1
    continue
  fi
  echo "== $t: $seconds s"
  # shellcheck disable=SC2046,SC2086
  nice -n 15 "$build/fuzz/$t" "${common[@]}" $(dict_of "$t") ${KNEECTL_FUZZ_FLAGS:-} \
    -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="$dir/artifacts/" \
    "$dir/corpus" "$root/fuzz/corpus/$t" >"$dir/log" 2>&1
  rc=$?
  [[ $rc -ne 0 ]] && status=1 && echo "   FAILED (libFuzzer exit $rc): see $dir/log and $dir/artifacts/"
done

if [[ $mode == run ]]; then
  echo
  printf '%-24s %14s  %s\n' target executions "libFuzzer's last status line"
  for t in "${targets[@]}"; do
    log=$work/$t/log
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    last=$(grep -E '^#[0-9]+' "$log" | tail -n 1)
    printf '%-24s %14s  %s\n' "$t" "${execs:-?}" "$last"
    ls "$work/$t/artifacts" 2>/dev/null | sed 's/^/    artifact: /'
  done
fi
exit $status
