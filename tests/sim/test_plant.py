"""The Pinocchio plant against an independent integrator: scipy's Radau on the same equations
of motion, at tolerances far below the plant's error."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from pathctl.robot import Robot
from pathctl.robot.friction import JointFriction
from pathctl.sim import PinocchioPlant


def _reference(robot, q0, u, duration):
    """(q, v) after ``duration`` s under the constant torque u, with the URDF's friction."""
    model, data = robot.model, robot.model.createData()
    losses = JointFriction(model)

    def rates(_t, y):
        q, v = pin.integrate(model, q0, y[: robot.nv]), y[robot.nv :]
        return np.concatenate([v, pin.aba(model, data, q, v, u - losses.torque(v))])

    y0 = np.zeros(2 * robot.nv)
    solved = solve_ivp(rates, (0.0, duration), y0, method="Radau", rtol=1e-11, atol=1e-13)
    return pin.integrate(model, q0, solved.y[: robot.nv, -1]), solved.y[robot.nv :, -1]


def _run(plant, q0, u, periods):
    plant.reset(q0, np.zeros(plant.nv))
    plant.apply(u)
    for _ in range(periods):
        plant.advance(1e-3)
    return plant.state()[1:]


def test_a_plant_whose_friction_is_stiff_is_integrated_implicitly_and_agrees():
    """xarm7 declares 10 N·m·s/rad of damping and 1 N·m of friction on joints of 1e-4 kg·m²: its
    friction's rate is 7e5 1/s, where RK4 at 0.5 ms blows up. The plant integrates it linearly
    implicitly, to first order in its step."""
    xarm = Robot.load("xarm7")
    lo, hi = xarm.position_bounds()
    q0 = 0.5 * (lo + hi)
    u = pin.computeGeneralizedGravity(xarm.model, xarm.data, q0) + np.array(
        [2.0, -1.0, 1.0, 0.5, 0.1, 0.05, 0.02]
    )
    q_ref, v_ref = _reference(xarm, q0, u, 0.1)
    errors = []
    for substeps in (2, 8):
        plant = PinocchioPlant(xarm, substeps=substeps, friction=True)
        q, v = _run(plant, q0, u, 100)
        assert "implicit in the friction" in plant.description
        assert plant.friction_rate > 1e5
        errors.append(np.abs(v - v_ref).max())
        assert np.abs(pin.difference(xarm.model, q_ref, q)).max() < 1e-4
    assert errors[0] < 5e-3 * np.abs(v_ref).max()
    assert errors[1] < errors[0] / 3  # first order: 4x the steps, about 1/4 of the error
    assert np.abs(v_ref).max() > 0.05  # the arm moved


def test_a_plant_with_mild_friction_keeps_rk4_and_agrees_closely():
    panda = Robot.load("panda")
    q0 = panda.default_start()
    u = pin.computeGeneralizedGravity(panda.model, panda.data, q0) + 0.5
    q_ref, v_ref = _reference(panda, q0, u, 0.1)
    plant = PinocchioPlant(panda, friction=True)
    q, v = _run(plant, q0, u, 100)
    assert plant.description == "Pinocchio ABA, RK4 x 2"
    assert np.abs(v - v_ref).max() < 1e-7
    assert np.abs(pin.difference(panda.model, q_ref, q)).max() == pytest.approx(0.0, abs=1e-9)
