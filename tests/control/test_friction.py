"""Joint damping and friction from the URDF: applied by the Pinocchio plant, fed forward along the
reference by the dynamic laws when asked, and the MuJoCo plant (which applies the URDF's damping
itself) followed as closely as the undamped arm."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl import Scenario
from pathctl.robot import Robot
from pathctl.robot.friction import SMOOTHING, JointFriction
from pathctl.sim.summary_text import summary_text
from tests.conftest import ARM4
from tests.helpers import write_scenario

CIRCLE = {"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15}
START = {"q": [0.0, 0.5, 1.0, 0.5]}


def _arm(tmp_path, damping: float, friction: float) -> str:
    text = ARM4.read_text()
    if damping or friction:
        tag = f'<dynamics damping="{damping}" friction="{friction}"/>'
        text = text.replace("</joint>", f"  {tag}\n  </joint>")
    path = tmp_path / f"arm_{damping}_{friction}.urdf"
    path.write_text(text)
    return str(path)


def _run(tmp_path, urdf: str, *extra: str, **sections):
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": urdf, "frame": "tip"},
        path=CIRCLE,
        initial=START,
        simulation={"duration": 10.0},
        **sections,
    )
    return Scenario.load(tmp_path / "s.toml", list(extra)).run()


def test_the_friction_torque_is_the_urdfs(tmp_path):
    robot = Robot.from_urdf(_arm(tmp_path, 0.7, 0.3), "tip")
    f = JointFriction(robot.model)
    v = np.array([0.2, -0.01, 0.0, 3.0])
    expected = 0.7 * v + 0.3 * np.tanh(v / SMOOTHING)  # written out by hand
    np.testing.assert_allclose(f.torque(v), expected, rtol=0, atol=1e-15)
    assert f.active and not JointFriction(Robot.from_urdf(ARM4, "tip").model).active


@pytest.mark.slow
def test_friction_feedforward_tracks_as_a_frictionless_arm_and_is_off_by_default(tmp_path):
    clean = _run(tmp_path, str(ARM4))
    rough = _arm(tmp_path, 0.7, 0.3)
    ignored = _run(tmp_path, rough, "plant.friction=true")  # the law adds none by default
    compensated = _run(tmp_path, rough, "control.friction=true", "plant.friction=true")
    e = {
        k: np.linalg.norm(r["e_xi"][-1])
        for k, r in (("clean", clean), ("ignored", ignored), ("compensated", compensated))
    }
    # along the reference the feedforward cancels the plant's friction where the arm tracks it
    assert e["compensated"] < 2 * e["clean"] + 1e-6, e
    assert e["ignored"] > 10 * max(e["compensated"], 1e-9), e
    # a plant without the friction the law feeds forward (the default plant, [plant] friction
    # off): a bounded bias, not a divergence, and the summary says so
    over = _run(tmp_path, rough, "control.friction=true")
    assert over.status == "completed", over.reason
    assert 1e-3 < np.linalg.norm(over["e_xi"][-1]) < 0.3
    assert "lacks what the controller compensates (a bias): joint damping [0.7" in summary_text(
        over
    )
    # the idealized run's plant is the laws' own model: the friction in it as the law has it
    ideal = _run(tmp_path, rough, "control.friction=true", "simulation.loop=continuous")
    assert np.linalg.norm(ideal["e_xi"][-1]) < 2 * e["clean"] + 1e-6
    assert "plant " not in summary_text(ideal)


def test_the_feedforward_is_the_friction_at_the_reference_velocity(tmp_path):
    """u(friction) − u(no friction) = D q̇_ref + F tanh(q̇_ref/ε), whatever the measured q̇: never
    −D q̇ of a plant that has less friction than the URDF claims."""
    from pathctl.control import ComputedTorque, ComputedTorqueConfig

    robot = Robot.from_urdf(_arm(tmp_path, 0.7, 0.3), "tip")
    on = ComputedTorque(robot, ComputedTorqueConfig(friction=True))
    off = ComputedTorque(robot, ComputedTorqueConfig())
    assert off.friction is None  # off by default
    rng = np.random.default_rng(2)
    q, v, qd, qdd = (rng.normal(size=robot.nv) for _ in range(4))
    du = on(q, v, qd, qdd, np.empty(0))[0] - off(q, v, qd, qdd, np.empty(0))[0]
    np.testing.assert_allclose(du, 0.7 * qd + 0.3 * np.tanh(qd / SMOOTHING), atol=1e-12)
    du_fast = on(q, 10 * v, qd, qdd, np.empty(0))[0] - off(q, 10 * v, qd, qdd, np.empty(0))[0]
    np.testing.assert_allclose(du_fast, du, atol=1e-12)  # the measured velocity plays no part


#: example-robot-data's fixed-base arms whose URDF declares joint damping (found by loading every
#: arm; talos_arm also does, but its unlocked gripper joint is a separate matter).
DAMPED_ARMS = ["panda", "xarm7", "z1"]


@pytest.mark.parametrize("name", DAMPED_ARMS)
def test_a_users_frictionless_loop_follows_on_every_damped_arm(name):
    """A user's own 1-kHz torque loop on Pinocchio's ABA, no friction in the plant (as most
    simulators, and many arms after their own compensation), every setting at its default: a
    4-cm circle 1 cm from the tool at the card's start. With the measured-velocity compensation
    xarm7 diverged in 9 ms (s at 3.4 km)."""
    import pinocchio as pin

    from pathctl import PathFollower
    from pathctl.paths import Circle

    robot = Robot.load(name)
    assert np.any(robot.model.damping > 0)
    q = np.array(robot.describe().start)
    path = Circle(robot.position(q) + [0.05, 0.0, 0.0], 0.04)
    follower = PathFollower(robot, path, q0=q).reset(q)
    v, dt = np.zeros(robot.nv), 1e-3
    for k in range(3000):
        cmd = follower.step(k * dt, q, v)
        v = v + dt * pin.aba(robot.model, robot.data, q, v, cmd.u)
        q = pin.integrate(robot.model, q, dt * v)
    assert cmd.s > 0.5  # it went round at the pace, not off
    # the 1-cm start error decays at K_k = 0.5 1/s (the theory's rate, eq. 43) at least: under
    # 1e-2 exp(-1.5) = 2.2e-3 m at 3 s (the velocity loop's lag at the start included)
    assert np.abs(cmd.e_xi[1:]).max() < 0.01 * np.exp(-0.5 * 3.0), cmd.e_xi


@pytest.mark.slow
def test_mujoco_with_the_urdfs_damping_is_followed_as_closely_as_without(tmp_path):
    damped = _arm(tmp_path, 0.7, 0.0)
    plant = {"engine": "mujoco"}
    clean = _run(tmp_path, str(ARM4), plant=plant)
    comp = _run(tmp_path, damped, "control.friction=true", plant=plant)
    raw = _run(tmp_path, damped, plant=plant)
    assert comp.meta["plant"]["damping"][0] == pytest.approx(0.7)  # MuJoCo applied it
    e = {
        k: np.linalg.norm(r["e_xi"][-1])
        for k, r in (("clean", clean), ("comp", comp), ("raw", raw))
    }
    assert e["comp"] < 2 * e["clean"] + 1e-6, e
    assert e["raw"] > 10 * e["comp"], e


def test_a_plant_that_models_more_than_the_controller_is_named(tmp_path):
    damped = _arm(tmp_path, 0.7, 0.0)
    plant = {"engine": "mujoco"}
    raw = _run(tmp_path, damped, "simulation.duration=0.5", plant=plant)
    assert "models what the controller does not: joint damping [0.7" in summary_text(raw)
    comp = _run(tmp_path, damped, "control.friction=true", "simulation.duration=0.5", plant=plant)
    assert "models what the controller does not" not in summary_text(comp)
