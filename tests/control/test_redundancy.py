"""A redundant arm's joint velocity bounds kept by the QP of pathctl.control.redundancy, the task
kept: the solution against scipy's constrained minimiser, its rate against finite differences,
and a run in which one joint's limit no longer slows the pace."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from pathctl import FRAMES, PathFollower, Scenario
from pathctl.control.redundancy import BoundedRedundancy
from pathctl.paths import Line
from pathctl.robot import Robot
from pathctl.robot.limits import LimitsConfig
from tests.conftest import ARM4


class Box:
    """Constant bounds, plus a damper-like upper bound hi_0 − k x on the last joint."""

    def __init__(self, n: int, v: float, k: float = 0.0) -> None:
        self.n, self.v, self.k = n, v, k

    def velocity_within(self, x, qd):
        lo, hi, _, _ = self.velocity_bounds(x, np.zeros(self.n))
        return bool(np.all(qd <= hi) and np.all(qd >= lo))

    def velocity_bounds(self, x, qdot):
        hi = np.full(self.n, self.v)
        hi_dot = np.zeros(self.n)
        if self.k:
            hi[-1] = self.v - self.k * x[-1]
            hi_dot[-1] = -self.k * qdot[-1]
        return -np.full(self.n, self.v), hi, np.zeros(self.n), hi_dot


def _family(t):
    """A smooth J(t) (3 x 6), q̇_n(t), x(t) with their time derivatives."""
    base = np.arange(18, dtype=float).reshape(3, 6) / 7.0
    J = np.sin(base + 0.3 * t) + np.eye(3, 6)
    Jd = 0.3 * np.cos(base + 0.3 * t)
    qd = np.array([0.5, -0.4, 0.3, 0.9, -0.2, 0.6]) * (1 + 0.2 * t)
    qdd = np.array([0.5, -0.4, 0.3, 0.9, -0.2, 0.6]) * 0.2
    x = 0.1 * t * np.ones(6)
    xd = 0.1 * np.ones(6)
    return J, Jd, qd, qdd, x, xd


def test_the_projection_is_the_qp_solution_and_keeps_the_task():
    bounds = Box(6, 0.7, k=1.0)
    J, Jd, qd, qdd, x, xd = _family(0.2)
    y, _, shortfall = BoundedRedundancy(bounds).project(x, xd, J, Jd, qd, qdd)
    lo, hi, _, _ = bounds.velocity_bounds(x, xd)
    # an independent route: scipy's SLSQP on the same problem
    ref = minimize(
        lambda z: 0.5 * np.sum((z - qd) ** 2),
        np.clip(qd, lo, hi),
        jac=lambda z: z - qd,
        constraints=[{"type": "eq", "fun": lambda z: J @ z - J @ qd, "jac": lambda z: J}],
        bounds=list(zip(lo, hi, strict=True)),
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert ref.success
    np.testing.assert_allclose(y, ref.x, atol=1e-7)
    np.testing.assert_allclose(J @ y, J @ qd, atol=1e-12)
    assert shortfall == 0.0 and np.all(y <= hi + 1e-12) and np.all(y >= lo - 1e-12)
    assert np.any(qd > hi)  # the nominal broke a bound: the test is not vacuous


def test_the_rate_is_the_time_derivative_at_a_fixed_active_set():
    bounds = Box(6, 0.7, k=1.0)
    qp = BoundedRedundancy(bounds)

    def at(t):
        J, Jd, qd, qdd, x, xd = _family(t)
        return qp.project(x, xd, J, Jd, qd, qdd)

    t, h = 0.2, 1e-6
    y, ydot, _ = at(t)
    fd = (at(t + h)[0] - at(t - h)[0]) / (2 * h)
    np.testing.assert_allclose(ydot, fd, atol=1e-6)
    assert np.abs(ydot - _family(t)[3]).max() > 1e-3  # differs from the nominal rate


def test_an_infeasible_task_gives_the_closest_velocity_and_its_shortfall():
    bounds = Box(6, 0.01)
    J, Jd, qd, qdd, x, xd = _family(0.2)
    y, _, shortfall = BoundedRedundancy(bounds).project(x, xd, J, Jd, qd, qdd)
    assert np.all(np.abs(y) <= 0.01 + 1e-12)
    expected = np.linalg.norm(J @ (y - qd)) / np.linalg.norm(J @ qd)
    assert shortfall == pytest.approx(expected) and shortfall > 0.5


def _pose_family(t):
    """A smooth stacked J(t) (6 x 7: 3 path rows, then 3 tool rows), q̇_n(t), x(t), their rates."""
    base = np.arange(42, dtype=float).reshape(6, 7) / 11.0
    J = np.sin(base + 0.3 * t) + np.eye(6, 7)
    Jd = 0.3 * np.cos(base + 0.3 * t)
    c = np.array([0.5, -0.4, 0.3, 0.9, -0.2, 0.6, 0.4])
    return J, Jd, c * (1 + 0.2 * t), 0.2 * c, 0.1 * t * np.ones(7), 0.1 * np.ones(7)


def test_the_tool_rows_yield_before_the_path_rows():
    """Bounds that no joint velocity keeping all six rows meets, but some keeping the path's
    three do: the path rows are kept exactly (shortfall 0), the tool rows come as close as the
    bounds allow (scipy's SLSQP on the same lexicographic problem), and the rate is the time
    derivative at the fixed active set (central differences)."""
    bounds = Box(7, 0.6, k=1.0)
    qp = BoundedRedundancy(bounds)
    J, Jd, qd, qdd, x, xd = _pose_family(0.2)
    lo, hi, _, _ = bounds.velocity_bounds(x, xd)
    full = minimize(  # all six rows: no solution within the bounds
        lambda z: 0.5 * np.sum((J @ (z - qd)) ** 2),
        np.clip(qd, lo, hi),
        bounds=list(zip(lo, hi, strict=True)),
        method="L-BFGS-B",
    )
    assert np.linalg.norm(J @ (full.x - qd)) > 0.1
    y, ydot, shortfall = qp.project(x, xd, J, Jd, qd, qdd)
    assert shortfall == 0.0
    np.testing.assert_allclose(J[:3] @ y, J[:3] @ qd, atol=1e-9)
    ref = minimize(
        lambda z: 0.5 * np.sum((J[3:] @ (z - qd)) ** 2) + 0.5e-6 * np.sum((z - qd) ** 2),
        np.clip(qd, lo, hi),
        constraints=[{"type": "eq", "fun": lambda z: J[:3] @ (z - qd), "jac": lambda z: J[:3]}],
        bounds=list(zip(lo, hi, strict=True)),
        method="SLSQP",
        options={"ftol": 1e-15, "maxiter": 1000},
    )
    assert ref.success
    np.testing.assert_allclose(y, ref.x, atol=1e-6)

    def at(t):
        J, Jd, qd, qdd, x, xd = _pose_family(t)
        return qp.project(x, xd, J, Jd, qd, qdd)[0]

    h = 1e-6
    np.testing.assert_allclose(ydot, (at(0.2 + h) - at(0.2 - h)) / (2 * h), atol=1e-6)
    assert np.abs(ydot - qdd).max() > 1e-3  # differs from the nominal rate


def test_when_the_path_rows_cannot_be_kept_the_shortfall_is_theirs_and_all_rows():
    """Tighter bounds: the path's rows cannot be kept either; the closest velocity to the whole
    task comes back with its shortfall, and the pace yields as before."""
    J, Jd, qd, qdd, x, xd = _pose_family(0.2)
    y, _, shortfall = BoundedRedundancy(Box(7, 0.3, k=1.0)).project(x, xd, J, Jd, qd, qdd)
    assert shortfall > 0.2 and np.all(np.abs(y) <= 0.3 + 1e-9)


@pytest.mark.slow
def test_a_redundant_arm_keeps_the_pace_when_one_joint_limit_binds():
    """panda-helix (the digital controller, stepped at 1 kHz) with joint 6's velocity limit at
    half its peak: without the QP the pace halves; with it the null space absorbs the bound, the
    pace stays nominal and the limit is kept."""
    run = ["simulation.duration=4", "nonideal.enabled=true"]
    base = Scenario.load("panda-helix", run).run()
    peak = np.abs(base["qdot"]).max(axis=0)
    limit = 3 * peak
    limit[5] = 0.5 * peak[5]
    over = [f"limits.velocity={limit.tolist()}", *run]
    slowed = Scenario.load("panda-helix", [*over, "limits.redundancy=false"]).run()
    kept = Scenario.load("panda-helix", over).run()
    assert slowed["scale"].min() < 0.6
    assert kept.status == "completed" and kept["scale"].min() == pytest.approx(1.0)
    assert np.all(np.abs(kept["qdot_ref"]) <= 0.98 * limit * (1 + 1e-9))
    assert np.all(np.abs(kept["qdot"]) <= limit)
    # the task-space closed loop is the unlimited run's: same path error, same arc length
    e, e_base = (np.linalg.norm(r["e_xi"], axis=1) for r in (kept, base))
    # (to 0.5 %: the arm guard trims u while joint 6 rides its bound)
    np.testing.assert_allclose(e[-1], e_base[-1], rtol=5e-3)
    assert kept["s"][-1] == pytest.approx(base["s"][-1], abs=1e-4)
    assert e[-1] < 0.2 * e[0]


@pytest.mark.slow
def test_a_hand_written_arm_in_a_users_loop_keeps_the_bounds_from_any_start():
    """A hand-written 4-joint arm (redundant for the position task) stepped from a user's loop,
    0.1 m off a line, with velocity limits low enough to bind: each q̇_ref within them, and the
    path error decreasing at every step (the task is kept or the pace and correction scaled)."""
    robot = Robot.from_urdf(ARM4, "tip")
    q0 = np.array([0.1, 0.5, -0.6, 0.4])
    p0 = robot.position(q0)
    line = Line(p0 + np.array([0.0, 0.1, 0.05]), [0.0, 0.0, -1.0])
    limits = LimitsConfig(velocity=0.3)
    follower = PathFollower(
        robot,
        line,
        FRAMES.choose("bishop-arbitrary", n1_0=[1.0, 0.0, 0.0]),
        q0=q0,
        limits=limits,
    )
    follower.reset(q0)
    limit = follower.limits.velocity
    q, v, dt = q0, np.zeros(4), 2e-3
    errors, bound = [], []
    for k in range(1500):
        cmd = follower.step(k * dt, q, v)
        assert np.all(np.abs(cmd.qdot_ref) <= limit * (1 + 1e-12))
        errors.append(np.linalg.norm(cmd.e_xi[1:]))
        bound.append(cmd.binding)
        q, v = robot.integrate(q, cmd.qdot_ref * dt), cmd.qdot_ref
    assert any(bound) and follower.redundancy.solves > 0
    assert np.all(np.diff(errors) <= 1e-9) and errors[-1] < 0.7 * errors[0]


@pytest.mark.slow
def test_a_pose_task_whose_rotation_cannot_be_held_keeps_the_path():
    """panda-helix-pose run past 9.35 s, where holding the tool's rotation drives panda_joint5 to
    its limit: the tool rows yield, the guidance point stays on the path at the full pace, and
    the rotation error grows only there (the summary names its peak). Before, the closest
    velocity weighed both alike: |d| grew from 0.6 mm to 75 mm and the pace was held at 0.007."""
    run = Scenario.load("panda-helix-pose", ["simulation.duration=14"]).run()
    t, d = run["t"], np.linalg.norm(run["d"], axis=1)
    e_o = np.linalg.norm(run["e_o"], axis=1)
    assert run.status == "completed"
    late = t >= 9.0
    assert d[late].max() < 1e-3 and d[-1] < 2e-4
    assert e_o[t <= 9.0][-1] < 0.02 and e_o[-1] > 0.3  # held until the limit, then yields
    assert run["scale"][late].min() > 0.3
    assert run.summary()["peak_orientation_at"][0] == pytest.approx(t[np.argmax(e_o)])


@pytest.mark.parametrize("seed", range(6))
def test_the_largest_scale_the_qp_allows_is_the_lps_optimum(seed):
    """:meth:`BoundedRedundancy.largest_scale` (DAQP, a proximal weight) against scipy's HiGHS on
    the same LP: max α with J_p q̇ = J_p (q̇_n(0) + α d), lo <= q̇ <= hi, 0 <= α <= 1."""
    from scipy.optimize import linprog

    from pathctl.control.constraints import VelocityLimit
    from pathctl.robot.limits import JointLimits

    rng = np.random.default_rng(seed)
    n = 7
    v = rng.uniform(0.5, 1.5, n)
    limits = JointLimits(
        tuple(f"j{i}" for i in range(n)),
        -np.full(n, 9.0),
        np.full(n, 9.0),
        v,
        np.full(n, np.inf),
        np.full(n, np.inf),
    )
    qp = BoundedRedundancy(VelocityLimit(limits, 0.0))
    J = rng.normal(size=(3, n))
    low = rng.uniform(-0.2, 0.2, n) * v  # within the bounds at α = 0
    high = low + rng.normal(scale=2.0, size=n)  # far beyond them at α = 1
    qp.project_within(None, np.zeros(n), np.zeros(n), (J, np.zeros_like(J)), (high, high))
    got = qp.largest_scale(low, high, 1.0)
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A = np.hstack([J, -(J @ (high - low))[:, None]])
    ref = linprog(c, A_eq=A, b_eq=J @ low, bounds=[*zip(-v, v, strict=True), (0.0, 1.0)])
    assert ref.status == 0 and got is not None
    assert got == pytest.approx(-ref.fun, abs=1e-6)  # DAQP's primal tolerance, 1e-6
    assert 0.0 <= got < 1.0


def test_a_tool_task_yielding_where_the_free_joints_barely_span_the_path_counts_as_exhausted():
    """panda's axis task with joint 7 limited to 1e-6 rad/s (a limit set from a loop where it did
    not move) and the others at 30 % of their peak: the QP cannot keep the whole task, the tool
    task yields, and the joints it holds leave the path task's rows barely spanned. Its KKT
    system was singular there and the step raised numpy's LinAlgError (the bench's axis mode at
    this state); now the redundancy counts as exhausted there: a finite command within the
    limits (less the margin)."""
    from pathctl.app.scenario import Scenario
    from pathctl.control.cascade import TimeScale

    limits = [
        0.02758540442434801,
        0.04633813228023805,
        0.02259443850860563,
        0.029314243467590886,
        0.022582803623582285,
        0.032187029732368345,
        1.0000000000171191e-06,
    ]
    follower = (
        Scenario.load(
            "panda-helix", ["control.tool_axis=[0.0, 0.0, -1.0]", f"limits.velocity={limits}"]
        )
        .build()
        .follower
    )
    follower.reset()
    q = np.array(
        [
            0.030980616000896983,
            -0.7582008514154439,
            0.025375362000244858,
            -2.3577692446663545,
            0.021151908094404002,
            1.5991132418756326,
            0.7849999999984661,
        ]
    )
    v = np.array(
        [
            0.027033696335861047,
            0.02388606838124139,
            0.022142549738433517,
            -0.007112962048898342,
            0.021402919604976763,
            0.031538350086354514,
            8.843722935414602e-13,
        ]
    )
    previous = np.array(
        [
            0.027033696335861047,
            0.024024823960864382,
            0.022142549738433517,
            -0.00705967823042122,
            0.021292998301326256,
            0.031537115323512895,
            6.92353493663551e-13,
        ]
    )
    time_scale = TimeScale(
        0.3162554512100073, None, (0.31502596854334064, 0.0040000000000000036), previous
    )
    out = follower.cascade.evaluate(
        q, v, 0.04011297437734374, np.zeros(0), (0.06612375874333999, 0.05, 0.0), time_scale
    )
    assert np.all(np.isfinite(out.u)) and np.all(np.isfinite(out.kinematic.qdot_ref))
    assert 0.0 <= out.scale <= time_scale.ceiling
    assert np.all(np.abs(out.kinematic.qdot_ref) <= 0.98 * np.array(limits) + 1e-9)
