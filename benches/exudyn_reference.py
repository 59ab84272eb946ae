"""An independent nonlinear multibody model of problems/paper_sine_nonlinear.toml
in Exudyn (pip install exudyn), for cross-checks while developing; CI does
not run it. Geometrically exact 2D beams (ObjectBeamGeometricallyExact2D:
rigid-body nodes x, y, rotation; shear stiffness of the real section, which
for L/d = 100 is Euler-Bernoulli to ~1e-4), the hub a rigid body on the
root node held at the origin, the joint two nodes with coincident positions
(rotation free), lumped joint and payload masses, the seed's sine torques,
Newmark's average-acceleration rule at 1e-4 s for 4 s.

Prints the final angles, the residual tip deflections and the whole run's
wall time as JSON:

    python3 benches/exudyn_reference.py [elements_per_link]
"""

import json
import math
import sys
import time

import exudyn as exu
import exudyn_common
from exudyn.itemInterface import (
    LoadTorqueVector,
    MarkerNodeCoordinate,
    MarkerNodeRigid,
    NodePointGround,
    NodeRigidBody2D,
    ObjectBeamGeometricallyExact2D,
    ObjectConnectorCoordinate,
    ObjectRigidBody2D,
    SensorNode,
)


def build(elements):
    E, rho, d, length = 69.0e9, 2766.7, 0.01, 1.0
    area, second = math.pi * d * d / 4, math.pi * d**4 / 64
    shear = E / (2 * 1.33) * area * 0.9
    m_links = 2 * rho * area * length
    hub_inertia = 0.5 * 5.0 * m_links * 0.05**2
    joint_mass, payload_mass = 0.01 * m_links, 0.02 * m_links

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    h = length / elements
    links = []
    for k in range(2):
        nodes = [
            mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[k * length + i * h, 0, 0]))
            for i in range(elements + 1)
        ]
        for a, b in zip(nodes, nodes[1:]):
            mbs.AddObject(
                ObjectBeamGeometricallyExact2D(
                    nodeNumbers=[a, b],
                    length=h,
                    massPerLength=rho * area,
                    crossSectionInertia=rho * second,
                    bendingStiffness=E * second,
                    axialStiffness=E * area,
                    shearStiffness=shear,
                    visualization={"show": False, "drawHeight": 0.0, "color": [-1, -1, -1, -1]},
                )
            )
        links.append(nodes)
    root, joint_a, joint_b, tip = links[0][0], links[0][-1], links[1][0], links[1][-1]
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=root, mass=5.0 * m_links, inertia=hub_inertia))
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=joint_a, mass=joint_mass, inertia=0.0))
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=tip, mass=payload_mass, inertia=0.0))

    def tie(n1, c1, n2, c2):
        m1 = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n1, coordinate=c1))
        m2 = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n2, coordinate=c2))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m1, m2]))

    for c in range(2):
        tie(ground, c, root, c)
        tie(joint_a, c, joint_b, c)

    def sine(amplitude):
        return lambda mbs, t, load: [0, 0, amplitude * math.sin(math.pi * t) if t <= 2.0 else 0.0]

    def torque(node, amplitude):
        marker = mbs.AddMarker(MarkerNodeRigid(nodeNumber=node))
        mbs.AddLoad(LoadTorqueVector(markerNumber=marker, loadVector=[0, 0, 0], loadVectorUserFunction=sine(amplitude)))

    torque(root, 0.2)
    torque(joint_b, 0.04)
    torque(joint_a, -0.04)
    sensors = {
        name: mbs.AddSensor(
            SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates)
        )
        for name, n in [("root", root), ("joint_a", joint_a), ("joint_b", joint_b), ("tip", tip)]
    }
    mbs.Assemble()
    return sc, mbs, sensors, (root, joint_a, joint_b, tip), h


def run(elements):
    start = time.perf_counter()
    sc, mbs, sensors, _, _ = build(elements)
    # Exudyn's default Newton tolerances (1e-8 relative to each step's
    # initial residual) fail near roundoff here and cut the step a
    # thousandfold; these keep 1 to 2 iterations a step and change θ(t)
    # by ~1e-6 relative.
    exu.SolveDynamic(mbs, exudyn_common.newmark(4.0, 1e-4, absolute=1e-6, relative=1e-4))
    seconds = time.perf_counter() - start
    return exudyn_common.outputs(mbs, sensors, 1.0, 1.0), seconds


if __name__ == "__main__":
    elements = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    out, seconds = run(elements)
    residual = [i for i, t in enumerate(out["t"]) if t > 2.0]
    print(
        json.dumps(
            {
                "elements_per_link": elements,
                "seconds": seconds,
                "final_theta1_rad": out["theta1_rad"][-1],
                "final_theta2_rad": out["theta2_rad"][-1],
                "residual_peak_tip1_m": max(abs(out["tip1_m"][i]) for i in residual),
                "residual_peak_tip2_m": max(abs(out["tip2_m"][i]) for i in residual),
                "final_x_tip_m": out["x_tip_m"][-1],
                "final_y_tip_m": out["y_tip_m"][-1],
            },
            indent=1,
        )
    )
