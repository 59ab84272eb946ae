#!/usr/bin/env bash
# The `study` performance goals (issue: studies at scale), measured in one
# run on this machine: peak memory of 2,000 and 20,000 `modes` variants of
# the seed arm (GNU time's maximum resident set size) and the throughput
# against a plain Python loop over the same variants with NumPy/SciPy
# (benches/study_python_loop.py, which also checks every frequency).
#
#     bash benches/study_ratio.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for n in 2000 20000; do
  sed -e 's/run = "simulate"/run = "modes"/' -e "s/samples = 1000/samples = $n/" \
    problems/study_monte_carlo.toml > "$work/s$n.toml"
  /usr/bin/time -f "%e %M" -o "$work/time$n" target/release/flexarm study "$work/s$n.toml" --out "$work/out$n" --quiet
  read -r secs kb < "$work/time$n"
  echo "flexarm study, $n modes variants: $secs s wall, peak RSS $((kb / 1024)) MB"
done
python_line=$(python3 benches/study_python_loop.py "$work/out2000/study.csv")
echo "python loop: $python_line"
python3 - "$work/time20000" "$python_line" <<'PY'
import re, sys
secs = float(open(sys.argv[1]).read().split()[0])
per_python = float(re.search(r"\(([0-9.]+) µs each\)", sys.argv[2]).group(1)) * 1e-6
per_flexarm = secs / 20000
print(f"throughput ratio flexarm / python loop: {per_python / per_flexarm:.1f}x (goal 50x)")
PY
