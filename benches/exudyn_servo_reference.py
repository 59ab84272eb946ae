"""An independent model of problems/tube_arm_vertical_move.toml in Exudyn
(pip install exudyn), for cross-checks while developing; CI does not run it.

Two links of geometrically exact 2D beams (ObjectBeamGeometricallyExact2D;
axial and shear stiffness 100 times the section's, and a hundredth of its
rotary inertia, so that they are the inextensible Euler-Bernoulli links of
the nonlinear model), the hub a rigid body on the root node held at the
origin, the joint two coincident nodes with free rotation, lumped joint
and payload bodies, gravity on every mass. Each servo is a coordinate
spring-damper on its own angle (the hub's rotation, the joint's relative
rotation) whose force is k_p (θ − θ_ref) + k_d (θ̇ − θ̇_ref) − τ_ff, the
feed-forward τ_ff written here from Lagrange's equations of the rigid
two-link arm (as tests/flexarm/nonlinear.rs checks flexarm's). The run
starts in Exudyn's static equilibrium, then Newmark's average-acceleration
rule.

Runs `flexarm simulate` on the same file and prints, per output, the
largest difference over the run relative to the output's peak, and the
final values of both:

    cargo build --release
    python3 benches/exudyn_servo_reference.py [elements_per_link]

Measured (2 s; 11 s at 20 elements per link, 3 min at 40): θ₁ and θ₂
within 5e-8 and 1.2e-7 of their peaks at 20 elements, 4e-8 and 1.2e-7 at
40; the tip deflections within 3.4e-4 and 6.3e-5 at 20, 9.5e-5 and 1.4e-5
at 40: Exudyn's discretization error, falling at its linear elements'
second order. Extrapolated from 20 and 40 (Richardson), its final tips
are flexarm's to 2.8e-7 and 3.9e-6.
"""

import csv
import json
import math
import pathlib
import subprocess
import sys
import tempfile
import tomllib

import exudyn as exu
import exudyn_common
from exudyn.itemInterface import (
    LoadMassProportional,
    MarkerBodyMass,
    MarkerNodeCoordinate,
    NodePointGround,
    NodeRigidBody2D,
    ObjectBeamGeometricallyExact2D,
    ObjectConnectorCoordinate,
    ObjectConnectorCoordinateSpringDamper,
    ObjectRigidBody2D,
    SensorNode,
)

ROOT = pathlib.Path(__file__).resolve().parent.parent
PROBLEM = ROOT / "problems/tube_arm_vertical_move.toml"
STIFF, ROTARY = 1e2, 1e-2
# Newton's absolute tolerance on the residual forces at 20 elements per
# link (N), scaled by the square of the elements: just above their roundoff
# floor, which grows with the elements' axial stiffness (2e-5 N at 20 and
# 5e-5 N at 40 with STIFF = 100; ten times that with 1000). A looser one
# (1e-3 N at 20) lets θ₁ drift by 1e-4 rad over the move; below the floor
# Newton fails and Exudyn cuts the step again and again.
NEWTON_ABSOLUTE_AT_20 = 3e-5


def arm(p):
    """Masses, lengths and drives of the file (the subset it uses)."""
    links = []
    for link in p["links"]:
        d, t = link["diameter_m"], link["section"]["tube_wall_m"]
        area = math.pi * t * (d - t)
        second = math.pi * (d**4 - (d - 2 * t) ** 4) / 64
        links.append((link["length_m"], link["youngs_modulus_pa"], link["density_kg_m3"], area, second))
    total = sum(rho * a * length for length, _, rho, a, _ in links)
    hub = 0.5 * p["hub"]["mass_ratio"] * total * p["hub"]["radius_m"] ** 2
    joint = p["joints"][0]["mass_ratio"] * total
    payload = p["payload"]["mass_ratio"] * total, p["payload"].get("inertia_kg_m2", 0.0)
    drives = []
    for drive in p["drives"]:
        move = drive["move"]
        assert move.get("shape") == "cycloidal" and move.get("start_s", 0.0) == 0.0
        assert drive.get("feedforward") == "rigid"
        drives.append((drive["stiffness_nm_rad"], drive["damping_nms_rad"], move["angle_rad"], move["duration_s"]))
    return links, hub, joint, payload, drives


def cycloidal(angle, duration, t):
    """θ_ref, θ̇_ref, θ̈_ref."""
    if t <= 0.0 or t >= duration:
        return (0.0 if t <= 0.0 else angle), 0.0, 0.0
    s, w = t / duration, 2 * math.pi
    return (
        angle * (s - math.sin(w * s) / w),
        angle / duration * (1 - math.cos(w * s)),
        angle / duration**2 * w * math.sin(w * s),
    )


def feedforward(links, hub, joint, payload, drives, g):
    """τ_ff(t) of both servos: the rigid arm's inverse dynamics along the references."""
    (l1, _, rho1, a1, _), (l2, _, rho2, a2, _) = links
    m1, m2 = rho1 * a1 * l1, rho2 * a2 * l2
    mp, jp = payload
    beyond = joint + m2 + mp
    A = hub + m1 * l1**2 / 3 + beyond * l1**2
    B = m2 * l2**2 / 3 + mp * l2**2 + jp
    C = (m2 * l2 / 2 + mp * l2) * l1
    ga, gb = g * (m1 * l1 / 2 + beyond * l1), g * C / l1

    def at(t):
        (r1, v1, acc1), (r2, v2, acc2) = (cycloidal(ang, dur, t) for _, _, ang, dur in drives)
        a, ad, add = r1, v1, acc1
        b, bd, bdd = r1 + r2, v1 + v2, acc1 + acc2
        qa = A * add + C * math.cos(b - a) * bdd - C * math.sin(b - a) * bd**2 + ga * math.cos(a)
        qb = B * bdd + C * math.cos(b - a) * add + C * math.sin(b - a) * ad**2 + gb * math.cos(b)
        return qa + qb, qb

    return at


def exudyn_run(p, elements):
    links, hub, joint, payload, drives = arm(p)
    g = p["gravity"]["acceleration_m_s2"]
    ff = feedforward(links, hub, joint, payload, drives, g)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    nodes, bodies, x0 = [], [], 0.0
    for length, e, rho, area, second in links:
        h = length / elements
        chain = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x0 + i * h, 0, 0])) for i in range(elements + 1)]
        for a, b in zip(chain, chain[1:]):
            bodies.append(
                mbs.AddObject(
                    ObjectBeamGeometricallyExact2D(
                        nodeNumbers=[a, b],
                        length=h,
                        massPerLength=rho * area,
                        crossSectionInertia=ROTARY * rho * second,
                        bendingStiffness=e * second,
                        axialStiffness=STIFF * e * area,
                        shearStiffness=STIFF * e * area,
                        visualization={"show": False, "drawHeight": 0.0, "color": [-1, -1, -1, -1]},
                    )
                )
            )
        nodes.append(chain)
        x0 += length
    root, joint_a, joint_b, tip = nodes[0][0], nodes[0][-1], nodes[1][0], nodes[1][-1]
    bodies += [
        mbs.AddObject(ObjectRigidBody2D(nodeNumber=root, mass=1.0, inertia=hub)),
        mbs.AddObject(ObjectRigidBody2D(nodeNumber=joint_a, mass=joint, inertia=0.0)),
        mbs.AddObject(ObjectRigidBody2D(nodeNumber=tip, mass=payload[0], inertia=payload[1])),
    ]

    def coordinate(node, c):
        return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=c))

    for c in range(2):
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[coordinate(ground, c), coordinate(root, c)]))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[coordinate(joint_a, c), coordinate(joint_b, c)]))
    for body in bodies:
        marker = mbs.AddMarker(MarkerBodyMass(bodyNumber=body))
        mbs.AddLoad(LoadMassProportional(markerNumber=marker, loadVector=[0, -g, 0]))
    # Before the run (the static solve) the inputs are those of t = 0.
    running = [False]

    def servo(k):
        kp, kd, angle, duration = drives[k]

        def force(mbs, t, item, u, v, stiffness, damping, offset):
            t = t if running[0] else 0.0
            r, dr, _ = cycloidal(angle, duration, t)
            return kp * (u - r) + kd * (v - dr) - ff(t)[k]

        return force

    # The gains are given too: Exudyn's Jacobian of the connector takes them.
    for k, (a, b) in enumerate([(ground, root), (joint_a, joint_b)]):
        mbs.AddObject(
            ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[coordinate(a, 2), coordinate(b, 2)],
                stiffness=drives[k][0],
                damping=drives[k][1],
                springForceUserFunction=servo(k),
            )
        )
    sensors = {
        name: mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates))
        for name, n in [("root", root), ("joint_a", joint_a), ("joint_b", joint_b), ("tip", tip)]
    }
    mbs.Assemble()

    static = exu.SimulationSettings()
    static.solution.file.write = False
    static.staticSolver.verboseMode = 0
    static.staticSolver.numberOfLoadSteps = 10
    static.staticSolver.newton.relativeTolerance = 1e-8
    static.staticSolver.newton.absoluteTolerance = 1e-3
    exu.SolveStatic(mbs, static)
    mbs.systemData.SetODE2Coordinates(mbs.systemData.GetODE2Coordinates(), configuration=exu.ConfigurationType.Initial)
    running[0] = True

    sim = p["simulation"]
    absolute = NEWTON_ABSOLUTE_AT_20 * (elements / 20) ** 2
    exu.SolveDynamic(mbs, exudyn_common.newmark(sim["end_time_s"], sim["time_step_s"], absolute, relative=1e-12))
    return exudyn_common.outputs(mbs, sensors, links[0][0], links[1][0])


def flexarm_run(problem):
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [str(ROOT / "target/release/flexarm"), "simulate", str(problem), "--out", tmp, "--quiet"], check=True
        )
        rows = list(csv.DictReader(open(pathlib.Path(tmp) / "response.csv")))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


if __name__ == "__main__":
    elements = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    p = tomllib.loads(PROBLEM.read_text())
    ours, theirs = flexarm_run(PROBLEM), exudyn_run(p, elements)
    report = {"elements_per_link": elements}
    for key, series in theirs.items():
        if key == "t":
            continue
        n = min(len(series), len(ours[key]))
        peak = max(abs(x) for x in ours[key])
        gap = max(abs(series[i] - ours[key][i]) for i in range(n))
        report[key] = {"gap_of_peak": gap / peak, "final_flexarm": ours[key][-1], "final_exudyn": series[-1]}
    print(json.dumps(report, indent=1))
