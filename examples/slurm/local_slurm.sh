#!/bin/bash
# End to end on a real Slurm: brings up a single-node cluster on this
# machine (Debian's slurm-wlm and munge; as root, loopback only), runs a
# study as a job array numbered 4-6 (three shards; Slurm arrays need not
# start at 0 or 1) plus a dependent merge job, and checks the merged
# study.csv against the unsharded run byte for byte. About 3 minutes, most
# of it apt-get. Not part of CI: it needs root and system packages.
#
#   bash examples/slurm/local_slurm.sh [FILE]   # default problems/study_grid_payload_length.toml
set -euo pipefail
cd "$(dirname "$0")/../.."
file=${1:-problems/study_grid_payload_length.toml}
[ "$(id -u)" = 0 ] || { echo "run as root (it starts slurmctld, slurmd and munged)"; exit 2; }
command -v slurmctld >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null
cargo build --release --quiet
flexarm=$PWD/target/release/flexarm

dir=$(mktemp -d /tmp/flexarm-slurm.XXXXXX)
host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
mkdir -p "$dir"/{state,spool,log}
cat > "$dir/slurm.conf" <<CONF
ClusterName=flexarm-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
started_munge=
stop() {
  for p in slurmd slurmctld; do
    [ -f "$dir/$p.pid" ] && kill "$(cat "$dir/$p.pid")" 2>/dev/null || true
  done
  [ -n "$started_munge" ] && pkill -x munged || true
}
trap stop EXIT
mkdir -p /run/munge && chown munge:munge /run/munge /var/lib/munge /var/log/munge /etc/munge
if ! pgrep -x munged >/dev/null; then
  runuser -u munge -- /usr/sbin/munged --force
  started_munge=1
fi
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 1; done
sinfo

out=$dir/results/study
export FLEXARM=$flexarm
array=$(sbatch --parsable --chdir="$PWD" --output="$dir/log/task-%a.out" --cpus-per-task=1 \
  --array=4-6 examples/slurm/study.sbatch "$file" "$out")
merge=$(sbatch --parsable --chdir="$PWD" --output="$dir/log/merge.out" --dependency=afterany:"$array" \
  --wrap "$flexarm merge $out-shard-1-of-3 $out-shard-2-of-3 $out-shard-3-of-3 --out $out --quiet")
echo "array job $array (tasks 4-6), merge job $merge"
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 1
done
sacct -j "$array,$merge" -n -o JobID,State,ExitCode 2>/dev/null || true
"$flexarm" study "$file" --out "$dir/unsharded" --quiet
for k in 1 2 3; do
  python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print('shard', s['shard'], 'rows', s['rows'])" \
    "$out-shard-$k-of-3/summary.json"
done
if cmp "$out/study.csv" "$dir/unsharded/study.csv"; then
  echo "OK: the merged study.csv of the Slurm array equals the unsharded run byte for byte ($(($(wc -l < "$out/study.csv") - 1)) variants)"
else
  echo "FAILED: the merged study differs; logs in $dir/log"
  exit 1
fi
