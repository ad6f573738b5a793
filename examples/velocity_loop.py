"""Drive a velocity-controlled arm (a joint-velocity interface, like UR's speed commands) with
``Command.qdot_ref``, the kinematic law (41), at 500 Hz.

The arm's own joint servos are modelled as a first-order lag of time constant ``--lag`` seconds
(v̇ = (q̇_cmd - v) / lag, integrated exactly over each period); pathctl never sees that model.
Torques (``Command.u``) are not used: the arm closes its own velocity loops.

    python examples/velocity_loop.py
    python examples/velocity_loop.py --scenario panda-helix --duration 10
"""

import argparse
import math

import numpy as np

import pathctl

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--scenario", default="default", help="shipped name or TOML file")
parser.add_argument(
    "--duration", type=float, default=pathctl.RunConfig.duration, help="simulated seconds"
)
parser.add_argument("--lag", type=float, default=0.01, help="servo time constant (s)")
args = parser.parse_args()

follower = pathctl.Scenario.load(args.scenario).follower()
robot = follower.robot
dt = 1.0 / 500.0  # s
decay = math.exp(-dt / args.lag)

q, v = follower.reset_state  # the scenario's start: the follower is reset there, ready to step
for k in range(int(args.duration / dt) + 1):
    cmd = follower.step(k * dt, q, v)  # read the joints, get the speed command
    v_next = cmd.qdot_ref + (v - cmd.qdot_ref) * decay  # the arm's servos track it
    # exact integral of v over the period under the lag, applied on the configuration manifold
    dq = cmd.qdot_ref * dt + (v - cmd.qdot_ref) * args.lag * (1.0 - decay)
    q, v = robot.integrate(q, dq), v_next

print(f"t = {cmd.t:.3f} s  |e_xi| = {np.linalg.norm(cmd.e_xi):.3e} m  s = {cmd.s:.4f} m")
