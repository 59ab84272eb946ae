#!/bin/bash
# Queues a flexarm study as a Slurm job array of N shards, then the merge
# of the shards into OUT once every task has ended (afterany: a shard with
# failed variants exits 1 but still has its rows).
#
#   examples/slurm/submit.sh FILE N [OUT]      # OUT default results/<file stem>
set -euo pipefail
file=$1
n=$2
out=${3:-results/$(basename "$file" .toml)}
here=$(dirname "$0")
flexarm=${FLEXARM:-flexarm}
array=$(sbatch --parsable --array=1-"$n" "$here/study.sbatch" "$file" "$out")
array=${array%%;*}
merge=$(sbatch --parsable --job-name=flexarm-merge --dependency=afterany:"$array" \
  --output=flexarm-merge-%j.out \
  --wrap "$flexarm merge $(for k in $(seq 1 "$n"); do printf '%s ' "$out-shard-$k-of-$n"; done) --out $out")
echo "array job $array ($n shards), merge job $merge -> $out"
