"""A robot's card (``Robot.describe``, ``pathctl robot``) against the URDF read as plain XML, and the
default guidance frame on hand-written trees: a chain with fingers, two arms, mimic joints."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pathctl.exceptions import InvalidParameterError
from pathctl.robot import Robot
from tests.conftest import ARM4
from tests.helpers import assert_bad_input, run_cli


def _link(name: str, mass: float = 0.5) -> str:
    return (
        f'<link name="{name}"><inertial><mass value="{mass}"/>'
        '<inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def _joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" effort="5" velocity="2"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>{limit}{extra}</joint>'
    )


def _urdf(name: str, links: list[str], joints: list[str]) -> str:
    return f'<?xml version="1.0"?><robot name="{name}">{"".join(links + joints)}</robot>'


GRIPPER = _urdf(
    "gripper_arm",
    [_link(n) for n in ("base", "a", "b", "flange", "left_finger", "right_finger")],
    [
        _joint("j1", "base", "a"),
        _joint("j2", "a", "b"),
        _joint("tool_mount", "b", "flange", "fixed"),
        _joint("left_finger_joint", "flange", "left_finger", "prismatic"),
        _joint("right_finger_joint", "flange", "right_finger", "prismatic"),
    ],
)
TWO_ARMS = _urdf(
    "two_arms",
    [_link(n) for n in ("torso", "l1", "l_hand", "r1", "r_hand")],
    [
        _joint("l_j1", "torso", "l1"),
        _joint("l_j2", "l1", "l_hand"),
        _joint("r_j1", "torso", "r1"),
        _joint("r_j2", "r1", "r_hand"),
    ],
)


def test_the_card_matches_the_urdf_read_as_xml():
    robot = Robot.load("panda")
    card = robot.describe()
    root = ET.parse(robot.urdf).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert [j.name for j in card.joints] == robot.joint_names
    for j in card.joints:
        limit = joints[j.name].find("limit")
        assert j.type == joints[j.name].get("type")
        assert j.lower == pytest.approx(float(limit.get("lower")))
        assert j.upper == pytest.approx(float(limit.get("upper")))
        assert j.velocity == pytest.approx(float(limit.get("velocity")))
        assert j.effort == pytest.approx(float(limit.get("effort")))
    # the locked fingers' links are merged into the hand: the whole arm's mass is the URDF's sum
    urdf_mass = sum(float(m.get("value")) for m in root.iter("mass"))
    assert card.mass == pytest.approx(urdf_mass, rel=1e-9)
    assert set(card.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert card.suggested_frame == card.frame == "panda_hand_tcp"
    lo, hi = robot.position_bounds()
    assert card.start == pytest.approx(((lo + hi) / 2).tolist())
    assert card.start_manipulability == pytest.approx(robot.manipulability(card.start))
    json.dumps(card.as_dict())  # plain data


def test_a_continuous_joint_is_unbounded_and_a_prismatic_one_in_metres():
    card = Robot.load("kinova").describe()
    kinds = {j.type for j in card.joints}
    assert "continuous" in kinds
    for j in card.joints:
        if j.type == "continuous":
            assert j.lower == -math.inf and j.upper == math.inf
    rtr = Robot.load("rtr").describe()
    assert [j.type for j in rtr.joints] == ["revolute", "prismatic", "revolute"]
    assert [j.unit for j in rtr.joints] == ["rad", "m", "rad"]


def test_the_default_guidance_frame_is_the_chains_last_that_is_not_a_finger(tmp_path):
    urdf = tmp_path / "gripper_arm.urdf"
    urdf.write_text(GRIPPER)
    robot = Robot.load(urdf)
    assert robot.frame == "flange"  # not right_finger, the model's last frame
    assert robot.describe().suggested_frame == "flange"
    assert Robot.load(ARM4).frame == "tip"


def test_a_branching_model_names_its_candidates(tmp_path):
    urdf = tmp_path / "two_arms.urdf"
    urdf.write_text(TWO_ARMS)
    with pytest.raises(InvalidParameterError, match="branches into 2 chains") as err:
        Robot.load(urdf)
    assert "l_hand" in str(err.value) and "r_hand" in str(err.value)
    assert Robot.load(urdf, frame="r_hand").frame == "r_hand"
    done = run_cli("robot", str(urdf))
    assert done.returncode == 0, done.stderr
    assert "none implied, the model branches: choose one of l_hand, r_hand" in done.stdout
    card = json.loads(run_cli("robot", str(urdf), "--json").stdout)
    assert card["suggested_frame"] is None and card["candidates"] == ["l_hand", "r_hand"]


@pytest.mark.slow
def test_the_command_locks_mimic_joints_and_refuses_what_it_cannot_read(tmp_path):
    mimic = GRIPPER.replace(
        '<joint name="right_finger_joint" type="prismatic">',
        '<joint name="right_finger_joint" type="prismatic"><mimic joint="left_finger_joint"/>',
    )
    urdf = tmp_path / "mimic.urdf"
    urdf.write_text(mimic)
    done = run_cli("robot", str(urdf))
    assert done.returncode == 0, done.stderr
    assert "mimic joints locked for this card: right_finger_joint" in done.stdout
    assert "j1" in done.stdout and "left_finger_joint" in done.stdout
    assert_bad_input(run_cli("robot", "no-such-robot"), "unknown robot", "panda")
    assert_bad_input(run_cli("robot", "panda", "--frame", "nowhere"), "nowhere")


def test_a_run_without_a_start_begins_inside_the_joint_limits(tmp_path):
    """Panda's neutral q4 = 0 lies outside its limits: without [initial] q the run starts at the
    card's suggestion (the middle of each range) and runs; ur10's neutral is inside: kept."""
    panda = Robot.load("panda")
    q = panda.default_start()
    lo, hi = panda.position_bounds()
    assert not np.all((0.0 >= lo) & (0.0 <= hi))  # the neutral configuration is outside
    assert np.all((q >= lo) & (q <= hi))
    np.testing.assert_allclose(q, panda.describe().start, atol=1e-12)
    ur10 = Robot.load("ur10")
    np.testing.assert_array_equal(ur10.default_start(), ur10.neutral())
    file = tmp_path / "plain.toml"
    file.write_text(
        '[robot]\nname = "panda"\n[path]\ntype = "circle"\nradius = 0.05\n'
        "center = [0.4, 0.0, 0.5]\n[simulation]\nduration = 0.1\n"
    )
    from pathctl import Scenario

    run = Scenario.load(file).run()
    assert run.status == "completed"
    np.testing.assert_allclose(run["q"][0], q, atol=1e-12)


# -- the card's start: one a run can begin from ---------------------------------------------------


def _position_jacobian_by_differences(robot: Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """The guidance point's position Jacobian by central differences of its forward kinematics."""
    columns = []
    for j in range(robot.nv):
        step = np.zeros(robot.nv)
        step[j] = h
        ahead, behind = robot.integrate(q, step), robot.integrate(q, -step)
        columns.append((robot.position(ahead) - robot.position(behind)) / (2 * h))
    return np.column_stack(columns)


def _condition(robot: Robot, q: np.ndarray) -> float:
    sigma = np.linalg.svd(_position_jacobian_by_differences(robot, q), compute_uv=False)
    return float(sigma[-1] / sigma[0])


def _gravity_share(robot: Robot, q: np.ndarray) -> float:
    """max |g_i(q)| / effort_i, g by the recursive Newton-Euler algorithm at rest."""
    import pinocchio as pin

    data = robot.model.createData()
    g = pin.rnea(robot.model, data, q, np.zeros(robot.nv), np.zeros(robot.nv))
    return float(np.max(np.abs(g) / robot.effort_limits))


def test_a_singular_middle_is_not_suggested():
    # kinova's neutral and middle configurations are singular (σ_min 1e-13 m/rad)
    kinova = Robot.load("kinova")
    from pathctl.robot.describe import CONDITION_MIN, middle_start

    assert _condition(kinova, middle_start(kinova)) < 1e-6
    card = kinova.describe()
    q = np.array(card.start)
    assert card.start_check.ok and "draw" in card.start_check.source
    assert _condition(kinova, q) == pytest.approx(card.start_check.condition, rel=1e-5)
    assert card.start_check.condition >= CONDITION_MIN
    np.testing.assert_allclose(kinova.default_start(), q, atol=1e-12)


def test_a_start_the_effort_limits_cannot_hold_is_not_suggested():
    # bravo7's middle needs 125 % of joint 2's effort limit against gravity
    bravo = Robot.load("bravo7_no_ee")
    from pathctl.robot.describe import EFFORT_SHARE, check_start, middle_start

    middle = middle_start(bravo)
    assert _gravity_share(bravo, middle) > 1.0
    assert not check_start(bravo, middle).ok
    card = bravo.describe()
    q = np.array(card.start)
    assert card.start_check.ok
    assert _gravity_share(bravo, q) == pytest.approx(card.start_check.effort_share, rel=1e-9)
    assert _gravity_share(bravo, q) <= EFFORT_SHARE


def test_a_start_inside_a_security_distance_is_not_suggested():
    # xarm7's neutral has link2 and link4 17.8 mm apart, inside their 20-mm security distance
    xarm = Robot.load("xarm7")
    from pathctl.robot.describe import own_collisions

    collisions = own_collisions(xarm)
    distances = collisions.distances(xarm.neutral()) - collisions.margins
    assert distances.min() < 0.0
    card = xarm.describe()
    assert card.start_check.ok and card.start_check.source == "the middle of each range"
    d = collisions.distances(np.array(card.start)) - collisions.margins
    assert d.min() == pytest.approx(card.start_check.clearance, abs=1e-9) and d.min() >= 0.0
    assert "checked (the middle of each range)" in card.text()


def test_a_gripper_alone_is_its_own_chain_and_a_start_in_contact_says_why():
    """finger_edu's tip is its frame and it has a start; an arm inside an obstacle has none,
    and its card says why."""
    finger = Robot.load("finger_edu")
    assert finger.frame == "finger_tip_link"  # every joint is a finger's: its tip
    assert finger.describe().start_check.ok  # its base and middle link touch by design only
    from pathctl.robot.collision import Collisions
    from pathctl.robot.describe import describe
    from pathctl.robot.obstacles import Obstacle

    panda = Robot.load("panda")  # a ball round its shoulder: link1 is inside it in any posture
    ball = Obstacle(name="ball", shape="sphere", size=0.25, position=[0.0, 0.0, 0.33])
    card = describe(panda, Collisions(panda, [ball]))
    assert not card.start_check.ok
    assert (
        "no start found that runs" in card.text() and "inside its security distance" in card.text()
    )


def test_massless_fingers_are_named_not_a_linear_algebra_error():
    import pinocchio as pin

    from pathctl.control.gains import velocity_loop_rate

    bravo = Robot.load("bravo7_gripper", lock=[])  # its fingers free (locked by default)
    q = bravo.default_start()
    M = pin.crba(bravo.model, bravo.model.createData(), q)
    light = [bravo.joint_names[i] for i in range(bravo.nv) if M[i, i] == 0.0]
    assert light == ["bravo_finger1_joint", "bravo_finger2_joint"]
    with pytest.raises(
        InvalidParameterError, match="bravo_finger1_joint, bravo_finger2_joint move no mass"
    ):
        velocity_loop_rate(bravo, q, np.eye(bravo.nv))
