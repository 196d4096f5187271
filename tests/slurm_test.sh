#!/usr/bin/env bash
# scripts/slurm-sweep against a real single-node Slurm: this test writes a minimal slurm.conf
# in a temporary folder, starts munged, slurmctld and slurmd itself (foreground, state in
# that folder, the node's CPUs and memory from the machine), submits a small sweep as an
# array of shards and a dependent merge, waits, compares the merged result with a local
# run, and stops every daemon it started. Exit 77 (SKIPPED) when the daemons cannot start.
set -u
coni=$1
root=$2
skip() { echo "SKIPPED: $*"; exit 77; }
for tool in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$tool" >/dev/null || skip "$tool not installed (scripts/setup installs slurm-wlm and munge)"
done
[ "$(id -u)" = 0 ] || skip "starting slurmd needs root"

tmp=$(mktemp -d /tmp/coni-slurm-XXXXXX)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null
  done
  rm -rf "$tmp"
}
trap cleanup EXIT
logs() { for f in "$tmp"/*.log; do echo "--- $f"; tail -n 15 "$f"; done; }

# munge: its own key, socket, pid and log in $tmp.
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool"
chmod 711 "$tmp/munge"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge/munge.socket
munged --foreground --force --socket="$socket" --key-file="$tmp/munge/munge.key" --pid-file="$tmp/munge/munged.pid" \
  --seed-file="$tmp/munge/munged.seed" --log-file="$tmp/munged.log" >"$tmp/munged.out.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || { logs; skip "munged did not start"; }

# Two free TCP ports (several engineers may run this test at once).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
for _ in $(seq 1 50); do
  port=$((20000 + RANDOM % 30000))
  port_free "$port" && port_free $((port + 1)) && break
done
host=$(hostname -s)
node=coni$$
cpus=$(slurmd -C 2>/dev/null | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' | head -1)
memory=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -1)
[ -n "$cpus" ] || cpus=$(nproc)
[ -n "$memory" ] || memory=1000
conf=$tmp/slurm.conf
cat >"$conf" <<CONF
ClusterName=coni$$
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool/%n
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MessageTimeout=10
SlurmdTimeout=30
InactiveLimit=0
KillWait=2
NodeName=$node NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=coni Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$conf
slurmctld -D -c -f "$conf" >"$tmp/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -f "$conf" -N "$node" >"$tmp/slurmd.out.log" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 1 100); do
  state=$(sinfo -h -n "$node" -o %T 2>/dev/null | head -1)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || { logs; skip "the Slurm daemons did not bring the node up (state '${state:-none}')"; }
echo "ok: slurmctld and slurmd up, node $node idle ($cpus CPUs, $memory MB)"

# The sweep: 2 r x 2 v x 2 omega, 1 s flights, as 2 shards of 1 CPU each.
cat >"$tmp/small.yaml" <<'YAML'
name: slurm-small
scheme: fixed-point
r_m: {from: 0.5, to: 1.0, step: 0.5}
v_mps: {values: [0.5, 1.5]}
omega_radps: {values: [0.31, 1.31]}
duration_s: 1
YAML
if ! submitted=$("$root/scripts/slurm-sweep" "$tmp/small.yaml" "$tmp/merged.csv" --shards 2 --cpus-per-task 1 --coni "$coni"); then
  logs
  echo "FAIL: slurm-sweep could not submit"
  exit 1
fi
echo "ok: $submitted"
for _ in $(seq 1 300); do
  [ -z "$(squeue -h 2>/dev/null)" ] && [ -e "$tmp/merged.csv" ] && break
  sleep 0.2
done
if [ ! -e "$tmp/merged.csv" ]; then
  squeue
  logs
  for f in "$tmp"/merged.csv.shards/*.log; do echo "--- $f"; cat "$f"; done
  echo "FAIL: the merge job wrote no results within 60 s"
  exit 1
fi
[ -e "$tmp/merged.csv.shards/shard-1.csv" ] && [ -e "$tmp/merged.csv.shards/shard-2.csv" ] ||
  { echo "FAIL: the array did not run both shards"; exit 1; }
"$coni" sweep "$tmp/small.yaml" -o "$tmp/local.csv" --no-progress >/dev/null || { echo "FAIL: the local sweep"; exit 1; }
if ! "$coni" sweep compare "$tmp/local.csv" "$tmp/merged.csv"; then
  echo "FAIL: the Slurm result differs from the local one"
  exit 1
fi
echo "slurm test: 1 passed, 0 failed"
