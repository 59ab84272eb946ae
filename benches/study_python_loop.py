"""The reference for the `study` throughput goal: a plain Python loop over
the same variants as a flexarm study of `modes` runs, each variant's model
assembled in vectorized NumPy (the linear model of docs/model.md: Hermite
elements, 6-point Gauss quadrature, the seed's kinematics and lumped
bodies) and solved by SciPy's dense generalized symmetric eigensolver.
It reads the variants' parameters from flexarm's study.csv, so both solve
exactly the same arms, and checks every fundamental frequency against
flexarm's (agreement to 1e-9 relative: the same model, two codes).

    flexarm study /tmp/bench20k.toml --out /tmp/bench20k
    python3 benches/study_python_loop.py /tmp/bench20k/study.csv

The study file is problems/study_monte_carlo.toml with run = "modes" and
samples = 20000 (benches/study_ratio.sh writes it and runs both). Only
what that study varies is read from the table: E of both links, the
payload mass ratio and the hub mass ratio."""
import csv
import sys
import time

import numpy as np
import scipy.linalg

L, ELEMENTS, D, RHO = 1.0, 10, 0.01, 2766.7
JOINT_RATIO, HUB_RADIUS = 0.01, 0.05

# Gauss–Legendre, 6 points on [0, 1].
g, gw = np.polynomial.legendre.leggauss(6)
g, gw = (g + 1) / 2, gw / 2


def hermite(s, h):
    """Hermite cubics and their first and second x-derivatives at s in [0, 1]."""
    n = np.stack([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, h * (-(s**2) + s**3)], -1)
    d1 = np.stack([(-6 * s + 6 * s**2) / h, 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2) / h, -2 * s + 3 * s**2], -1)
    d2 = np.stack([(-6 + 12 * s) / h**2, (-4 + 6 * s) / h, (6 - 12 * s) / h**2, (-2 + 6 * s) / h], -1)
    return n, d1, d2


def model(E, payload_ratio, hub_ratio):
    """M and K of the two-link seed arm (free hub)."""
    links = 2
    per = 2 * ELEMENTS  # nodal DOFs per link (root clamped)
    n = links * (1 + per)
    area, inertia = np.pi * D**2 / 4, np.pi * D**4 / 64
    m_link = RHO * area * L
    total = links * m_link
    h = L / ELEMENTS
    N, N1, N2 = hermite(g, h)
    x_local = g * h
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    tip_row, tip_slope = np.zeros(n), np.zeros(n)
    for k in range(links):
        theta = k * (1 + per)
        base = theta + 1
        # Rows of y and y' at every Gauss point of the link.
        rows = np.zeros((ELEMENTS * 6, n))
        curv = np.zeros((ELEMENTS * 6, n))
        for e in range(ELEMENTS):
            x = e * h + x_local
            r = slice(e * 6, e * 6 + 6)
            rows[r] = tip_row + np.outer(x, tip_slope)
            rows[r, theta] += x
            dofs = [base + 2 * e - 2, base + 2 * e - 1, base + 2 * e, base + 2 * e + 1]
            for j, d in enumerate(dofs):
                if d >= base:
                    rows[r, d] += N[:, j]
                    curv[r, d] += N2[:, j]
        w = np.tile(gw * h, ELEMENTS)
        M += rows.T @ (w[:, None] * RHO * area * rows)
        K += curv.T @ (w[:, None] * E * inertia * curv)
        # The link's tip row and slope row.
        last = base + per - 2
        new_tip = tip_row + L * tip_slope
        new_tip[theta] += L
        new_tip[last] += 1.0
        new_slope = tip_slope.copy()
        new_slope[theta] += 1.0
        new_slope[last + 1] += 1.0
        tip_row, tip_slope = new_tip, new_slope
        mass = JOINT_RATIO * total if k < links - 1 else payload_ratio * total
        M += mass * np.outer(tip_row, tip_row)
    M[0, 0] += 0.5 * hub_ratio * total * HUB_RADIUS**2
    return M, K


def fundamental_hz(E, payload_ratio, hub_ratio):
    M, K = model(E, payload_ratio, hub_ratio)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    elastic = lam[lam > 1e-6 * lam.max()]
    return np.sqrt(elastic[0]) / (2 * np.pi)


rows = list(csv.DictReader(open(sys.argv[1])))
t0 = time.perf_counter()
worst = 0.0
for row in rows:
    f = fundamental_hz(float(row["links.*.youngs_modulus_pa"]), float(row["payload.mass_ratio"]), float(row["hub.mass_ratio"]))
    worst = max(worst, abs(f / float(row["fundamental_hz"]) - 1))
elapsed = time.perf_counter() - t0
print(f"{len(rows)} variants in {elapsed:.3f} s ({1e6 * elapsed / len(rows):.1f} µs each); worst relative gap to flexarm {worst:.2e}")
assert worst < 1e-9, "the Python model is not flexarm's"
