#!/bin/bash
# A one-node Slurm cluster on this machine, for trying `interpslam compare --emit-slurm` without a
# real cluster (and for its e2e test). Everything lives in DIR: a munge key and socket of its own,
# slurm.conf, state, spool and logs; nothing under /etc is touched and no service is enabled.
#
#   sudo scripts/slurm-local-cluster.sh start DIR   # munged + slurmctld + slurmd on localhost
#   export SLURM_CONF=DIR/slurm.conf                # then sbatch / squeue / sinfo talk to it
#   sudo scripts/slurm-local-cluster.sh stop DIR    # scontrol shutdown, munged stopped
#
# Needs root (slurmd runs the jobs as their user) and Debian's slurm-wlm and munge packages.
# Exit codes: 0 started (or stopped), 77 it cannot run here (the reason on stderr: not root, a
# program missing), 1 the daemons did not come up (the log's last lines on stderr).
set -u

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
action=$1
dir=$2

cannot() { echo "slurm-local-cluster: $*" >&2; exit 77; }

stop_cluster() {
  if [ -f "$dir/slurm.conf" ]; then
    SLURM_CONF="$dir/slurm.conf" timeout 20 scontrol shutdown >/dev/null 2>&1 || true
  fi
  for f in slurmd.pid slurmctld.pid; do
    for _ in $(seq 1 50); do
      [ -f "$dir/$f" ] && kill -0 "$(cat "$dir/$f")" 2>/dev/null || break
      sleep 0.1
    done
    [ -f "$dir/$f" ] && kill "$(cat "$dir/$f")" 2>/dev/null || true
  done
  [ -f "$dir/munged.pid" ] && kill "$(cat "$dir/munged.pid")" 2>/dev/null || true
  rm -f "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munged.pid"
}

case "$action" in
  stop)
    [ -d "$dir" ] || { echo "slurm-local-cluster: $dir: no such folder" >&2; exit 2; }
    stop_cluster
    exit 0
    ;;
  start) ;;
  *) usage ;;
esac

[ "$(id -u)" -eq 0 ] || cannot "needs root (slurmd runs each job as its user)"
for p in munged mungekey slurmctld slurmd sbatch sinfo scontrol; do
  command -v "$p" >/dev/null 2>&1 || cannot "$p not found (apt-get install slurm-wlm munge)"
done

mkdir -p "$dir/state" "$dir/spool" "$dir/log" || exit 1
dir=$(cd "$dir" && pwd)
chmod 700 "$dir"
host=$(hostname -s)
# ports of our own, so that a cluster already on this machine (or a second test) is not disturbed
base=$((20000 + ($$ % 10000) * 2))

mungekey --create --keyfile="$dir/munge.key" --force >/dev/null 2>&1 || cannot "mungekey failed"
chmod 600 "$dir/munge.key"
munged --force --socket="$dir/munge.sock" --key-file="$dir/munge.key" --pid-file="$dir/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munge.seed" || { echo "slurm-local-cluster: munged did not start" >&2; tail -n 5 "$dir/log/munged.log" >&2; exit 1; }

cat >"$dir/slurm.conf" <<EOF
# written by scripts/slurm-local-cluster.sh: a one-node test cluster in $dir
ClusterName=interpslam-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
SlurmctldPort=$base
SlurmdPort=$((base + 1))
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

export SLURM_CONF="$dir/slurm.conf"
failed() {
  echo "slurm-local-cluster: $1" >&2
  tail -n 5 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 2>/dev/null
  stop_cluster
  exit 1
}
slurmctld -f "$SLURM_CONF" || failed "slurmctld did not start"
slurmd -f "$SLURM_CONF" || failed "slurmd did not start"
for _ in $(seq 1 100); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null)
  case "$state" in idle*) echo "slurm-local-cluster: up in $dir (export SLURM_CONF=$SLURM_CONF)"; exit 0 ;; esac
  sleep 0.2
done
failed "the node did not become idle within 20 s (state: ${state:-none})"
