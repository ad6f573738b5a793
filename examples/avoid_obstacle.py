"""A redundant arm keeps clear of a table top while its tool stays on the path, in your own loop.

Panda follows its shipped helix; a table top (a box, 0.3 x 0.4 x 0.02 m) stands where the forearm
would pass within a centimetre. ``Collisions`` gives the follower the arm's geometry and the
table; at each step the collision damper joins the limits' QP, and the null space moves the
forearm away while the tool keeps to the path. The loop is a joint-velocity interface at 500 Hz.
Run it with ``--no-avoid`` to see the unavoided clearance.

    python examples/avoid_obstacle.py
"""

import argparse

import numpy as np

import pathctl
from pathctl.control import ConstantPace
from pathctl.robot.collision import CollisionConfig, Collisions
from pathctl.robot.obstacles import Obstacle

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
parser.add_argument("--no-avoid", action="store_true", help="record the distances only")
args = parser.parse_args()

scenario = pathctl.Scenario.load("panda-helix")
robot = scenario.make_robot()
table = Obstacle(name="table", shape="box", size=[0.3, 0.4, 0.02], position=[-0.42, 0.0, 0.69])
world = Collisions(robot, [table], CollisionConfig(avoid=not args.no_avoid))
follower = pathctl.PathFollower(
    robot,
    scenario.make_curve(),
    pace=ConstantPace(0.05),  # m/s
    config=pathctl.FollowerConfig(window=[0.0, 0.6]),  # m: where the start s is searched
    collisions=world,
    q0=scenario.settings.posture.q,
)

dt = 1.0 / 500.0  # s
q, v = follower.q0, np.zeros(robot.nv)
follower.reset(q, v)
closest = np.inf
for k in range(int(args.duration / dt) + 1):
    cmd = follower.step(k * dt, q, v)
    q, v = robot.integrate(q, cmd.qdot_ref * dt), cmd.qdot_ref  # the arm follows q̇_ref
    closest = min(closest, world.closest(q).distance)

print(f"t = {cmd.t:.3f} s  |e_xi| = {np.linalg.norm(cmd.e_xi):.3e} m  s = {cmd.s:.4f} m")
print(f"closest approach = {closest * 1000:.1f} mm (margin {world.config.margin * 1000:.0f} mm)")
