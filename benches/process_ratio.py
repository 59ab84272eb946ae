"""The `simulate` performance goal as one ratio, measured in one run: the
whole `flexarm simulate problems/paper_sine.toml` process against
`numpy_reference.py` on the same exported model, interleaved so both see
the same machine load; medians of 25 flexarm and 5 NumPy runs.

    pip install -r benches/requirements.txt   # the NumPy and SciPy measured in docs/performance.md
    cargo build --release
    cargo run --release --example export_model -- problems/paper_sine.toml > /tmp/model.json
    python3 benches/process_ratio.py /tmp/model.json
"""
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

root = pathlib.Path(__file__).resolve().parent.parent
flexarm = [str(root / "target/release/flexarm"), "simulate", str(root / "problems/paper_sine.toml"), "--quiet"]
numpy = ["python3", str(root / "benches/numpy_reference.py"), sys.argv[1]]


def seconds(command):
    t = time.perf_counter()
    subprocess.run(command, stdout=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t


with tempfile.TemporaryDirectory() as tmp:
    ours, theirs = [], []
    for _ in range(5):
        theirs.append(seconds(numpy + [f"{tmp}/numpy.csv"]))
        ours += [seconds(flexarm + ["--out", f"{tmp}/flexarm"]) for _ in range(5)]
a, b = statistics.median(ours), statistics.median(theirs)
print(f"flexarm {a * 1e3:.1f} ms, NumPy {b:.2f} s (medians): {b / a:.0f}x")
