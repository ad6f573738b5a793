"""Step pathctl's controller from your own loop: your integrator, your sensors, your actuators.

The plant here is a second Pinocchio model of the same URDF integrated by semi-implicit Euler at
1 kHz (pathctl's controller never sees it); the controller reads noisy joint encoders and its
torques pass through actuator saturation. Swap the three marked lines for your simulator or arm.

    python examples/own_loop.py                      # the RTR arm on the paper's helix
    python examples/own_loop.py --scenario panda-helix --duration 10
"""

import argparse

import numpy as np
import pinocchio as pin

import pathctl

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--scenario", default="default", help="shipped name or TOML file")
parser.add_argument(
    "--duration", type=float, default=pathctl.RunConfig.duration, help="simulated seconds"
)
parser.add_argument("--noise", type=float, default=0.0, help="encoder noise std (rad or m)")
args = parser.parse_args()

follower = pathctl.Scenario.load(args.scenario).follower()
robot = follower.robot
plant = pathctl.Robot.load(robot.urdf or robot.name, robot.frame)  # an independent model copy
limit = robot.effort_limits  # N·m or N, from the URDF
rng = np.random.default_rng(0)

dt = 1e-3  # s: a 1 kHz loop
q, v = follower.reset_state  # the scenario's start: the follower is reset there, ready to step
for k in range(int(args.duration / dt) + 1):
    q_measured = pin.integrate(robot.model, q, rng.normal(0.0, args.noise, robot.nv))  # sensors
    cmd = follower.step(k * dt, q_measured, v)
    u = np.clip(cmd.u, -limit, limit)  # actuators
    a = pin.aba(plant.model, plant.data, q, v, u)  # your physics: semi-implicit Euler
    v = v + dt * a
    q = pin.integrate(plant.model, q, v * dt)

print(f"t = {cmd.t:.3f} s  |e_xi| = {np.linalg.norm(cmd.e_xi):.3e} m  s = {cmd.s:.4f} m")
