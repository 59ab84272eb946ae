"""The reference for the `simulate` performance goal: the same model (M and
K exported by `cargo run --release --example export_model`), integrated by
the same scheme (Newmark, average acceleration, from rest), every step's
outputs written to CSV, in vectorized NumPy. It also checks that its
response agrees with flexarm's `response.csv`.

    cargo run --release --example export_model -- problems/paper_sine.toml > /tmp/model.json
    python3 benches/numpy_reference.py /tmp/model.json /tmp/numpy.csv [flexarm response.csv]

Only sine torques are modelled here (the seed's study)."""
import json
import sys
import time

t_start = time.perf_counter()
import numpy as np  # noqa: E402

model = json.load(open(sys.argv[1]))
M = np.array(model["mass"])
K = np.array(model["stiffness"])
n = M.shape[0]
dt = model["time_step_s"]
steps = model["steps"]
beta, gamma = 0.25, 0.5

# Generalized force per unit torque of each actuator; sine profiles.
B = np.zeros((n, len(model["theta"])))
amp, dur = [], []
for k, (i, tq) in enumerate(zip(model["theta"], model["torques"])):
    if i is not None:
        B[i, k] = 1.0
    amp.append(tq.get("amplitude_nm", 0.0) if tq["profile"] == "sine" else 0.0)
    dur.append(tq.get("duration_s", 1.0))
amp, dur = np.array(amp), np.array(dur)
t = np.arange(steps + 1) * dt
tau = np.where(t[:, None] <= dur, amp * np.sin(2 * np.pi * t[:, None] / dur), 0.0)
F = tau @ B.T  # (steps + 1) × n

# Output rows: θ_k, tip deflections, Y_N.
rows = []
for i in model["theta"]:
    r = np.zeros(n)
    if i is not None:
        r[i] = 1.0
    rows.append(r)
for i in model["tip"]:
    r = np.zeros(n)
    r[i] = 1.0
    rows.append(r)
r = np.zeros(n)
for i, c in model["y_tip"]:
    r[i] += c
rows.append(r)
O = np.array(rows)

# Newmark in effective-stiffness form, the inverse computed once.
from scipy.linalg import cho_factor, cho_solve  # noqa: E402

Keff = cho_factor(K + M / (beta * dt * dt))
q = np.zeros(n)
v = np.zeros(n)
a = np.linalg.solve(M, F[0] - K @ q)
out = np.empty((steps + 1, O.shape[0]))
out[0] = O @ q
for s in range(1, steps + 1):
    rhs = F[s] + M @ (q / (beta * dt * dt) + v / (beta * dt) + (0.5 / beta - 1.0) * a)
    q_new = cho_solve(Keff, rhs)
    a_new = (q_new - q) / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1.0) * a
    v = v + dt * ((1.0 - gamma) * a + gamma * a_new)
    q, a = q_new, a_new
    out[s] = O @ q
np.savetxt(sys.argv[2], np.column_stack([t, out]), delimiter=",", fmt="%.17g")
print(f"numpy: {time.perf_counter() - t_start:.3f} s for {steps} steps, {n} DOFs")

if len(sys.argv) > 3:
    # θ_k, tip_k and y_tip: the columns after t_s (the torques follow).
    ref = np.loadtxt(sys.argv[3], delimiter=",", skiprows=1)[:, 1 : 1 + out.shape[1]]
    scale = np.abs(ref).max(axis=0)
    err = (np.abs(ref - out) / scale).max()
    print(f"largest difference from flexarm, relative to each output's peak: {err:.2e}")
