"""What the Exudyn cross-checks (exudyn_reference.py, exudyn_servo_reference.py)
share: Newmark's average-acceleration rule and the outputs of flexarm's
response.csv, read from the sensors of the root, the joint's two nodes
and the tip of a two-link arm."""

import math

import exudyn as exu


def newmark(end, dt, absolute, relative):
    """Settings of a run to `end` in steps of `dt` (full Newton, the given tolerances)."""
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.solution.sensors.writePeriod = dt
    s.timeIntegration.numberOfSteps = round(end / dt)
    s.timeIntegration.endTime = end
    s.timeIntegration.verboseMode = 0
    s.show.computationTime = False
    s.timeIntegration.generalizedAlpha.useNewmark = True
    s.timeIntegration.generalizedAlpha.newmarkBeta = 0.25
    s.timeIntegration.generalizedAlpha.newmarkGamma = 0.5
    s.timeIntegration.generalizedAlpha.spectralRadius = 1.0
    s.timeIntegration.newton.useModifiedNewton = False
    s.timeIntegration.newton.absoluteTolerance = absolute
    s.timeIntegration.newton.relativeTolerance = relative
    return s


def outputs(mbs, sensors, l1, l2):
    """t, θ₁, θ₂ (relative to link 1's tip), each tip's deflection in its
    link's root frame, and the last tip's position, from the coordinate
    sensors of `root`, `joint_a`, `joint_b` and `tip` (links of lengths l1
    and l2 along x at rest)."""
    data = {k: mbs.GetSensorStoredData(v) for k, v in sensors.items()}
    ref = {"root": (0.0, 0.0), "joint_a": (l1, 0.0), "joint_b": (l1, 0.0), "tip": (l1 + l2, 0.0)}
    out = {k: [] for k in ["t", "theta1_rad", "theta2_rad", "tip1_m", "tip2_m", "x_tip_m", "y_tip_m"]}
    for i in range(len(data["root"])):
        q = {k: (ref[k][0] + data[k][i][1], ref[k][1] + data[k][i][2], data[k][i][3]) for k in data}

        def lateral(a, b, angle):
            return (q[b][0] - q[a][0]) * -math.sin(angle) + (q[b][1] - q[a][1]) * math.cos(angle)

        out["t"].append(data["root"][i][0])
        out["theta1_rad"].append(q["root"][2])
        out["theta2_rad"].append(q["joint_b"][2] - q["joint_a"][2])
        out["tip1_m"].append(lateral("root", "joint_a", q["root"][2]))
        out["tip2_m"].append(lateral("joint_b", "tip", q["joint_b"][2]))
        out["x_tip_m"].append(q["tip"][0])
        out["y_tip_m"].append(q["tip"][1])
    return out
