"""The kinematic level's tasks, each alone: its velocity's rate against a central difference along
the motion it is given, and its error's meaning checked by hand (no controller, no scenario)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pathctl.control.plan import Plan
from pathctl.control.tasks import (
    AxisTask,
    BarrierTask,
    OrientationTask,
    PathTask,
    PathVelocity,
    PostureTask,
    ToolMotion,
)
from pathctl.exceptions import UnknownNameError
from pathctl.frames import FRAMES, make_frame
from pathctl.paths import Helix, Line

H = 1e-6


@pytest.fixture(scope="module")
def frame():
    helix = Helix(1.0, 0.1)
    return make_frame("bishop-sf-init", helix, s0=0.0, span=(-2.0, 6.0))


def _path_velocity(task, frame, p, pdot, s, s_d, sdot_d, sddot_d, alpha=1.0):
    return task.velocity(frame.values_at(s), list(p), list(pdot), s - s_d, sdot_d, sddot_d, alpha)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("formulation", ["off-path", "on-path", "non-orthogonal"])
def test_path_velocity_rate_is_its_time_derivative(frame, formulation, seed):
    rng = np.random.default_rng(seed)
    task = PathTask(formulation, [[0.9, 0.1, 0.0], [0.0, 0.7, 0.2], [0.1, 0.0, 0.5]], ks=0.3)
    s = float(rng.uniform(0.5, 3.0))
    p = frame.at(s).r + 0.05 * rng.standard_normal(3)
    pdot = 0.2 * rng.standard_normal(3)
    s_d, sdot_d, sddot_d = s + 0.01, 0.3, -0.4
    out = _path_velocity(task, frame, p, pdot, s, s_d, sdot_d, sddot_d, 0.8)

    def v_at(h):
        return np.array(
            _path_velocity(
                task, frame, p + h * pdot, pdot, s + h * out.sdot, s_d + h * sdot_d,
                sdot_d + h * sddot_d, sddot_d, 0.8,
            ).v
        )  # fmt: skip

    fd = (v_at(H) - v_at(-H)) / (2 * H)
    np.testing.assert_allclose(out.v_dot, fd, rtol=1e-6, atol=1e-7)


def test_path_task_on_the_path_at_the_virtual_object_asks_for_the_desired_speed(frame):
    """On the path, at s = s_d and at rest relative to it, v = ṡ_d T and d = 0."""
    task = PathTask("off-path", 1.0)
    s = 1.3
    sample = frame.at(s)
    out = _path_velocity(task, frame, sample.r, 0.3 * sample.S[:, 0], s, s, 0.3, 0.0)
    np.testing.assert_allclose(out.d, 0.0, atol=1e-14)
    np.testing.assert_allclose(out.v, 0.3 * sample.S[:, 0], atol=1e-14)
    assert out.sdot == pytest.approx(0.3)


def test_path_task_names_an_unknown_formulation():
    with pytest.raises(UnknownNameError, match="on-path"):
        PathTask("sideways", 1.0)


def _rotation(omega, R, h):
    return pin.exp3(h * omega) @ R


@pytest.mark.parametrize("seed", range(4))
def test_orientation_rate_is_its_time_derivative(frame, seed):
    rng = np.random.default_rng(seed)
    task = OrientationTask(Ko=1.7)
    R_rel = pin.exp3(np.array([0.2, -0.1, 0.3]))
    plan = Plan(frame, (), None, R_rel)
    J6, J6dot = rng.standard_normal((6, 7)), rng.standard_normal((6, 7))
    s = float(rng.uniform(0.5, 3.0))
    R = pin.exp3(0.3 * rng.standard_normal(3))
    omega = 0.4 * rng.standard_normal(3)
    path = PathVelocity([0.0] * 3, [0.0] * 3, 0.25, 0.3, -0.2, 0.0, (0.0, 0.0, 0.0))

    def w_at(h):
        moved = path._replace(sdot_ref=path.sdot_ref + h * path.sdot_ref_dot)
        fv = frame.values_at(s + h * path.sdot)
        return np.array(
            task.rows(plan, fv, ToolMotion(_rotation(omega, R, h), J6, J6dot, omega), moved, 0.9)[2]
        )

    J, Jdot, w, w_dot, e_o = task.rows(
        plan, frame.values_at(s), ToolMotion(R, J6, J6dot, omega), path, 0.9
    )
    assert J is J6 and Jdot is J6dot  # the pose task's rows are the whole frame Jacobian
    np.testing.assert_allclose(w_dot, (w_at(H) - w_at(-H)) / (2 * H), rtol=1e-6, atol=1e-7)
    # e_o = log(R R_dᵀ), R_d = S R_rel
    np.testing.assert_allclose(e_o, pin.log3(R @ (frame.at(s).S @ R_rel).T), atol=1e-12)


def test_orientation_in_the_world_holds_r_rel_itself(frame):
    R_rel = pin.exp3(np.array([0.0, 0.4, 0.0]))
    task = OrientationTask(Ko=2.0, world=True)
    R = pin.exp3(np.array([0.1, 0.0, 0.0]))
    path = PathVelocity([0.0] * 3, [0.0] * 3, 0.5, 0.5, 0.0, 0.0, (0.0, 0.0, 0.0))
    J6 = np.eye(6)
    _, _, w, _, e_o = task.rows(
        Plan(frame, (), None, R_rel),
        frame.values_at(2.0),
        ToolMotion(R, J6, J6, np.zeros(3)),
        path,
        1.0,
    )
    np.testing.assert_allclose(e_o, pin.log3(R @ R_rel.T), atol=1e-12)
    np.testing.assert_allclose(w, -2.0 * e_o, atol=1e-12)  # a fixed target: ω_ref = −K_o e_o


@pytest.mark.parametrize("seed", range(4))
def test_axis_rows_and_their_rate_are_time_derivatives(seed):
    rng = np.random.default_rng(seed)
    task = AxisTask([0.0, 0.0, -2.0], Ko=1.3)
    np.testing.assert_allclose(task.axis, [0.0, 0.0, -1.0])
    J6 = rng.standard_normal((6, 6))
    R = pin.exp3(rng.standard_normal(3))
    omega = 0.5 * rng.standard_normal(3)

    def at(h):
        return task.rows(
            None, [], ToolMotion(_rotation(omega, R, h), J6, np.zeros((6, 6)), omega), None, 1.0
        )

    J5, J5dot, w, w_dot, e = at(0.0)
    plus, minus = at(H), at(-H)
    np.testing.assert_allclose(J5dot, (plus[0] - minus[0]) / (2 * H), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(w_dot, (np.array(plus[2]) - minus[2]) / (2 * H), atol=1e-7)
    np.testing.assert_allclose(e, np.cross(R[:, 2], task.axis), atol=1e-14)


def test_axis_task_turns_the_axis_onto_its_target():
    """d/dt (a · a_d) = K_o |a × a_d|² > 0 when the tool turns at the task's ω (spin free)."""
    task = AxisTask([0.0, 0.0, 1.0], Ko=1.0)
    R = pin.exp3(np.array([0.5, 0.2, 0.0]))
    J6 = np.eye(6)
    _, _, w, _, e = task.rows(None, [], ToolMotion(R, J6, J6, np.zeros(3)), None, 1.0)
    omega = R[:, :2] @ np.array(w)  # the angular velocity with those rows, no spin
    a_dot = np.cross(omega, R[:, 2])
    assert a_dot @ task.axis == pytest.approx(np.dot(e, e))


def test_posture_pulls_toward_rest_and_its_rate_is_exact(frame):
    rng = np.random.default_rng(3)
    model = pin.buildSampleModelManipulator()  # revolute joints: q ⊖ q_rest = q − q_rest
    q_rest = pin.neutral(model)
    task = PostureTask(model, k_null=0.6)
    assert task.motion(Plan(frame), q_rest, q_rest, q_rest, 1.0) is None  # no rest posture
    plan = Plan(frame, (), q_rest)
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    qdot = rng.standard_normal(model.nv)
    z, z_dot = task.motion(plan, q, q, qdot, 0.5)
    np.testing.assert_allclose(z, -0.3 * (q - q_rest), atol=1e-14)

    def z_at(h):
        return task.motion(plan, pin.integrate(model, q, h * qdot), q, qdot, 0.5)[0]

    np.testing.assert_allclose(z_dot, (z_at(H) - z_at(-H)) / (2 * H), rtol=1e-6, atol=1e-8)


def test_barrier_pushes_away_from_the_nearer_limit_and_its_rate_is_exact():
    lo, hi = np.array([-1.0, -2.0, -np.inf]), np.array([1.0, 0.5, np.inf])
    task = BarrierTask(lo, hi, k_limits=0.2)
    x = np.array([0.8, -1.5, 3.0])  # near the upper limit, near the lower, unlimited
    qdot = np.array([0.3, -0.2, 1.0])
    z, z_dot = task.motion(None, x, x, qdot, 1.0)
    assert z[0] < 0 < z[1] and z[2] == 0.0

    def z_at(h):
        return task.motion(None, x + h * qdot, x + h * qdot, qdot, 1.0)[0]

    np.testing.assert_allclose(z_dot, (z_at(H) - z_at(-H)) / (2 * H), rtol=1e-6, atol=1e-8)


def test_plan_stretch_between_stops():
    line = Line([0, 0, 0], [1, 0, 0], s_min=0.0, s_max=3.0)
    plan = Plan(
        make_frame(FRAMES.choose("bishop-arbitrary", n1_0=[0.0, 1.0, 0.0]), line, span=(0.0, 3.0)),
        (1.0, 2.0),
    )
    assert plan.stretch(0.5) == (0.0, pytest.approx(1.0))
    assert plan.stretch(1.0)[1] < 1.0  # a stop belongs to the stretch that ends there
    assert plan.stretch(1.5) == (1.0, pytest.approx(2.0))
    assert plan.stretch(2.5) == (2.0, 3.0)
    assert Plan(plan.frame).stretch(1.5) == (0.0, 3.0)
