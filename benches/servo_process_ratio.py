"""The servo-move cost as one ratio, measured in one run: the whole
`flexarm simulate` process on problems/servo_move.toml (two servos, rigid
feed-forward) against problems/paper_sine.toml (free joints), both 4 s at
Δt = 1e-4, interleaved; medians of 20 runs each.

    cargo build --release
    python3 benches/servo_process_ratio.py
"""
import pathlib
import statistics
import subprocess
import tempfile
import time

root = pathlib.Path(__file__).resolve().parent.parent


def seconds(problem, out):
    command = [str(root / "target/release/flexarm"), "simulate", str(root / "problems" / problem), "--quiet", "--out", out]
    t = time.perf_counter()
    subprocess.run(command, stdout=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t


with tempfile.TemporaryDirectory() as tmp:
    free, servo = [], []
    for _ in range(20):
        free.append(seconds("paper_sine.toml", f"{tmp}/free"))
        servo.append(seconds("servo_move.toml", f"{tmp}/servo"))
a, b = statistics.median(free), statistics.median(servo)
print(f"paper_sine {a * 1e3:.1f} ms, servo_move {b * 1e3:.1f} ms (medians): {b / a:.2f}x")
