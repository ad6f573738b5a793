"""PathFollower: the cascade stepped from a user's loop. Its step rule converges to the continuous
loop as the period shrinks (first order), rates leaves the states alone, a velocity-level plant
fed qdot_ref converges at the kinematic law's rate, robots and paths that no scenario names work,
and misuse is a clear PathctlError."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pathctl
from pathctl import ConstantPace, Helix, PathFollower, Robot, WaypointSpline
from pathctl.exceptions import InvalidParameterError, PathctlError, UnknownNameError
from pathctl.sim import IntegratorConfig, PinocchioPlant, RunConfig, simulate
from tests.helpers import write_scenario

Q0 = np.array([0.0, -0.8, 1.8])


@pytest.fixture(scope="module")
def rtr() -> Robot:
    return Robot.load("rtr", "tip")


def stepped(follower: PathFollower, rate: float, duration: float) -> tuple[np.ndarray, float]:
    """q and s after ``duration`` s of a loop at ``rate`` Hz on a Pinocchio plant (RK4, ZOH)."""
    plant = PinocchioPlant(follower.robot, substeps=4)
    plant.reset(follower.q0, np.zeros(follower.robot.nv))
    follower.reset()
    dt = 1.0 / rate
    for k in range(int(round(duration * rate))):
        _, q, v = plant.state()
        cmd = follower.step(k * dt, q, v)
        plant.apply(cmd.u)
        plant.advance(dt)
    _, q, _ = plant.state()
    return q, follower.s + dt * cmd.sdot


def stepping_errors(follower: PathFollower) -> list[float]:
    """|q − q_exact| + |s − s_exact| after 2 s of a loop at 250, 1000 and 4000 Hz, against the
    continuous loop integrated at rtol 1e-11."""
    exact = simulate(follower, RunConfig(duration=2.0), IntegratorConfig(rtol=1e-11, atol=1e-13))
    q_ref, s_ref = exact["q"][-1], exact["s"][-1]
    errors = []
    for rate in (250.0, 1000.0, 4000.0):
        q, s = stepped(follower, rate, 2.0)
        errors.append(np.abs(q - q_ref).max() + abs(s - s_ref))
    return errors


@pytest.mark.slow
def test_stepping_converges_to_the_continuous_loop_at_second_order():
    errors = stepping_errors(pathctl.Scenario.load("default").follower())
    assert errors[0] > errors[1] > errors[2]
    for coarse, fine in zip(errors, errors[1:], strict=False):
        assert 10.0 < coarse / fine < 25.0  # x4 the rate, /16 the error: second order


@pytest.mark.slow
def test_stepping_at_the_measured_state_converges_at_first_order():
    """Without the half-period prediction (``predict = false``) a held command lags the
    continuous law by h/2, and the error is first order in h."""
    scenario = pathctl.Scenario.load("default").replace(nonideal={"predict": False})
    errors = stepping_errors(scenario.follower())
    for coarse, fine in zip(errors, errors[1:], strict=False):
        assert 2.5 < coarse / fine < 6.0  # x4 the rate, /4 the error: first order


def test_rates_matches_step_and_leaves_the_state_alone():
    f = pathctl.Scenario.load("paper-adaptive-bishop").follower()
    q, v = f.q0, np.array([0.1, 0.0, -0.2])
    first = f.step(0.0, q, v)
    s, a = f.s, f.a_hat
    again = f.rates(0.0, q, v, s, a)
    np.testing.assert_array_equal(first.u, again.u)
    assert f.s == s and np.array_equal(f.a_hat, a)
    later = f.step(0.01, q, v)  # forward Euler on the held rates
    # off the path, s is then re-read as the projection of the measured point: q has not moved
    assert f.kinematic.formulation == "off-path" and first.sdot != 0.0
    assert f.s == pytest.approx(s, abs=1e-7)  # one Newton step from 0.01 ṡ away
    # the command is evaluated half a period ahead, where the point moving at v projects to
    # s + 0.005 ṡ to first order in h (ṡ = <T, ṗ>/(1 − δ): the projection's own rate)
    assert later.s - f.s == pytest.approx(0.005 * first.sdot, rel=1e-2)
    np.testing.assert_allclose(later.a_hat, a + 0.01 * first.a_hat_dot, atol=1e-15)
    with pytest.raises(AttributeError):  # a command is immutable
        later.u = np.zeros(3)


def test_a_stepped_s_is_the_projection_of_the_measured_point(rtr):
    """The digital loop's s (off-path formulation) against the curve's own Newton projection, one
    period after the arm moved along and off the path; the non-orthogonal s integrates its law."""
    path = Helix()
    kinematic = pathctl.KinematicConfig()
    f = PathFollower(rtr, path, "bishop-arbitrary", kinematic=kinematic, q0=Q0)
    f.reset()
    v = np.array([0.3, -0.2, 0.1])
    first = f.step(0.0, Q0, v)
    q1 = rtr.integrate(Q0, 0.05 * v)
    f.step(0.05, q1, v)
    exact = path.project(rtr.position(q1), s_guess=first.s)
    euler = first.s + 0.05 * first.sdot
    assert abs(euler - exact) > 1e-6  # what forward Euler alone would leave
    assert f.s == pytest.approx(exact, abs=1e-9)
    g = PathFollower(
        rtr,
        path,
        "bishop-arbitrary",
        kinematic=pathctl.KinematicConfig(formulation="non-orthogonal"),
        q0=Q0,
    )
    g.reset()
    first = g.step(0.0, Q0, v)
    g.step(0.05, q1, v)
    assert g.s == pytest.approx(first.s + 0.05 * first.sdot, abs=1e-15)


@pytest.mark.slow
def test_a_velocity_controlled_arm_converges_at_the_kinematic_rate():
    """Ideal joint-velocity interface: the arm moves at qdot_ref held over each 2 ms period (and
    reports that velocity). Then ė_ξ = -K_k e_ξ (eq. 43 with ė_q = 0): |e_ξ| decays like
    exp(-0.5 t) to sampling accuracy."""
    f = pathctl.Scenario.load("default").follower()
    robot, dt = f.robot, 1.0 / 500.0
    q, v = f.q0, np.zeros(robot.nv)
    f.reset(q)
    err = {}
    for k in range(int(20.0 / dt) + 1):
        cmd = f.step(k * dt, q, v)
        if k in (2500, 5000, 7500, 10000):
            err[k] = np.linalg.norm(cmd.e_xi)
        q, v = robot.integrate(q, cmd.qdot_ref * dt), cmd.qdot_ref
    assert err[10000] < 1e-4
    rate = math.log(err[5000] / err[7500]) / 5.0
    assert rate == pytest.approx(0.5, rel=0.02)


@pytest.mark.slow
def test_a_robot_no_scenario_names_on_a_waypoint_path():
    """ur10 from example-robot-data (no scenario uses it), a quintic spline through waypoints
    around its start, the follower built from objects and stepped at 1 kHz."""
    robot = Robot.load("ur10")
    q0 = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
    p0 = robot.position(q0)
    offsets = [[0.03, -0.05, 0], [0, 0.05, 0.02], [-0.06, 0.12, 0], [0, 0.2, -0.03], [0.05, 0.3, 0]]
    points = p0 + np.array([*offsets, [0.0, 0.38, 0.03]])
    path = WaypointSpline(points, degree=5)
    f = PathFollower(
        robot,
        path,
        pace=ConstantPace(0.02),
        dynamic=pathctl.ComputedTorqueConfig(Kd=20.0 * np.diag(robot.mass_matrix(q0))),
        kinematic=pathctl.KinematicConfig(q_rest=q0),
        q0=q0,
    )
    q, s = stepped(f, 1000.0, 6.0)
    cmd = f.rates(6.0, q, np.zeros(robot.nv), s)
    first = f.rates(0.0, q0, np.zeros(robot.nv), f.s0)
    ratio = np.linalg.norm(cmd.e_xi[1:]) / np.linalg.norm(first.e_xi[1:])
    assert ratio == pytest.approx(math.exp(-0.5 * 6.0), rel=0.1)  # K_k = 0.5/s: exp(-K_k t)


def test_misuse_is_a_clear_error(rtr):
    f = PathFollower(rtr, Helix(1.0, 0.1), q0=Q0)
    with pytest.raises(PathctlError, match="not been reset"):
        f.step(0.0, Q0, np.zeros(3))
    f.reset()
    f.step(0.5, Q0, np.zeros(3))
    with pytest.raises(InvalidParameterError, match="backwards"):
        f.step(0.4, Q0, np.zeros(3))
    with pytest.raises(InvalidParameterError, match=r"q must have shape \(3,\)"):
        f.step(0.6, np.zeros(2), np.zeros(3))
    with pytest.raises(InvalidParameterError, match="v must be finite"):
        f.step(0.6, Q0, np.array([0.0, math.nan, 0.0]))
    with pytest.raises(InvalidParameterError, match="t must be a finite time"):
        f.step(math.nan, Q0, np.zeros(3))
    with pytest.raises(InvalidParameterError, match=r"start = 'closest'.*'projection', 'nearest'"):
        PathFollower(rtr, Helix(), config=pathctl.FollowerConfig(start="closest"))
    with pytest.raises(InvalidParameterError, match="a0 must hold 0"):
        PathFollower(rtr, Helix(), a0=[1.0])
    with pytest.raises(InvalidParameterError, match="pace must be a Pace"):
        PathFollower(rtr, Helix(), pace=lambda t: (0.0, 0.2, 0.0))
    with pytest.raises(UnknownNameError, match="bishop-sf-init"):
        PathFollower(rtr, Helix(), "frenet")
    with pytest.raises(InvalidParameterError, match="kinematic singularity"):
        PathFollower(rtr, Helix()).reset(np.array([0.0, -0.8, 0.0]))  # det J = R l3 sin q3


def test_reset_rules_and_readable_state(rtr, tmp_path):
    f = PathFollower(rtr, Helix(1.0, 0.1), q0=Q0, pace=ConstantPace(0.2, s0=7.0))
    f.reset()
    p = rtr.position(Q0)
    s_proj = Helix(1.0, 0.1).project(p, window=(0.0, 5.0))
    assert f.s0 == pytest.approx(s_proj) and f.t == 0.0
    cmd = f.step(0.0, Q0, np.zeros(3))
    assert cmd.e_xi[0] == 0.0  # the pace starts where the virtual object starts
    f.reset(Q0, t=3.0, s=1.25)
    assert f.step(3.0, Q0, np.zeros(3)).kinematic.xi_d[0] == 1.25
    assert isinstance(f.frame, pathctl.Frame) and f.robot is rtr
    np.testing.assert_array_equal(f.q0, Q0)
    toml = tmp_path / "own.toml"
    write_scenario(toml, extends="default", control={"Kk": 1.0})
    g = pathctl.Scenario.load(str(toml)).follower()
    np.testing.assert_allclose(g.kinematic.Kk, np.eye(3))
    h = pathctl.Scenario.load("default").follower()
    np.testing.assert_array_equal(h.q0, Q0)
