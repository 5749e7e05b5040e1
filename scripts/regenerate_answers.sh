#!/bin/sh
# Regenerate the regression answer file on purpose.
#
#   scripts/regenerate_answers.sh [path/to/knee_sim]
#
# tests/data/paper_answer.csv is the full knee_sim CSV of the paper scenario
# (config/paper.yaml, 10,001 rows), tests/data/tired_patient_answer.csv that
# of config/tired_patient.yaml (the fatigue estimator, issue 24). tests/regression/paper_answer_test.cpp
# compares every fresh run with it, column by column, with a tolerance stated
# per column, and fails on any behaviour change. When a change is intended:
#
#   1. build knee_sim (e.g. cmake --build build/default --target knee_sim),
#   2. run this script,
#   3. review `git diff --stat tests/data/paper_answer.csv` and the summary it
#      prints (a change in the spec section 8 figures belongs in the commit
#      message), and regenerate docs/reproduction.md with
#      scripts/make_reproduction.py,
#   4. commit the answer file together with the change that caused it.
#
# knee_sim is taken from the first argument, else $KNEE_SIM, else the first of
# build/default/apps/knee_sim and build/*/apps/knee_sim that exists.
set -eu

repo=$(cd "$(dirname "$0")/.." && pwd)
knee_sim=${1:-${KNEE_SIM:-}}
if [ -z "$knee_sim" ]; then
  for candidate in "$repo"/build/default/apps/knee_sim "$repo"/build/*/apps/knee_sim; do
    if [ -x "$candidate" ]; then knee_sim=$candidate; break; fi
  done
fi
if [ -z "$knee_sim" ] || [ ! -x "$knee_sim" ]; then
  echo "regenerate_answers.sh: no knee_sim binary found; build it or pass its path" >&2
  exit 2
fi

# One answer file per config: tests/data/<name>_answer.csv from config/<name>.yaml.
regenerate() {
  name=$1
  answer="$repo/tests/data/${name}_answer.csv"
  tmp="$answer.tmp.$$"
  trap 'rm -f "$tmp"' EXIT
  echo "regenerate_answers.sh: $knee_sim --config config/$name.yaml > tests/data/${name}_answer.csv" >&2
  # Run from the repository so the summary names the config as config/<name>.yaml.
  (cd "$repo" && "$knee_sim" --config "config/$name.yaml") > "$tmp"
  rows=$(($(wc -l < "$tmp") - 1))
  if [ "$rows" -ne 10001 ]; then
    echo "regenerate_answers.sh: expected 10001 data rows, got $rows; answer file left unchanged" >&2
    exit 1
  fi
  mv "$tmp" "$answer"
  trap - EXIT
  if command -v git > /dev/null 2>&1 && git -C "$repo" rev-parse --git-dir > /dev/null 2>&1; then
    git -C "$repo" diff --stat -- "tests/data/${name}_answer.csv" >&2 || true
  fi
  echo "regenerate_answers.sh: wrote $rows rows to tests/data/${name}_answer.csv; review the diff before committing" >&2
}
regenerate paper
# Issue 24: the estimator with its disturbance state.
regenerate tired_patient
