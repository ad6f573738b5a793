"""The same controller on a plant whose model differs: every inertial parameter of the plant is
``--factor`` times the controller's. The computed-torque law (42) keeps an error; the adaptive law
(51)-(52) with the common scale of all inertial parameters unknown estimates it and converges.

The follower is built from objects (robot, path, frame, pace, dynamic law), not from a scenario;
the plant is pathctl's :class:`~pathctl.PinocchioPlant` used through the ``Plant`` protocol
(reset, state, apply, advance), the same calls another engine or a real arm would answer.

    python examples/adaptive_mismatch.py --factor 1.2
"""

import argparse

import numpy as np

import pathctl

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--factor", type=float, default=1.2, help="plant inertia / model inertia")
parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
args = parser.parse_args()

robot = pathctl.Robot.load("rtr", "tip")
helix = pathctl.Helix()  # a = 1 m, b = 0.1 m: eq. (57) with the paper's values
# the pace is the follower's default, eq. (58) with sdot = 0.2 m/s
q0 = np.array([0.0, -0.8, 1.8])  # rad, m, rad

# one unknown a: the plant's parameters are a x the model's (a_true = 1 as far as the model knows)
scale = pathctl.UnknownParameters.linear(
    robot, robot.parameters[:, None], np.zeros_like(robot.parameters), [1.0], ["scale"]
)
laws = {
    "computed torque (42)": pathctl.ComputedTorque(robot, pathctl.ComputedTorqueConfig(Kd=100.0)),
    "adaptive (51)-(52)": pathctl.AdaptiveController(
        scale, pathctl.AdaptiveConfig(Kd=100.0, Gamma=1e-3)
    ),
}
for name, law in laws.items():
    a0 = [1.0] if law.n_params else None  # start from the model's belief
    follower = pathctl.PathFollower(robot, helix, dynamic=law, a0=a0)
    plant = pathctl.PinocchioPlant(robot, mass_factor=args.factor, substeps=2)
    plant.reset(q0, np.zeros(robot.nv))
    follower.reset(q0)
    dt = 1e-3  # s
    for k in range(int(args.duration / dt) + 1):
        t, q, v = plant.state()
        cmd = follower.step(k * dt, q, v)
        plant.apply(cmd.u)
        plant.advance(dt)
    estimate = f"  a_hat = {cmd.a_hat[0]:.4f}" if law.n_params else ""
    print(f"{name:<22s} |e_xi({cmd.t:.0f} s)| = {np.linalg.norm(cmd.e_xi):.3e} m{estimate}")
