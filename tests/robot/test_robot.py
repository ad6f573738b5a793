"""Robot layer: the RTR arm against its closed form, and any arm against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.exceptions import InvalidParameterError, RobotModelError, UnknownNameError
from pathctl.robot import Robot, shipped_urdf
from pathctl.robot.parameters import UnknownParameters

L2, L3, M2, M3, G = 1.5, 1.0, 20.0, 20.0, 9.81
RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def rtr() -> Robot:
    return Robot.from_urdf(shipped_urdf("rtr"))


@pytest.fixture(scope="module", params=["rtr", "panda", "ur5", "kinova"])
def arm(request) -> Robot:
    return Robot.load(request.param)


def rtr_closed_form(q, v):
    """k, J, M, C (Christoffel symbols of M), D of the RTR arm in the paper's notation."""
    q1, _, q3 = q
    c1, s1, c3, s3 = np.cos(q1), np.sin(q1), np.cos(q3), np.sin(q3)
    R = L2 + L3 * c3
    k = np.array([R * c1, R * s1, q[1] + L3 * s3])
    J = np.array([[-R * s1, 0.0, -L3 * s3 * c1], [R * c1, 0.0, -L3 * s3 * s1], [0.0, 1.0, L3 * c3]])
    M = np.array(
        [[M2 * L2**2 + M3 * R**2, 0, 0], [0, M2 + M3, M3 * L3 * c3], [0, M3 * L3 * c3, M3 * L3**2]]
    )
    # dM/dq3 is the only non-zero derivative: d M11 = -2 m3 R l3 s3, d M23 = -m3 l3 s3.
    dM = np.zeros((3, 3, 3))
    dM[2] = [[-2 * M3 * R * L3 * s3, 0, 0], [0, 0, -M3 * L3 * s3], [0, -M3 * L3 * s3, 0]]
    C = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = sum(
                0.5 * (dM[kk][i, j] + dM[j][i, kk] - dM[i][j, kk]) * v[kk] for kk in range(3)
            )
    D = np.array([0.0, (M2 + M3) * G, M3 * G * L3 * c3])
    return k, J, M, C, D


def random_state(robot: Robot):
    q = robot.integrate(robot.neutral(), RNG.uniform(-1.0, 1.0, robot.nv))
    return q, RNG.normal(size=robot.nv), RNG.normal(size=robot.nv), RNG.normal(size=robot.nv)


def test_rtr_against_closed_form(rtr):
    for _ in range(20):
        q = RNG.uniform([-3, -1.5, -3], [3, 1.5, 3])
        v = RNG.normal(size=3)
        k, J, M, C, D = rtr_closed_form(q, v)
        np.testing.assert_allclose(rtr.position(q), k, atol=1e-13)
        np.testing.assert_allclose(rtr.jacobian(q), J, atol=1e-13)
        np.testing.assert_allclose(rtr.mass_matrix(q), M, atol=1e-11)
        np.testing.assert_allclose(rtr.coriolis_matrix(q, v), C, atol=1e-11)
        np.testing.assert_allclose(rtr.gravity(q), D, atol=1e-11)


def test_rtr_description(rtr):
    assert rtr.frame == "tip" and rtr.nq == rtr.nv == 3
    assert rtr.joint_names == ["q1", "q2", "q3"]
    assert np.all(rtr.effort_limits > 0) and np.all(rtr.velocity_limits > 0)
    assert rtr.lower_limits[1] == -2.0 and rtr.upper_limits[1] == 2.0
    pi = dict(zip(rtr.parameter_names, rtr.parameters, strict=True))
    assert pi["q3.m"] == M3 and pi["q3.mcx"] == pytest.approx(M3 * L3)  # a1 = m3 l3
    assert pi["q2.mcx"] == pytest.approx(M2 * L2)


def test_jacobian_by_finite_differences(arm):
    q, v, _, _ = random_state(arm)
    h = 1e-6
    fd = np.column_stack(
        [
            (arm.position(arm.integrate(q, e, h)) - arm.position(arm.integrate(q, e, -h))) / (2 * h)
            for e in np.eye(arm.nv)
        ]
    )
    np.testing.assert_allclose(arm.jacobian(q), fd, atol=1e-8)


def test_jdot_qdot_by_finite_differences(arm):
    q, v, _, _ = random_state(arm)
    h = 1e-6
    fd = (
        (arm.jacobian(arm.integrate(q, v, h)) - arm.jacobian(arm.integrate(q, v, -h))) @ v / (2 * h)
    )
    np.testing.assert_allclose(arm.jacobian_dot_times_v(q, v), fd, atol=1e-7)


def test_kinematics_in_one_pass(arm):
    q, v, _, _ = random_state(arm)
    p, J, Jdot = arm.kinematics(q, v)
    np.testing.assert_allclose(p, arm.position(q), atol=1e-14)
    np.testing.assert_allclose(J, arm.jacobian(q), atol=1e-14)
    h = 1e-6
    fd = (arm.jacobian(arm.integrate(q, v, h)) - arm.jacobian(arm.integrate(q, v, -h))) / (2 * h)
    np.testing.assert_allclose(Jdot, fd, atol=1e-7)
    np.testing.assert_allclose(Jdot @ v, arm.jacobian_dot_times_v(q, v), atol=1e-12)


def test_mdot_equals_c_plus_ct(arm):
    """Ṁ = C + Cᵀ (eq. 49), hence Ṁ - 2C is skew-symmetric, with Ṁ by finite differences."""
    q, v, _, _ = random_state(arm)
    h = 1e-6
    Mdot = (arm.mass_matrix(arm.integrate(q, v, h)) - arm.mass_matrix(arm.integrate(q, v, -h))) / (
        2 * h
    )
    C = arm.coriolis_matrix(q, v)
    scale = 1.0 + np.abs(Mdot).max()
    assert np.abs(Mdot - C - C.T).max() < 1e-6 * scale
    N = Mdot - 2 * C
    assert np.abs(N + N.T).max() < 1e-6 * scale
    # M is symmetric positive definite.
    M = arm.mass_matrix(q)
    assert np.allclose(M, M.T) and np.linalg.eigvalsh(M).min() > 0


def test_slotine_li_regressor(arm):
    for _ in range(5):
        q, v, v_r, a_r = random_state(arm)
        Y = arm.regressor(q, v, v_r, a_r)
        expected = arm.mass_matrix(q) @ a_r + arm.coriolis_matrix(q, v) @ v_r + arm.gravity(q)
        np.testing.assert_allclose(
            Y @ arm.parameters, expected, atol=1e-9 * (1 + abs(expected).max())
        )
    # With v_r = v it is the plain inverse dynamics (RNEA, an independent algorithm).
    np.testing.assert_allclose(
        arm.regressor(q, v, v, a_r) @ arm.parameters, arm.inverse_dynamics(q, v, a_r), atol=1e-9
    )


def test_forward_and_inverse_dynamics_agree(arm):
    q, v, a, _ = random_state(arm)
    u = arm.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(arm.forward_dynamics(q, v, u), a, atol=1e-9)
    np.testing.assert_allclose(
        u, arm.mass_matrix(q) @ a + arm.coriolis_matrix(q, v) @ v + arm.gravity(q), atol=1e-9
    )


def test_unknown_parameters_rtr(rtr):
    unknown = UnknownParameters.select(rtr, ["q3.mcx"])
    assert unknown.a_true == pytest.approx([M3 * L3])
    q, v, v_r, a_r = random_state(rtr)
    known, Ya = unknown.split(q, v, v_r, a_r)
    total = rtr.mass_matrix(q) @ a_r + rtr.coriolis_matrix(q, v) @ v_r + rtr.gravity(q)
    np.testing.assert_allclose(known + Ya @ unknown.a_true, total, atol=1e-10)
    # The regressor column of a1 = m3 l3 against the closed form: d/d(m3 l3) of M a_r + C v_r + D.
    q1, _, q3 = q
    c3, s3 = np.cos(q3), np.sin(q3)
    dM = np.array([[2 * L2 * c3, 0, 0], [0, 0, c3], [0, c3, 0]])  # terms linear in m3 l3 (l3 known)
    dC = np.array(
        [[-L2 * s3 * v[2], 0, -L2 * s3 * v[0]], [0, 0, -s3 * v[2]], [L2 * s3 * v[0], 0, 0]]
    )
    dD = np.array([0, 0, G * c3])
    np.testing.assert_allclose(Ya[:, 0], dM @ a_r + dC @ v_r + dD, atol=1e-10)


def test_custom_linear_map(rtr):
    """The user's own unknown: the mass m3 of link 3 (its point mass fixes mcx = m3 l3, I = m3 l3²)."""
    pi = rtr.parameters
    A = np.zeros((pi.size, 1))
    names = rtr.parameter_names
    for entry, coeff in [("m", 1.0), ("mcx", L3), ("Iyy", L3**2), ("Izz", L3**2)]:
        A[names.index(f"q3.{entry}"), 0] = coeff
    unknown = UnknownParameters.linear(rtr, A, pi - A[:, 0] * M3, [M3], names=["m3"])
    q, v, v_r, a_r = random_state(rtr)
    known, Ya = unknown.split(q, v, v_r, a_r)
    total = rtr.regressor(q, v, v_r, a_r) @ pi
    np.testing.assert_allclose(known + Ya @ [M3], total, atol=1e-10)
    with pytest.raises(InvalidParameterError, match="differs"):
        UnknownParameters.linear(rtr, A, pi, [M3])
    with pytest.raises(UnknownNameError, match="q3.mcx"):
        UnknownParameters.select(rtr, ["q3.mass"])


@pytest.mark.slow
def test_panda_fingers_locked_by_default():
    panda = Robot.load("panda")
    assert panda.nv == 7 and panda.frame == "panda_hand_tcp"
    full = Robot.from_example_robot_data("panda", lock=())
    assert full.nv == 9


def test_a_grippers_joints_are_locked_by_default_and_a_key_unlocks_them(tmp_path):
    """z1's jointGripper and talos_arm's gripper_left_joint were free joints of the arm: the
    follower moved the jaw (z1's frame sits on it) and the runs ended 0.13-0.16 m off their
    circles. A hand-written arm with a finger is treated the same; a robot that is all fingers is
    left whole."""
    z1, talos = Robot.load("z1"), Robot.load("talos_arm")
    assert z1.nv == 6 and z1.locked_joints[0] == ["jointGripper"]
    assert talos.nv == 6 and talos.locked_joints[0] == ["gripper_left_joint"]
    assert Robot.load("z1", lock=[]).nv == 7
    assert Robot.load("finger_edu").nv == 3  # its three joints are the robot
    arm = _chain(4).replace("</robot>", "") + (
        '<joint name="finger_joint" type="prismatic"><parent link="l3"/><child link="jaw"/>'
        '<axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>\n'
        '<link name="jaw"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>\n'
        "</robot>\n"
    )
    path = tmp_path / "gripper_arm.urdf"
    path.write_text(arm)
    assert Robot.from_urdf(path, "l3").nv == 4
    assert Robot.from_urdf(path, "l3", lock=[]).nv == 5


def test_kinova_has_continuous_joints():
    kinova = Robot.load("kinova")
    assert (kinova.nq, kinova.nv) == (9, 6)
    q = kinova.integrate(kinova.neutral(), np.full(6, 0.4))
    np.testing.assert_allclose(kinova.difference(kinova.neutral(), q), np.full(6, 0.4), atol=1e-12)


URDF_HEAD = '<?xml version="1.0"?>\n<robot name="t">\n<link name="base"/>\n'


def _chain(n: int, kind: str = "revolute", extra: str = "") -> str:
    body = URDF_HEAD
    for i in range(n):
        parent = "base" if i == 0 else f"l{i - 1}"
        body += (
            f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>'
            f'<limit lower="-1" upper="1" effort="1" velocity="1"/>{extra if i == n - 1 else ""}'
            f"</joint>\n"
            f'<link name="l{i}"><inertial><mass value="1"/>'
            f'<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>\n'
        )
    return body + "</robot>\n"


def test_bad_robot_input(tmp_path, rtr):
    with pytest.raises(RobotModelError, match="no URDF file"):
        Robot.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='a'>")
    with pytest.raises(RobotModelError, match="well-formed"):
        Robot.from_urdf(bad)
    notrobot = tmp_path / "x.urdf"
    notrobot.write_text("<sdf/>")
    with pytest.raises(RobotModelError, match="root element"):
        Robot.from_urdf(notrobot)
    two = tmp_path / "two.urdf"
    two.write_text(_chain(2))
    with pytest.raises(RobotModelError, match="2 degrees of freedom"):
        Robot.from_urdf(two)
    mimic = tmp_path / "mimic.urdf"
    mimic.write_text(_chain(4, extra='<mimic joint="j0" multiplier="1"/>'))
    with pytest.raises(RobotModelError, match="mimic joints \\(j3\\)"):
        Robot.from_urdf(mimic)
    assert Robot.from_urdf(mimic, lock=["j3"]).nv == 3
    floating = tmp_path / "floating.urdf"
    floating.write_text(_chain(4).replace('name="j0" type="revolute"', 'name="j0" type="floating"'))
    with pytest.raises(RobotModelError, match="floating base"):
        Robot.from_urdf(floating)
    with pytest.raises(UnknownNameError, match="tip") as err:
        Robot.from_urdf(shipped_urdf("rtr"), "gripper")
    assert "link3" in str(err.value)
    with pytest.raises(UnknownNameError, match="panda"):
        Robot.load("pandaa")
    with pytest.raises(InvalidParameterError, match=r"shape \(3,\)"):
        rtr.position([0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="finite"):
        rtr.mass_matrix([0.0, np.nan, 0.0])


def test_shipped_urdf_found_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert Robot.load("rtr").frame == "tip"


def test_positions_vectorized(arm):
    qs = np.array([random_state(arm)[0] for _ in range(5)])
    np.testing.assert_allclose(arm.positions(qs), [arm.position(q) for q in qs], atol=1e-15)


def test_inverse_kinematics(arm):
    q_goal, _, _, _ = random_state(arm)
    target = arm.position(q_goal)
    q, miss = arm.inverse_kinematics(target, arm.integrate(q_goal, np.full(arm.nv, 0.05)))
    assert miss < 1e-10 and np.linalg.norm(arm.position(q) - target) < 1e-10
