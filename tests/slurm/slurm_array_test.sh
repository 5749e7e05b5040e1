#!/usr/bin/env bash
# scripts/slurm_sweep.sh as a real Slurm job array (issue 23): stands up a
# one-node Slurm on localhost (munged, slurmctld and slurmd, each with its own
# files under WORK_DIR and its own ports), submits a 4-task `sbatch --array`
# of a 40-scenario sweep, merges the shards and compares them byte for byte
# with the unsharded run. The daemons are stopped on every exit path.
# Starting slurmd needs root; as another user the test says so and fails.
# Usage: slurm_array_test.sh KNEE_SWEEP SOURCE_DIR WORK_DIR
set -euo pipefail
knee_sweep=$(realpath "$1") src=$(realpath "$2") work=$3

fail() { echo "slurm_array_test: $*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "needs root to start slurmd (CI runs as root); not run as $(id -un)"
for tool in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$tool" >/dev/null || fail "$tool not found: install slurm-wlm and munge (scripts/install_deps.sh)"
done

rm -rf "$work"
mkdir -p "$work"/{munge,state,spool,log,out}
chmod 755 "$work/munge"
pids=()
stop_daemons() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
}
show_logs() { tail -n 20 "$work"/log/*.log >&2 2>/dev/null || true; }
trap 'rc=$?; [ $rc -eq 0 ] || show_logs; stop_daemons; exit $rc' EXIT

# munge: a fresh key and a private socket, so a system munged is not needed.
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
socket=$work/munge/munge.socket
munged --force --foreground --key-file="$work/munge/munge.key" --socket="$socket" \
  --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/munged.seed" \
  --log-file="$work/log/munged.log" 2>>"$work/log/munged.err" &
pids+=($!)

# Ports of our own (not the 6817/6818 of a system Slurm), from the PID.
ctld_port=$(( 20000 + $$ % 20000 ))
slurmd_port=$(( ctld_port + 1 ))
host=$(hostname -s)
export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<CONF
ClusterName=kneectl_test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SchedulerType=sched/builtin
NodeName=kneenode NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=kneenode Default=YES MaxTime=10 State=UP
CONF

for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || fail "munged did not start"
slurmctld -D -f "$SLURM_CONF" 2>>"$work/log/slurmctld.err" &
pids+=($!)
slurmd -D -N kneenode -f "$SLURM_CONF" 2>>"$work/log/slurmd.err" &
pids+=($!)
idle=
for _ in $(seq 300); do
  if sinfo -h -N -o '%t' 2>/dev/null | grep -qx 'idle'; then idle=yes; break; fi
  sleep 0.1
done
[ -n "$idle" ] || fail "the node did not come up idle in 30 s"

# 40 scenarios of 30 s: 20 drawn strengths x 2 thresholds.
printf '%s\n' 'seed: 5' 'samples: 20' 'parameters:' \
  '  plant.muscle.c0: {uniform: {min: 70, max: 120}}' \
  '  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}' >"$work/sweep.yaml"
sed 's/^  duration_s: 100 .*/  duration_s: 30/' "$src/config/paper.yaml" >"$work/base.yaml"
grep -q '^  duration_s: 30$' "$work/base.yaml"
"$knee_sweep" --config "$work/base.yaml" --sweep "$work/sweep.yaml" >"$work/all.csv" 2>/dev/null

# sbatch copies the script away, so the program comes from KNEE_SWEEP (the
# job inherits this environment).
export KNEE_SWEEP=$knee_sweep
(cd "$work" && timeout 300 sbatch --wait --quiet --array=0-3 --time=5 \
  "$src/scripts/slurm_sweep.sh" "$work/base.yaml" "$work/sweep.yaml" "$work/out") \
  || fail "the array job failed: $(cat "$work"/knee_sweep_*.log 2>/dev/null)"
"$src/scripts/slurm_sweep.sh" --merge "$work/out" >"$work/merged.csv"
[ "$(ls "$work"/out/shard_*.csv | wc -l)" -eq 4 ] || fail "expected 4 shards"
cmp "$work/all.csv" "$work/merged.csv"
[ "$(wc -l <"$work/all.csv")" -eq 41 ] || fail "expected 40 scenarios"
echo "sbatch --array=0-3: 4 shards merged, $(wc -l <"$work/merged.csv") lines, identical to the unsharded run"
