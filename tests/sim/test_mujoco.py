"""MuJoCo as a second engine: the same inertia and bias forces as Pinocchio's model, the same q(t)
under the same controller, and the URDF rules (joints by name, locked and continuous joints, point
masses raised to MuJoCo's minimum)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pathctl import MujocoPlant, NonIdeal, PinocchioPlant, Robot, RunConfig, simulate_sampled
from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from tests.conftest import ARM4

#: Agreement of M(q) and the bias forces C(q, v) v + D(q), relative to their largest entry: both
#: engines compute the same rigid bodies, so only rounding separates them (measured 3e-15 over 200
#: random states each of panda, ur3, ur5, ur10, kinova, z1 and finger_edu). A body MuJoCo raised to
#: ``min_inertia`` (the RTR's point masses) adds at most 3 ``min_inertia`` to any entry of M.
REL_DYNAMICS = 1e-13


def _random_states(robot: Robot, n: int, seed: int):
    """Configurations within the limits (|q| <= 3 rad) and normal velocities, from numpy's seeded
    generator (Pinocchio's ``randomConfiguration`` draws from a process-wide one)."""
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.lower_limits, -3.0)
    hi = np.minimum(robot.upper_limits, 3.0)
    for _ in range(n):
        if robot.nq == robot.nv:
            q = rng.uniform(lo, hi)
        else:  # continuous joints as (cos, sin)
            q = robot.integrate(robot.neutral(), rng.uniform(-3.0, 3.0, robot.nv))
        yield q, rng.normal(size=robot.nv)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rtr", "panda", "ur5", "kinova", "z1", "finger_edu"])
def test_inertia_and_bias_forces_match_pinocchio(name):
    robot = Robot.load(name)  # z1 and finger_edu: example-robot-data arms no scenario names
    plant = MujocoPlant(robot, joint_damping=0.0, frictionloss=0.0)
    raised = 3 * plant.report["min_inertia"] * len(plant.report["inertia_raised"])
    for q, v in _random_states(robot, 50, seed=len(name)):
        M = robot.mass_matrix(q)
        assert np.abs(plant.mass_matrix(q) - M).max() <= REL_DYNAMICS * np.abs(M).max() + raised
        bias = pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))
        assert np.abs(plant.bias(q, v) - bias).max() <= REL_DYNAMICS * np.abs(bias).max()


@pytest.mark.parametrize("name", ["panda", "finger_edu"])
def test_fixed_links_are_merged_as_in_pinocchio(name):
    """Each moving body MuJoCo compiles weighs what Pinocchio's joint body does, with the same
    principal inertias: panda's massless link8 and hand_tcp, finger_edu's rod-like lower link (a zero
    principal inertia) would otherwise each be raised to min_mass / min_inertia before MuJoCo fuses
    them (link7 was 2e-6 kg too heavy, finger_edu's lower link 1e-9 kg·m² too stiff)."""
    robot = Robot.load(name)
    plant = MujocoPlant(robot)
    assert plant.model.nbody == robot.model.njoints  # world (fixed links fused in) + moving bodies
    for j, joint in enumerate(robot.joint_names, start=1):
        body = plant.model.jnt_bodyid[plant.model.joint(joint).id]
        pin_body = robot.model.inertias[j]
        assert plant.model.body_mass[body] == pytest.approx(pin_body.mass, rel=1e-14)
        np.testing.assert_allclose(
            np.sort(plant.model.body_inertia[body]),
            np.linalg.eigvalsh(pin_body.inertia),
            rtol=1e-10,
            atol=1e-15,
        )
    assert plant.report["inertia_raised"] == {}


def test_massless_frame_between_moving_joints(tmp_path):
    """A hand-written arm whose elbow hangs from a massless, tilted flange link: removing the frame
    re-attaches the elbow to the upper arm with the two origins composed (rotation included)."""
    text = ARM4.read_text().replace(
        '<parent link="upper_arm"/><child link="forearm"/><origin xyz="0 0 0.4"/>',
        '<parent link="flange"/><child link="forearm"/><origin xyz="0.01 0 0.2" rpy="0 0.2 0.1"/>',
    )
    flange = (
        '  <link name="flange"/>\n'
        '  <joint name="flange_joint" type="fixed"><parent link="upper_arm"/>'
        '<child link="flange"/><origin xyz="0 0.02 0.2" rpy="0.3 -0.4 0.5"/></joint>\n'
    )
    (tmp_path / "arm4f.urdf").write_text(text.replace("</robot>", flange + "</robot>"))
    robot = Robot.from_urdf(tmp_path / "arm4f.urdf", "tip")
    plant = MujocoPlant(robot, joint_damping=0.0, frictionloss=0.0)
    assert "flange" not in [plant.model.body(b).name for b in range(plant.model.nbody)]
    for q, v in _random_states(robot, 20, seed=4):
        M = robot.mass_matrix(q)
        assert np.abs(plant.mass_matrix(q) - M).max() <= REL_DYNAMICS * np.abs(M).max()
        bias = pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))
        assert np.abs(plant.bias(q, v) - bias).max() <= REL_DYNAMICS * np.abs(bias).max()


@pytest.mark.slow
@pytest.mark.parametrize(("name", "tol"), [("default", 1e-10), ("panda-helix", 1e-12)])
def test_same_controller_same_motion_on_both_engines(name, tol):
    """2 s at 1 kHz, MuJoCo RK4 at 0.1 ms against Pinocchio's plant with 10 RK4 substeps (the same
    steps), both applying the URDF's joint damping (panda's 0.003 N·m·s/rad): max |q_mujoco −
    q_pinocchio| measured 3.5e-12 (RTR, whose point masses MuJoCo gives 1e-9 kg·m²), 1.6e-14 rad
    (panda)."""
    built = Scenario.load(name).build()
    runs = [
        simulate_sampled(built.follower, NonIdeal(rate=1000.0), plant, RunConfig(duration=2.0))
        for plant in (
            PinocchioPlant(built.robot, substeps=10, friction=True),
            MujocoPlant(built.robot, timestep=1e-4, frictionloss=0.0),
        )
    ]
    assert all(r.status == "completed" for r in runs)
    assert np.abs(runs[0]["q"] - runs[1]["q"]).max() < tol
    assert np.abs(runs[0]["q"][-1] - runs[0]["q"][0]).max() > 100 * tol  # the arm did move


def test_joints_are_matched_by_name_not_order(tmp_path):
    text = ARM4.read_text()
    joints = text[text.index("  <joint") : text.index("</robot>")]
    blocks = ["  <joint" + b for b in joints.split("  <joint")[1:]]
    shuffled = text.replace(joints, "".join(reversed(blocks)))
    (tmp_path / "arm4r.urdf").write_text(shuffled)
    robot = Robot.from_urdf(tmp_path / "arm4r.urdf", "tip")
    plant = MujocoPlant(robot)
    q = np.array([0.3, 0.5, -0.7, 1.1])
    M = robot.mass_matrix(q)
    assert np.abs(plant.mass_matrix(q) - M).max() <= REL_DYNAMICS * np.abs(M).max()
    plant.reset(q, [0.1, 0.2, 0.3, 0.4])
    _, q_back, v_back = plant.state()
    assert np.allclose(q_back, q) and np.allclose(v_back, [0.1, 0.2, 0.3, 0.4])


@pytest.mark.slow
def test_locked_fingers_continuous_joints_and_point_masses():
    panda = Robot.from_example_robot_data("panda", q_lock=np.r_[np.zeros(7), 0.03, 0.03])
    plant = MujocoPlant(panda, joint_damping=0.0)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4])
    M = panda.mass_matrix(q)  # fingers open 3 cm: moved in both models
    assert np.abs(plant.mass_matrix(q) - M).max() <= REL_DYNAMICS * np.abs(M).max()
    assert MujocoPlant(panda).report["damping"] == [0.003] * 7  # the URDF's <dynamics>
    kinova = Robot.load("kinova")
    plant = MujocoPlant(kinova)
    q = kinova.integrate(kinova.neutral(), np.array([2.5, 3.0, 2.0, -2.8, 1.0, 3.1]))
    plant.reset(q, np.zeros(6))
    assert np.allclose(plant.state()[1], q, atol=1e-12)  # (cos, sin) <-> angle
    rtr = MujocoPlant(Robot.load("rtr"))
    assert {"link1", "link2"} <= set(rtr.report["inertia_raised"])  # point masses, reported
    assert rtr.report["min_inertia"] == 1e-9


def test_bad_plant_settings_are_refused():
    robot = Robot.load("rtr")
    with pytest.raises(InvalidParameterError, match="give one of 'RK4', 'implicitfast', 'Euler'"):
        MujocoPlant(robot, integrator="RK5")
    with pytest.raises(InvalidParameterError, match="one per joint: q1, q2, q3"):
        MujocoPlant(robot, joint_damping=[1.0, 2.0])
    plant = MujocoPlant(robot, timestep=1e-3)
    plant.reset(robot.neutral(), np.zeros(3))
    with pytest.raises(
        InvalidParameterError, match="timestep = 0.001 s does not divide the control"
    ):
        plant.advance(1.5e-3)
    # a scenario refuses it when it is built, before running (exit 2), naming the engine's key
    with pytest.raises(
        InvalidParameterError, match=r"\[plant\] timestep = 0.0003 s does not divide"
    ):
        Scenario.load("default", ['plant.engine="mujoco"', "plant.timestep=3e-4"]).build()
    with pytest.raises(InvalidParameterError, match=r"timestep is a setting of engine = 'mujoco'"):
        Scenario.load("default", ["plant.timestep=1e-4"])


@pytest.mark.slow
def test_scenarios_converge_on_mujoco_and_play_back(tmp_path):
    from pathctl.app.scene import write_html

    rtr = Scenario.load("default", ['plant.engine="mujoco"']).run()
    assert rtr.status == "completed" and np.linalg.norm(rtr["e_xi"][-1]) < 1e-6
    assert rtr.meta["plant"]["engine"] == "mujoco"
    pose_mj = Scenario.load("panda-helix-pose", ['plant.engine="mujoco"']).run()
    pose_pin = Scenario.load(  # the URDF's damping on both plants (MuJoCo applies it by default)
        "panda-helix-pose", ["nonideal.enabled=true", "plant.friction=true"]
    ).run()
    e_mj, e_pin = (np.linalg.norm(r["e_xi"][-1]) for r in (pose_mj, pose_pin))
    assert e_mj == pytest.approx(e_pin, rel=0.05)  # the same controller, the same plant physics
    assert np.linalg.norm(pose_mj["e_xi"][0]) > 20 * e_mj
    assert write_html(rtr, tmp_path / "mj.html").stat().st_size > 10_000


def test_compare_plants_table():
    from pathctl.app.compare import plant_markdown, plant_table

    rows = plant_table(duration=0.5, names=["default", "rtr-line-bishop"])
    assert [(r["scenario"], r["engine"]) for r in rows] == [
        ("default", "pinocchio"),
        ("default", "mujoco"),
        ("rtr-line-bishop", "pinocchio"),
        ("rtr-line-bishop", "mujoco"),
    ]
    assert all(r["status"] == "completed" for r in rows)
    assert rows[1]["method"].startswith("sampled 1000 Hz, ZOH, MuJoCo")
    text = plant_markdown(rows)
    assert text.count("\n") == 5 and "| default | mujoco | completed |" in text


ROBOTS = __import__("pathlib").Path(__file__).resolve().parents[2] / "robots"


@pytest.mark.parametrize("urdf", sorted(ROBOTS.glob("*/*.urdf")), ids=lambda p: p.stem)
def test_a_shipped_urdf_is_the_same_arm_in_mujoco_loaded_directly(urdf):
    """MuJoCo reading the file itself (no pathctl in between) gets Pinocchio's masses: every link
    that carries geometry has its inertial (MuJoCo derives one from the geometry otherwise: the
    RTR's tip sphere, on a link of its own, weighed 0.52 kg that way; it is link 3's now), and the
    file's <mujoco> block bounds the point masses' rotational inertia, which MuJoCo refuses at
    zero."""
    import mujoco

    mj = mujoco.MjModel.from_xml_path(str(urdf))
    model = pin.buildModelFromUrdf(str(urdf))
    moving = sorted(float(m) for m in mj.body_mass[1:])
    expected = sorted(float(model.inertias[j].mass) for j in range(1, model.njoints))
    np.testing.assert_allclose(moving, expected, rtol=0, atol=1e-9)
    assert mj.nv == model.nv


def test_a_users_own_mujoco_loop_on_the_shipped_urdf_follows_the_path():
    """A user loads the shipped URDF into MuJoCo directly and closes a 1-kHz torque loop around
    pathctl's follower on the default scenario's helix: it follows as the same loop on Pinocchio's
    ABA does (before, the tip's collision sphere gave MuJoCo a 0.52-kg tip, and MuJoCo refused the
    point masses' zero inertia)."""
    import mujoco

    scenario = Scenario.load("default")
    mj = mujoco.MjModel.from_xml_path(str(ROBOTS / "rtr" / "rtr.urdf"))
    mj.opt.timestep = 1e-3
    mj.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(mj)
    errors = {}
    for engine in ("mujoco", "pinocchio"):
        follower = scenario.follower()
        q, v = follower.reset_state
        robot = follower.robot
        data.qpos[:], data.qvel[:] = q, v
        for k in range(6000):
            cmd = follower.step(k * 1e-3, q, v)
            if engine == "mujoco":
                data.qfrc_applied[:] = cmd.u
                mujoco.mj_step(mj, data)
                q, v = data.qpos.copy(), data.qvel.copy()
            else:  # RK4 would match better; semi-implicit Euler is what a user writes
                v = v + 1e-3 * pin.aba(robot.model, robot.data, q, v, cmd.u)
                q = pin.integrate(robot.model, q, 1e-3 * v)
        errors[engine] = np.linalg.norm(cmd.e_xi)
    start = scenario.follower()
    e0 = np.linalg.norm(start.rates(0.0, *start.reset_state, start.s0).e_xi)
    assert errors["mujoco"] < 0.2 * e0, (errors, e0)  # converging
    assert errors["mujoco"] == pytest.approx(errors["pinocchio"], rel=0.05, abs=1e-5), errors
