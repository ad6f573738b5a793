"""The arm within its own limits: the guard on the command u (pathctl.control.constraints.arm_guard)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pathctl import Scenario
from pathctl.control.constraints import ArmGuard
from pathctl.robot import Robot, load_robot
from pathctl.robot.limits import LimitsConfig

H = 0.01  # s


@pytest.fixture(scope="module")
def panda():
    robot = load_robot("panda")
    return robot, LimitsConfig().joint_limits(robot)


def _state(robot, limits, rng):
    lo, hi = robot.position_bounds()
    q = robot.normalize(np.clip(robot.neutral() + 0.3 * rng.standard_normal(robot.nq), lo, hi))
    v = 0.99 * limits.velocity * rng.choice([-1.0, 1.0], robot.nv)  # every joint near its bound
    return q, v


def test_a_command_within_everything_passes_unchanged(panda):
    robot, limits = panda
    guard = ArmGuard(robot, limits, 0.0, H)
    q = robot.normalize(robot.neutral())
    v = np.zeros(robot.nv)
    u = pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))  # holding against gravity
    kept, changed = guard(q, v, u, pin.difference(robot.model, robot.neutral(), q))
    assert changed == "" and kept is u


def test_the_kept_command_cannot_carry_a_joint_past_its_velocity_limit(panda):
    """Checked by the plant's own route: ABA of the kept u gives accelerations that reach at most
    the bound within the horizon, and u is within the effort limits; the kept u is the nearest
    such command (no joint changed more than needed: a command already safe is not moved)."""
    robot, limits = panda
    guard = ArmGuard(robot, limits, 0.0, H)
    rng = np.random.default_rng(3)
    data = robot.model.createData()
    for _ in range(20):
        q, v = _state(robot, limits, rng)
        push = 0.8 * limits.effort * np.sign(v)  # every joint pushed on past its bound
        x = pin.difference(robot.model, robot.neutral(), q)
        kept, changed = guard(q, v, push, x)
        assert changed.startswith("arm velocity ")
        qdd = pin.aba(robot.model, data, q, v, kept)
        reach = v + H * qdd
        assert np.all(np.abs(reach) <= limits.velocity * (1 + 1e-6))
        assert np.all(np.abs(kept) <= limits.effort * (1 + 1e-9))
        braking = 0.8 * limits.effort * -np.sign(v)
        safe, why = guard(q, v, braking, x)
        qdd_b = pin.aba(robot.model, data, q, v, braking)
        if np.all(np.abs(v + H * qdd_b) <= limits.velocity):
            assert why == "" and np.array_equal(safe, braking)


def test_an_effort_past_the_limit_is_brought_within_it(panda):
    robot, limits = panda
    guard = ArmGuard(robot, limits, 0.0, H)
    q = robot.normalize(robot.neutral())
    u = 2.0 * limits.effort
    kept, changed = guard(q, np.zeros(robot.nv), u, pin.difference(robot.model, q, q))
    assert changed.startswith("arm ")
    assert np.all(np.abs(kept) <= limits.effort * (1 + 1e-9))


@pytest.mark.slow
@pytest.mark.parametrize("redundancy", [True, False])
def test_panda_at_twenty_times_its_pace_keeps_its_limits_and_its_path(redundancy):
    """panda-helix at 1 m/s (20x; a trapezoid, 2 m/s²): near the helix's top joint 1 would need
    113 rad/s² and its velocity limit binds. The recorded |q̇| and |u| stay within the URDF's
    limits, q̈_ref carries α's change, and the references keep q̇_ref + H q̈_ref within the
    velocity limits: through α (the look-ahead row, without the QP: 0.25 mm) or through the
    joint velocities (the QP's bounds, H the guard's horizon: 0.25 mm). Before, α was cut
    1 -> 0.74 within 150 ms and the guard bent the path by 45 mm; with the QP holding a joint
    only at its bound, joint 1 still rushed to it at 60 rad/s², the guard held the arm back
    0.33 rad/s behind q̇_ref, and the path was 2.0 mm off."""
    path = 1e-3
    scenario = Scenario.load("panda-helix").replace(
        initial={"place": True, "start": 0.0},
        pace={"type": "trapezoid", "v_max": 1.0, "a_max": 2.0, "length": 4.0},
        limits={"redundancy": redundancy},
        simulation={"duration": 4.8, "output_rate": 1000.0},
    )
    run = scenario.run()
    robot = scenario.build().robot
    assert run.status == "completed"
    assert np.max(np.abs(run["qdot"]) / robot.velocity_limits) <= 1.0 + 1e-3
    assert np.max(np.abs(run["u"]) / robot.effort_limits) <= 1.0 + 1e-3
    assert np.max(np.linalg.norm(run["d"], axis=1)) < path
    assert run["scale"].min() < 0.9  # the pace asked for more: a limit bound


@pytest.mark.slow
def test_the_qps_references_speed_up_no_faster_than_the_guard_lets_the_arm_follow():
    """Stepped by hand at 1 kHz through panda's 20x helix until joint 2 has twice come to its
    velocity limit: every command's q̇_ref, where it speeds a joint up toward a limit, keeps
    q̇ + H (q̇ − q̇_prev)/h <= v (H the guard's horizon, v the limit less the margin); a joint
    held on that approach has the bound's rate as q̈_ref. (The record's q̇_ref is the true
    state's continuous evaluation, not the command: hence a loop of its own.)"""
    from pathctl.sim import PinocchioPlant

    scenario = Scenario.load("panda-helix").replace(
        initial={"place": True, "start": 0.0},
        pace={"type": "trapezoid", "v_max": 1.0, "a_max": 2.0, "length": 4.0},
    )
    follower = scenario.follower().reset()
    robot = follower.robot
    plant = PinocchioPlant(robot)
    plant.reset(*follower.reset_state)
    v_max, H, h = 0.98 * robot.velocity_limits, 0.01, 1e-3
    prev, held, last_scale = None, 0, 1.0
    for k in range(1400):
        _, q, v = plant.state()
        cmd = follower.step(k * h, q, v)
        if prev is not None:
            now, side = cmd.qdot_ref, np.sign(prev)
            speeding = (np.abs(now) > np.abs(prev)) & (now * prev > 0)
            ahead = (now + H * (now - prev) / h) * side
            assert np.all(np.where(speeding, ahead, 0.0) <= v_max * (1 + 1e-7)), k
            at = speeding & (ahead > v_max * (1 - 1e-9))
            held += int(at.sum())
            if at.any() and cmd.scale == last_scale:  # (α's change adds its own term)
                rate = side * (v_max - np.abs(now)) / (h + H)
                np.testing.assert_allclose(cmd.qddot_ref[at], rate[at], rtol=1e-6)
        prev, last_scale = cmd.qdot_ref, cmd.scale
        plant.apply(np.clip(cmd.u, -robot.effort_limits, robot.effort_limits))
        plant.advance(h)
    assert held > 10  # the bound was met, not only respected from afar


@pytest.mark.slow
@pytest.mark.parametrize("redundancy", [True, False])
def test_a_scara_limited_to_one_radian_per_second_keeps_its_limits_and_its_path(
    redundancy, tmp_path
):
    """A SCARA written by hand (tests/data/scara.urdf: four joints, the revolute ones limited to
    1 rad/s) on a 12-cm circle at a pace that asks 0.8 m/s: the pace yields (to 0.35 of it), the
    recorded |q̇| stays within the limits (0.987 of them with the QP, 0.980 without) and the tool
    within 0.11 mm of its circle (0.01 mm without the QP). The issue's figure: 1.10x."""
    from tests.conftest import DATA

    urdf = DATA / "scara.urdf"
    robot = Robot.from_urdf(urdf, "tool")
    q0 = np.array([0.3, 1.2, -0.1, 0.4])
    centre = robot.position(q0) + np.array([-0.12, 0.0, 0.0])
    (tmp_path / "scara.toml").write_text(
        f'[robot]\nname = "{urdf}"\nframe = "tool"\n[initial]\nq = {q0.tolist()}\n'
        f'[path]\ntype = "circle"\nradius = 0.12\ncenter = {centre.tolist()}\n'
        '[pace]\ntype = "trapezoid"\nv_max = 0.8\na_max = 2.0\nlength = 3.0\n'
        f"[limits]\nredundancy = {str(redundancy).lower()}\n"
        "[simulation]\nduration = 5.0\noutput_rate = 1000.0\n"
    )
    run = Scenario.load(tmp_path / "scara.toml").run()
    assert run.status == "completed", run.reason
    assert np.max(np.abs(run["qdot"]) / robot.velocity_limits) <= 1.0 + 1e-3
    assert np.max(np.abs(run["u"]) / robot.effort_limits) <= 1.0 + 1e-3
    assert np.max(np.linalg.norm(run["d"], axis=1)) < 1e-3
    assert run["scale"].min() < 0.5  # the pace asked for far more than the joints give
