#!/usr/bin/env bash
# The `study` performance goals (issue: studies at scale), measured in one
# run on this machine: peak memory of 2,000 and 20,000 `modes` variants of
# the seed arm (GNU time's maximum resident set size) and the throughput
# against a plain Python loop over the same variants with NumPy/SciPy
# (benches/study_python_loop.py, which also checks every frequency),
# alternated five times, medians.
#
#     pip install -r benches/requirements.txt   # the NumPy and SciPy of docs/studies.md
#     bash benches/study_ratio.sh
#
# MORE_VARIANTS="2000000 4000000" bash benches/study_ratio.sh also measures
# the peak memory of those sizes (about a minute per million variants).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for n in 2000 20000 ${MORE_VARIANTS:-}; do
  sed -e 's/run = "simulate"/run = "modes"/' -e "s/samples = 1000/samples = $n/" \
    problems/study_monte_carlo.toml > "$work/s$n.toml"
  /usr/bin/time -f "%e %M" -o "$work/time$n" target/release/flexarm study "$work/s$n.toml" --out "$work/out$n" --quiet
  read -r secs kb < "$work/time$n"
  echo "flexarm study, $n modes variants: $secs s wall, peak RSS $((kb / 1024)) MB"
done
# Throughput: 20,000 variants of flexarm and the Python loop over 2,000
# of them, alternated five times (both see the same machine load); medians.
python3 - "$work" <<'PY'
import re, statistics, subprocess, sys, time
work = sys.argv[1]
ours, theirs = [], []
for _ in range(5):
    t = time.perf_counter()
    subprocess.run(["target/release/flexarm", "study", f"{work}/s20000.toml", "--out", f"{work}/out20000", "--quiet"], check=True)
    ours.append((time.perf_counter() - t) / 20000)
    line = subprocess.run(["python3", "benches/study_python_loop.py", f"{work}/out2000/study.csv"], check=True, capture_output=True, text=True).stdout
    theirs.append(float(re.search(r"\(([0-9.]+) µs each\)", line).group(1)) * 1e-6)
print(f"python loop: {line.strip()}")
a, b = statistics.median(ours), statistics.median(theirs)
print(f"medians of 5: flexarm {a * 1e6:.1f} µs per variant, python loop {b * 1e6:.0f} µs")
print(f"throughput ratio flexarm / python loop: {b / a:.1f}x (goal 50x)")
PY
