"""The arm's limits: read from the URDF, kept by time scaling (the pace yields, the path stays),
watched and reported everywhere. Each law is checked by an independent route: the scaling against
the controller evaluated with scaled gains and pace, the guarantees against the record."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from pathctl import KinematicConfig, PathFollower, Scenario
from pathctl.exceptions import PathctlError
from pathctl.paths import Helix
from pathctl.robot import Robot
from pathctl.robot.limits import JointLimits, LimitsConfig, LimitsWarning
from pathctl.sim.summary_text import summary_text
from tests.conftest import ARM4
from tests.helpers import run_cli, write_scenario

Q0 = [0.0, -0.8, 1.8]


# -- 1. limits of the arm, one place ---------------------------------------------------------


def test_limits_come_from_the_urdf_and_can_be_scaled_or_replaced():
    arm = Robot.from_urdf(ARM4, "tip")
    lim = LimitsConfig(margin=0.0).joint_limits(arm)
    np.testing.assert_array_equal(lim.velocity, [2.0, 2.0, 2.5, 3.0])  # arm4.urdf's <limit>
    np.testing.assert_array_equal(lim.effort, [80, 80, 40, 10])
    np.testing.assert_array_equal(lim.lower, [-3.0, -1.6, -2.5, -2.0])
    assert np.all(np.isinf(lim.acceleration))  # a URDF never gives one
    half = LimitsConfig(margin=0.0, velocity_factor=0.5, effort=[1, 2, 3, 4], acceleration=5.0)
    lim = half.joint_limits(arm)
    np.testing.assert_array_equal(lim.velocity, [1.0, 1.0, 1.25, 1.5])
    np.testing.assert_array_equal(lim.effort, [1, 2, 3, 4])
    np.testing.assert_array_equal(lim.acceleration, [5.0] * 4)
    with pytest.raises(PathctlError, match="4 positive values"):
        LimitsConfig(effort=[1, 2]).joint_limits(arm)
    back = JointLimits.from_dict(lim.as_dict())
    for field in ("lower", "upper", "velocity", "acceleration", "effort"):
        np.testing.assert_array_equal(getattr(back, field), getattr(lim, field))


def test_a_joint_without_limits_is_said_once_at_load(tmp_path):
    text = ARM4.read_text().replace(
        '<joint name="wrist" type="revolute">', '<joint name="wrist" type="continuous">'
    )
    text = text.replace('<limit lower="-2.0" upper="2.0" effort="10" velocity="3.0"/>', "")
    (tmp_path / "arm.urdf").write_text(text)
    arm = Robot.from_urdf(tmp_path / "arm.urdf", "tip")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        lim = LimitsConfig().joint_limits(arm)
    said = [str(w.message) for w in seen if issubclass(w.category, LimitsWarning)]
    assert len(said) == 2 and all("wrist" in m for m in said), said  # velocity, effort: once each
    assert np.isinf(lim.velocity[3]) and np.isinf(lim.effort[3])


# -- 3. the law: a clock α times slower -------------------------------------------------------


def _state(follower, q, v):
    follower.reset(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
    return follower.s


def test_scaling_the_pace_scales_the_tangential_gain_and_keeps_the_correction():
    """q̇_ref(α) is the law with the pace and K_k's tangential row scaled by α, against the
    kinematic controller built with those gains by hand (an independent route: the config's own
    numbers); it is affine in α, and q̈_ref quadratic."""
    rtr = Robot.load("rtr")
    helix = Helix(1.0, 0.1)
    q, v = np.array(Q0), np.array([0.1, -0.05, 0.2])
    follower = PathFollower(rtr, helix, q0=Q0, limits=None)
    s = _state(follower, q, v)
    kin = follower.kinematic
    desired = (s + 0.01, 0.1, 0.02)

    def at(alpha):
        return kin.evaluate(q, v, s, (desired[0], alpha * 0.1, alpha**2 * 0.02), alpha)

    ref, rest = at(1.0), at(0.0)
    for alpha in (0.25, 0.5, 0.9):
        scaled = at(alpha)
        by_hand = PathFollower(
            rtr, helix, q0=Q0, limits=None, kinematic=KinematicConfig(Kk=[alpha * 0.5, 0.5, 0.5])
        )
        _state(by_hand, q, v)
        manual = by_hand.kinematic.evaluate(q, v, s, (desired[0], alpha * 0.1, alpha**2 * 0.02))
        np.testing.assert_allclose(scaled.qdot_ref, manual.qdot_ref, rtol=0, atol=1e-14)
        np.testing.assert_allclose(
            scaled.qdot_ref, rest.qdot_ref + alpha * (ref.qdot_ref - rest.qdot_ref), atol=1e-14
        )
    # q̈_ref(α) is quadratic: the third finite difference over equal steps vanishes
    values = [at(a).qddot_ref for a in (0.2, 0.4, 0.6, 0.8)]
    third = values[3] - 3 * values[2] + 3 * values[1] - values[0]
    assert np.abs(third).max() < 1e-12 * max(np.abs(values[3]).max(), 1.0)


def test_a_pace_held_at_zero_still_corrects_the_normal_error():
    """At α = 0 the virtual object stands and the guidance point returns to the path at K_k:
    moved along q̇_ref, its orthogonal projection on the curve (Newton's, an independent route)
    stays at s and its distance to the curve shrinks at the nominal rate 0.5 1/s."""
    rtr = Robot.load("rtr")
    helix = Helix(1.0, 0.1)
    q = np.array(Q0)
    follower = PathFollower(rtr, helix, q0=Q0, limits=None)
    s = _state(follower, q, np.zeros(3))
    out = follower.kinematic.evaluate(q, np.zeros(3), s, (s, 0.0, 0.0), 0.0)
    assert out.sdot == 0.0
    dist = np.linalg.norm(rtr.position(q) - helix(s))
    assert dist > 1e-3  # the start is off the path
    h = 1e-6
    q_next = q + h * out.qdot_ref
    p_next = rtr.position(q_next)
    s_next = helix.project(p_next, s)
    assert abs(s_next - s) < 1e-10
    rate = (np.linalg.norm(p_next - helix(s_next)) - dist) / (h * dist)
    assert rate == pytest.approx(-0.5, rel=1e-4)


@pytest.mark.slow
def test_the_default_runs_do_not_change_when_no_limit_binds():
    on = Scenario.load("default").run()
    off = Scenario.load("default", ["limits.enabled=false"]).run()
    assert on["scale"].min() == 1.0
    for key in ("q", "qdot", "u", "e_xi"):
        np.testing.assert_allclose(on[key], off[key], rtol=0, atol=1e-12)


def _gravity(robot, q):
    return np.array([pin.computeGeneralizedGravity(robot.model, robot.data, x) for x in q])


@pytest.mark.slow
def test_an_effort_limit_slows_the_pace_and_the_run_converges_within_it():
    """The issue asks for 60 % of the default run's peak |u|; on the RTR that peak is the static
    load of the vertical joint (392.4 N of 392.9 N), which no controller can go under. The limit
    here is the gravity load plus 60 % of the peak of the rest, u − g(q)."""
    free = Scenario.load("default", ["limits.enabled=false"])
    base = free.run()
    g = _gravity(free.follower().robot, base["q"])
    limit = np.abs(g).max(axis=0) + 0.6 * np.abs(base["u"] - g).max(axis=0)
    assert np.any(np.abs(base["u"]).max(axis=0) > limit)  # the nominal run breaks it
    res = Scenario.load("default", [f"limits.effort={limit.tolist()}", "limits.margin=0.0"]).run()
    assert res.status == "completed"
    assert np.all(np.abs(res["u"]) <= limit * (1 + 1e-6))
    assert res["scale"].min() < 0.9  # the pace yielded
    assert np.linalg.norm(res["e_xi"][-1]) < 1e-6  # and the path was kept
    assert res.summary()["limit_violations"] == {}


@pytest.mark.slow
def test_a_velocity_limit_keeps_the_arm_under_it_and_the_error_decreasing():
    base = Scenario.load("default").run()
    limit = 0.5 * np.abs(base["qdot"]).max(axis=0)
    res = Scenario.load("default", [f"limits.velocity={limit.tolist()}"]).run()
    assert res.status == "completed"
    assert np.all(np.abs(res["qdot_ref"]) <= limit * (1 + 1e-9))
    # the 2 % margin covers the lag, and the arm guard's one-period prediction keeps the arm
    # itself within 1e-4 (5e-5 measured, at 2.9 s; the bar for a real arm is 1e-3)
    assert np.all(np.abs(res["qdot"]) <= limit * (1 + 1e-4))
    e = np.linalg.norm(res["e_xi"], axis=1)
    assert np.all(np.diff(e) <= 1e-12)  # ė = −α K_k e: never up
    assert e[-1] < 1e-3 and res["scale"].min() < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda-helix", "ur5-helix-pose"])
def test_a_velocity_level_user_never_gets_a_reference_beyond_the_limits(name):
    """From a start 0.3 m off the path, at twice the shipped pace: every q̇_ref of every step is
    within the URDF's velocity limits, and the arm (a velocity interface) converges."""
    sc = Scenario.load(name)
    sdot = float(sc["pace"].get("sdot", 0.05))
    follower = Scenario.load(name, [f"pace.sdot={2 * sdot}"]).follower()
    robot = follower.robot
    q = follower.q0
    p = robot.position(q)
    # a start 0.3 m away from the path, inside the joint limits
    target = p + 0.3 * np.array([0.0, 0.0, 1.0])
    q_off, miss = robot.inverse_kinematics(target, q)
    assert miss < 1e-6
    lo, hi = robot.position_bounds()
    assert np.all((q_off >= lo) & (q_off <= hi))
    follower.reset(q_off, np.zeros(robot.nv))
    limit = follower.limits.velocity
    dt, q = 2e-3, q_off
    e0, v = None, np.zeros(robot.nv)
    for k in range(int(6.0 / dt)):
        cmd = follower.step(k * dt, q, v)
        assert np.all(np.abs(cmd.qdot_ref) <= limit * (1 + 1e-12)), (k, cmd.qdot_ref, limit)
        e0 = np.linalg.norm(cmd.e_xi) if e0 is None else e0
        q, v = robot.integrate(q, cmd.qdot_ref * dt), cmd.qdot_ref
    assert np.linalg.norm(cmd.e_xi) < 0.1 * e0


@pytest.mark.slow
def test_with_the_limits_off_an_absurd_gain_is_flagged_and_with_them_on_it_is_bounded(tmp_path):
    # Kk = 1e4 1/s is beyond a 1-kHz controller (refused there): the idealized continuous run
    idealized = ["control.Kk=1e4", "simulation.duration=0.2", "simulation.loop=continuous"]
    off = Scenario.load("default", [*idealized, "limits.enabled=false"]).run()
    broken = off.summary()["limit_violations"]
    assert "effort" in broken
    assert "EXCEEDED" in summary_text(off)
    on = Scenario.load("default", idealized).run()
    limits = on.meta["limits"]
    assert np.all(np.abs(on["qdot_ref"]) <= np.array(limits["velocity"]) * (1 + 1e-9))
    assert np.all(np.abs(on["u"]) <= np.array(limits["effort"]) * (1 + 1e-9))


def test_joint_limits_stop_extends_to_velocity_and_effort():
    res = Scenario.load(
        "default",
        [
            "control.Kk=1e4",  # too fast for a 1-kHz controller: the idealized run
            "simulation.loop=continuous",
            "limits.enabled=false",
            'simulation.joint_limits="stop"',
            "simulation.duration=0.2",
        ],
    ).run()
    assert res.status == "stopped" and "beyond its limit" in res.reason
    assert "velocity" in res.reason or "effort" in res.reason


@pytest.mark.slow
def test_a_sweep_row_that_broke_a_limit_is_not_a_success(tmp_path):
    from pathctl.app.sweep import read_table

    table = tmp_path / "t.csv"
    done = run_cli(
        "sweep",
        "default",
        "--set",
        "simulation.duration=0.5",
        "--set",
        "limits.enabled=false",
        "--set",
        'simulation.loop="continuous"',  # Kk = 1e4 is refused by a 1-kHz controller
        "--param",
        "control.Kk=0.5,1e4",
        "--out",
        str(table),
        "--workers",
        "1",
        "--no-progress",
    )
    assert done.returncode == 0, done.stderr
    rows = {r["overrides"]: r for r in read_table(table)}
    high = next(r for k, r in rows.items() if "1e4" in k)
    assert high["success"] == "False" and "effort" in high["limits_broken"]


def test_a_scenario_section_and_python_give_the_same_limits(tmp_path):
    write_scenario(
        tmp_path / "s.toml", extends="default", limits={"velocity_factor": 0.5, "margin": 0.0}
    )
    from_toml = Scenario.load(tmp_path / "s.toml").follower().limits
    rtr = Robot.load("rtr")
    from_python = PathFollower(
        rtr, Helix(1.0, 0.1), q0=Q0, limits=LimitsConfig(velocity_factor=0.5, margin=0.0)
    ).limits
    np.testing.assert_array_equal(from_toml.velocity, from_python.velocity)
    np.testing.assert_array_equal(from_toml.velocity, [1.5, 0.75, 1.5])
    with pytest.raises(PathctlError, match=r"\[limits\] margin"):
        Scenario.load("default", ["limits.margin=0.9"])
    with pytest.raises(PathctlError, match="margin"):
        LimitsConfig(margin=0.9)


# -- 4. the start knows the limits -----------------------------------------------------------


@pytest.mark.slow
def test_place_finds_a_start_inside_the_limits_or_names_the_gap(tmp_path):
    text = ARM4.read_text().replace('lower="-2.5" upper="2.5"', 'lower="0.3" upper="2.5"')
    (tmp_path / "arm.urdf").write_text(text)
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.0, 0.0, 0.0], "place": True, "start": 0.0},
        simulation={"duration": 0.5},
    )
    built = Scenario.load(tmp_path / "s.toml").build()
    robot, q = built.robot, built.follower.q0
    lo, hi = robot.position_bounds()
    assert np.all((q >= lo - 1e-12) & (q <= hi + 1e-12))  # the seed's elbow 0 is outside
    np.testing.assert_allclose(robot.position(q), built.curve(0.0), atol=1e-8)
    write_scenario(
        tmp_path / "far.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [3.0, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.5, 1.0, 0.5], "place": True, "start": 0.0},
    )
    with pytest.raises(PathctlError, match=r"m out of the guidance point's reach within the joint"):
        Scenario.load(tmp_path / "far.toml").build()


@pytest.mark.slow
def test_the_reach_check_of_a_pose_task_includes_the_orientation():
    """Panda can put its hand 0.7 m in front of the shoulder, but not pointing back at its base:
    the pose task's check warns (the rotation yields to the path) and names the worst gap; a
    path the hand cannot reach at all is refused with the position's gap."""
    from types import SimpleNamespace

    from pathctl.app.build import check_reach
    from pathctl.control import ConstantPace
    from pathctl.frames import Bishop
    from pathctl.paths import Line
    from pathctl.robot.reach import ReachWarning, reach

    panda = Robot.load("panda")
    back = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # tool z = −x
    p = np.array([0.7, 0.0, 0.333])
    assert reach(panda, p[None], panda.neutral()).gaps[0] < 1e-9
    assert reach(panda, p[None], panda.neutral(), rotations=back[None]).gaps[0] > 0.05
    line = Line([0.7, -0.05, 0.333], [0.0, 1.0, 0.0], s_min=0.0, s_max=0.1)
    frame = Bishop(line)
    task = SimpleNamespace(R_rel=frame.at(0.0).S.T @ back, frame=frame)
    pace = ConstantPace(0.01)
    check_reach(panda, line, panda.neutral(), pace, 5.0)  # position only: passes
    # the position is reached: the rotation yields (a warning naming the worst gap and where)
    with pytest.warns(ReachWarning, match=r"misses it by [0-9.]+ deg") as caught:
        check_reach(panda, line, panda.neutral(), pace, 5.0, task)
    angle = float(str(caught[0].message).split("misses it by ")[1].split(" deg")[0])
    assert angle > 0.05 / 0.1 * 180 / np.pi * 0.5  # the pose gap above, in degrees (rad x 0.1 m)
    far = Line([1.2, -0.05, 0.333], [0.0, 1.0, 0.0], s_min=0.0, s_max=0.1)  # out of reach
    far_task = SimpleNamespace(R_rel=Bishop(far).at(0.0).S.T @ back, frame=Bishop(far))
    with pytest.raises(PathctlError, match="leaves the reach") as refused:
        check_reach(panda, far, panda.neutral(), pace, 5.0, far_task)
    assert "held orientation" not in str(refused.value)  # the position's own gap


def test_the_pose_reach_jacobian_by_finite_differences():
    import pinocchio as pin

    from pathctl.robot.reach import ORIENTATION_ARM, _Solver

    panda = Robot.load("panda")
    solver = _Solver(panda)
    x = np.array([0.1, -0.3, 0.2, -1.5, 0.1, 1.2, 0.3])
    target, rot = np.array([0.4, 0.1, 0.5]), pin.exp3(np.array([0.3, -0.2, 0.5]))

    def residual(x):
        q = solver.q_of(x)
        snap = panda.snapshot(q)
        return np.concatenate([snap.p - target, ORIENTATION_ARM * pin.log3(rot.T @ snap.R)])

    snap = panda.snapshot(solver.q_of(x))
    E = rot.T @ snap.R
    J = np.vstack([snap.J[:3], ORIENTATION_ARM * pin.Jlog3(E) @ snap.R.T @ snap.J[3:]])
    h = 1e-6
    fd = np.column_stack(
        [(residual(x + h * e) - residual(x - h * e)) / (2 * h) for e in np.eye(len(x))]
    )
    np.testing.assert_allclose(J, fd, atol=1e-7)


def test_the_pace_recovers_jerk_limited_and_is_cut_at_once():
    """The time scale's way back to 1 after a cut keeps |α̇|, |α̈| and the jerk within their
    bounds (finite differences of the committed α), and a cut is taken at once."""
    from pathctl.control.time_scaling import Recovery

    rate, acc, jerk, dt = 2.0, 8.0, 64.0, 1e-3
    rec = Recovery(rate, acc, jerk)
    rec.ceiling(dt)
    rec.commit(0.2)  # a limit bound: α cut to 0.2, at rest
    assert rec.state == (0.2, 0.0, 0.0)
    alphas = [0.2]
    for _ in range(2000):
        alphas.append(rec.ceiling(dt))
        rec.commit(alphas[-1])
    a = np.array(alphas)
    d1, d2, d3 = (np.diff(a, n) / dt**n for n in (1, 2, 3))
    assert a[-1] == 1.0 and np.all(np.diff(a) >= 0)
    assert np.abs(d1).max() <= rate * (1 + 1e-6)
    assert np.abs(d2).max() <= acc * (1 + 1e-3) and np.abs(d3).max() <= jerk * (1 + 1e-2)
    assert np.abs(d1).max() > 0.9 * rate  # the bounds are reached: the test is not vacuous
    # the closed form of the profile's length from rest to rest: 1 - α0 = 0.8 covered with
    # phases of jerk (acc/jerk = 0.125 s), acceleration and cruise at the rate limit
    t_j, t_a = acc / jerk, rate / acc - acc / jerk
    t_v = (0.8 - rate * (2 * t_j + t_a)) / rate
    assert np.argmax(a >= 1.0) * dt == pytest.approx(4 * t_j + 2 * t_a + t_v, abs=2e-3)
    # a cut mid-way is immediate
    rec.commit(0.5)
    assert rec.ceiling(dt) < 0.5 + rate * dt


def test_the_slope_of_the_reference_in_the_time_scale_is_the_affine_part():
    """Without the QP q̇_ref(α) = a + α b, b = q̇_ref(1) − q̇_ref(0): the one-sided difference of
    :meth:`Cascade.slope` gives b at any α (both sides of α = SLOPE_STEP)."""
    f = Scenario.load("default").follower()
    f.reset()
    q, v = f.q0, np.array([0.05, -0.1, 0.02])
    kin = f.cascade.kinematic
    desired = (f.s, 0.2, 0.0)

    def at(alpha: float):
        return kin.evaluate(q, v, f.s, (desired[0], alpha * desired[1], 0.0), alpha)

    b = at(1.0).qdot_ref - at(0.0).qdot_ref
    assert np.linalg.norm(b) > 1e-3
    for alpha in (0.0, 5e-4, 0.4, 1.0):
        slope = f.cascade.slope(at, at(alpha), alpha)
        np.testing.assert_allclose(slope, b, rtol=1e-7, atol=1e-12)


def test_the_share_of_a_feedforward_the_limits_admit_is_the_largest_within_them():
    """:meth:`Limiter.share_within` against a bisection on the box itself: the share c keeps
    q̈_ref + c Δq̈ and u + c Δu within the acceleration and effort limits, and any larger share
    breaks one (a stepped loop's α-rate term on a cut: bravo7's joint 2 was driven past its 9 N·m
    by it, and the arm knocked 14 mm off its circle)."""
    from pathctl.control.time_scaling import Limiter

    names = [f"j{i}" for i in range(4)]
    limits = JointLimits(
        names,
        lower=np.full(4, -3.0),
        upper=np.full(4, 3.0),
        velocity=np.full(4, 2.0),
        effort=np.array([9.0, np.inf, 30.0, 5.0]),
        acceleration=np.array([10.0, 20.0, np.inf, 15.0]),
    )
    limiter = Limiter(limits)
    rng = np.random.default_rng(7)

    def within(c, qdd, dqdd, u, du):
        y, w = qdd + c * dqdd, u + c * du
        return np.all(np.abs(y) <= limits.acceleration) and np.all(np.abs(w) <= limits.effort)

    shares = []
    for _ in range(200):
        qdd = rng.uniform(-1, 1, 4) * np.where(
            np.isfinite(limits.acceleration), 0.9 * limits.acceleration, 50.0
        )
        u = rng.uniform(-1, 1, 4) * np.where(np.isfinite(limits.effort), 0.9 * limits.effort, 50.0)
        dqdd, du = rng.normal(scale=8.0, size=4), rng.normal(scale=6.0, size=4)
        c = limiter.share_within(qdd, dqdd, u, du)
        good, bad = 0.0, 1.0
        if within(1.0, qdd, dqdd, u, du):
            good = bad = 1.0
        for _ in range(60):  # the feasible set in c is an interval from 0: bisect its end
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if within(mid, qdd, dqdd, u, du) else (good, mid)
        assert c == pytest.approx(good, abs=1e-12)
        assert within(c * (1 - 1e-12), qdd, dqdd, u, du)
        shares.append(c)
    assert 0.0 < np.mean(np.array(shares) == 1.0) < 1.0  # both cases met
    assert (
        limiter.share_within(
            np.array([10.0, 0, 0, 0]), np.array([1.0, 0, 0, 0]), np.zeros(4), np.zeros(4)
        )
        == 0.0
    )


def test_the_qps_look_ahead_bounds_speeding_up_only_and_is_met_at_its_bound():
    """:meth:`VelocityAhead.tighten` against the row it keeps: at the tightened bound a joint
    speeding up meets q̇ + H (q̇ − q̇_prev)/h = v exactly, and the bound's rate is the next
    step's bound's change over h; a joint slowing down (or moving away from that side) keeps
    the plain bound, so α = 0's references stay feasible."""
    from pathctl.control.constraints import VelocityAhead

    v = np.array([2.0, 2.0, 2.0, np.inf])
    limits = JointLimits(
        tuple("abcd"), np.full(4, -3.0), np.full(4, 3.0), v, np.full(4, np.inf), np.full(4, 9.0)
    )
    H, h = 0.01, 1e-3
    row = VelocityAhead(limits, H)
    plain = (-v, v, np.zeros(4), np.zeros(4))
    previous = np.array([1.5, -1.5, 0.0, 5.0])
    lo, hi, lo_dot, hi_dot = row.tighten(plain, previous, h)
    # a: speeding up toward +2: the bound is where the row is met with equality
    assert hi[0] + H * (hi[0] - previous[0]) / h == pytest.approx(v[0], rel=1e-12)
    assert lo[0] == -v[0]  # slowing down (even through zero) is never bounded
    # b: the mirror image
    assert lo[1] + H * (lo[1] - previous[1]) / h == pytest.approx(-v[1], rel=1e-12)
    assert hi[1] == v[1]
    # c: at rest both sides, the acceleration v/(h + H) either way
    assert hi[2] == pytest.approx(v[2] * h / (h + H)) and lo[2] == pytest.approx(-hi[2])
    # d: no limit, nothing bounded
    assert hi[3] == np.inf and lo[3] == -np.inf
    # the rate of a bound held: one more step of the same rule, over h
    nxt = row.tighten(plain, hi, h)[1]
    assert hi_dot[0] == pytest.approx((nxt[0] - hi[0]) / h, rel=1e-12)
    assert np.all(lo <= previous) and np.all(hi >= np.minimum(previous, v))
    # the plain bound stays where it is the tighter one (the position damper near a limit)
    damped = (-v, np.array([1.0, 2.0, 2.0, np.inf]), np.zeros(4), np.array([-0.5, 0, 0, 0]))
    _, hi_d, _, _ = row.tighten(damped, np.array([0.5, 0, 0, 0]), h)
    assert hi_d[0] == pytest.approx(0.5 + 1.5 * h / (h + H)) and hi_d[0] < 1.0
    previous_near = np.array([0.999, 0.0, 0.0, 0.0])
    _, hi_n, _, hi_dot_n = row.tighten(damped, previous_near, h)
    assert hi_n[0] == 1.0 and hi_dot_n[0] == -0.5


def test_the_look_aheads_fast_check_agrees_with_its_bounds():
    """:meth:`VelocityAhead.approach_within` (floats, the QP's fast path) says within exactly
    where q̇ lies inside :meth:`VelocityAhead.tighten`'s bounds from the plain limits."""
    from pathctl.control.constraints import VelocityAhead

    v = np.array([2.0, 1.0, 3.0, np.inf])
    limits = JointLimits(
        tuple("abcd"), np.full(4, -3.0), np.full(4, 3.0), v, np.full(4, np.inf), np.full(4, 9.0)
    )
    row, h = VelocityAhead(limits, 0.01), 1e-3
    rng = np.random.default_rng(11)
    agree, outcomes = [], set()
    for _ in range(2000):
        previous = rng.uniform(-1, 1, 4) * np.where(np.isfinite(v), v, 5.0)
        qd = previous + rng.normal(scale=0.05, size=4)
        lo, hi, _, _ = row.tighten((-v, v, np.zeros(4), np.zeros(4)), previous, h)
        inside = bool(np.all(qd <= hi) and np.all(qd >= lo))
        fast = row.approach_within(qd, previous, h) and bool(np.all(np.abs(qd) <= v))
        agree.append(inside == fast)
        outcomes.add(inside)
    assert all(agree) and outcomes == {True, False}


def test_a_binding_qp_sets_the_pace_in_a_bounded_number_of_evaluations():
    """A user's 250-Hz velocity loop on panda, a circle at 0.8 m/s with the velocity limits at
    half the URDF's: while the redundancy cannot keep the task, α came from 12 bisections (17
    evaluations of the cascade a step); the QP's LP gives it in at most 7, and the pace it sets
    is the bisection's (within its 2⁻¹² resolution and the LP's step back)."""
    import pinocchio as pin

    from pathctl.control.paces import ConstantPace
    from pathctl.control.time_scaling import MAX_EVALUATIONS, Search
    from pathctl.paths import Circle

    robot = Robot.load("panda")
    q = np.array(robot.describe().start)
    path = Circle(robot.position(q) + [0.05, 0.0, 0.0], 0.05)
    limits = LimitsConfig(velocity=(0.5 * robot.velocity_limits).tolist())
    follower = PathFollower(robot, path, q0=q, pace=ConstantPace(0.8), limits=limits).reset(q)
    v, dt, counts = np.zeros(robot.nv), 1 / 250, []
    limiter, cascade = follower.cascade.limiter, follower.cascade
    for k in range(300):
        cmd = follower.step(k * dt, q, v)
        if cmd.binding.startswith("velocity (no joint velocity"):
            counts.append(cmd.evaluations)
        v = cmd.qdot_ref
        q = pin.integrate(robot.model, q, dt * v)
    counts = np.array(counts)
    assert len(counts) > 50
    assert np.mean(counts <= 8) > 0.9  # 7, and the slope in α
    # the same state, α by bisection alone: the LP's α is at most 2 % below, never above it
    x = pin.difference(robot.model, robot.neutral(), q)
    kin = cascade.kinematic
    s_d, v_d, a_d = follower._desired(follower.t)  # noqa: SLF001 (the test reads the pace)
    rows = cascade.damper.rows(q)
    redundancy = cascade.redundancy.with_rows(rows)

    def at(alpha, beta=1.0):
        k_out = kin.evaluate(
            q, v, follower.s, (s_d, alpha * v_d, alpha**2 * a_d), alpha, redundancy, beta
        )
        return (k_out, *cascade.dynamic(q, v, k_out.qdot_ref, k_out.qddot_ref, follower.a_hat))

    nominals = {}

    def tracked(alpha):
        out = at(alpha)
        nominals[alpha] = cascade.redundancy.nominal
        return out

    by_lp = limiter.scale(
        tracked,
        1.0,
        x,
        Search(
            True, lambda top: cascade.redundancy.largest_scale(nominals[0.0], nominals[top], top)
        ),
        rows,
    )
    by_bisection = limiter.scale(at, 1.0, x, Search(True, None), rows)
    assert by_bisection.evaluations == MAX_EVALUATIONS
    assert by_lp.evaluations <= 7
    assert by_bisection.alpha * 0.98 <= by_lp.alpha <= by_bisection.alpha * (1 + 2.5e-4)


def test_the_largest_feasible_time_scale_is_what_a_dense_scan_finds():
    """The quadratic's largest α within every component's bounds (the limiter's closed form)
    against a scan of 20,001 values of α: the scan's largest feasible α lies within one grid
    step below it, and nothing feasible lies above it; where none is feasible, it says so."""
    from pathctl.control.time_scaling import _largest_feasible

    rng = np.random.default_rng(4)
    grid = np.linspace(0.0, 1.0, 20_001)
    for _ in range(300):
        n = int(rng.integers(1, 12))
        c0 = rng.uniform(-0.9, 0.9, n)  # within at α = 0
        c1, c2 = rng.normal(size=n), rng.normal(size=n) * rng.choice([0.0, 1.0], size=n)
        lo, hi = -np.ones(n), np.ones(n)
        hi[rng.random(n) < 0.2] = np.inf
        alpha, ok = _largest_feasible(c0, c1, c2, lo, hi, 1.0)
        y = c0[None, :] + grid[:, None] * c1[None, :] + grid[:, None] ** 2 * c2[None, :]
        feasible = np.all((y >= lo - 1e-12) & (y <= hi + 1e-12), axis=1)
        assert ok  # α = 0 is within
        largest = grid[feasible].max()
        assert alpha >= largest - 1e-12  # nothing the scan finds lies above it
        y_at = c0 + alpha * c1 + alpha**2 * c2
        assert np.all(y_at >= lo - 1e-8) and np.all(y_at <= hi + 1e-8)
        # and the interval just below it, down to the scan's point, is feasible
        assert alpha - largest < 5e-5 or not feasible[grid > alpha].any()
    # nothing feasible even at α = 0: the least excess, and False
    alpha, ok = _largest_feasible(
        np.array([2.0]), np.array([-1.0]), np.array([0.0]), -np.ones(1), np.ones(1), 0.5
    )
    assert not ok and alpha == 0.5


@pytest.mark.parametrize(
    ("key", "value"),
    [("velocity", [-1.0]), ("velocity", [0.0]), ("acceleration", [0.0]), ("effort", [-5.0])],
)
def test_a_one_element_limit_list_is_range_checked(key, value):
    """``velocity = [-1.0]``, ``[0.0]`` or ``acceleration = [0.0]`` (one number for all joints,
    as a list) ran with the arm frozen and exit 0: refused in one line, from Python (the config)
    as from a scenario, naming the key; ``[0.5]`` is one positive limit for every joint."""
    from pathctl.config import SettingError

    with pytest.raises(SettingError, match=f"{key} = .* positive"):
        LimitsConfig(**{key: value})
    with pytest.raises(PathctlError, match=rf"\[limits\] {key} = "):
        Scenario.load("default", [f"limits.{key}={value}"]).build()
    robot = Robot.load("panda")
    kept = LimitsConfig(velocity=[0.5]).joint_limits(robot)
    assert np.all(kept.velocity == 0.5)
