"""A run's status tells the truth: a loop that runs away ends as "diverged" at the first sign, a
pace held at rest ends as "stalled" with what holds it, and neither says "completed"."""

from __future__ import annotations

import numpy as np
import pytest

import pathctl
from pathctl.control import KinematicConfig
from pathctl.exceptions import DivergedError, InvalidParameterError
from pathctl.sim.lost import OffPath, PathWatch
from pathctl.sim.stall import Stalled, StallWatch
from pathctl.sim.summary_text import summary_text


@pytest.fixture(scope="module")
def default():
    return pathctl.Scenario.load("default")


def test_a_diverging_users_loop_is_stopped_at_the_first_sign(default):
    """A velocity loop at 1 kHz with Kk = 3000 1/s (Kk T = 3: the sampled error grows): the
    follower refuses to go on after the first wild step, naming the divergence, not a frame's
    span (which is where the virtual object used to end up, at s = 485 m)."""
    robot = default.make_robot()
    follower = pathctl.PathFollower(
        robot,
        default.make_curve(),
        kinematic=KinematicConfig(Kk=3000.0),
        q0=default.settings.posture.q,
        limits=None,
    ).reset()
    q, v = follower.reset_state
    with pytest.raises(DivergedError, match="the loop diverged at t = 0.001 s") as caught:
        for k in range(1000):
            cmd = follower.step(k * 1e-3, q, v)
            q, v = robot.integrate(q, cmd.qdot_ref * 1e-3), cmd.qdot_ref
    assert k == 1 and "span" not in str(caught.value)
    assert caught.value.status == "diverged"


class SignFlipped(pathctl.PinocchioPlant):
    """A user's plant wired with the torque's sign the wrong way round."""

    def apply(self, u):
        super().apply(-np.asarray(u))


def test_a_run_that_diverges_ends_as_diverged_and_keeps_its_record(default):
    follower = default.follower()
    run = pathctl.RunConfig(duration=5.0, path_tolerance=0.0)  # the runaway bound alone
    results = pathctl.simulate_sampled(
        follower, pathctl.NonIdeal(), SignFlipped(follower.robot), run
    )
    assert results.status == "diverged", results.reason
    assert "the loop diverged" in results.reason
    assert 0.0 < results["t"][-1] < 1.0 and len(results["t"]) > 2  # what it computed is kept
    assert summary_text(results).startswith("status            diverged")
    # with the path watch on (the default) the same run ends earlier, as off the path
    watched = pathctl.simulate_sampled(
        follower, pathctl.NonIdeal(), SignFlipped(follower.robot), run.replace(path_tolerance=0.02)
    )
    assert watched.status == "off-path" and watched["t"][-1] < results["t"][-1]


def test_runaway_is_a_checked_setting():
    with pytest.raises(InvalidParameterError, match="runaway"):
        pathctl.FollowerConfig(runaway=0.5)


@pytest.fixture(scope="module")
def rtr_before_a_post(default):
    """The paper's RTR on its helix, a 5-cm ball on the path 1 m ahead of the start: a 3-joint arm
    has no null space to pass it by, so the pace must stop at the margin."""
    follower = default.follower()
    robot, path, q = follower.robot, follower.path, follower.q0
    centre = path(np.array([follower.s0 + 1.0]))[0]
    post = pathctl.Obstacle(name="post", shape="sphere", size=0.05, position=centre.tolist())
    world = pathctl.Collisions(robot, [post])
    assert world.closest(q).distance > world.config.influence  # far from it at the start
    return robot, q, world, path


@pytest.mark.parametrize("loop", ["continuous", "sampled"])
def test_an_arm_held_at_its_margin_ends_as_stalled_naming_the_pair(rtr_before_a_post, loop):
    """A run whose pace is held at the margin used to go on for its whole duration and say
    "completed"; it ends as stalled, naming the pair, its distance and the margin."""
    robot, q, world, path = rtr_before_a_post
    follower = pathctl.PathFollower(robot, path, q0=q, collisions=world).reset(q)
    run = pathctl.RunConfig(duration=12.0, stall_time=1.0)
    if loop == "continuous":
        results = pathctl.simulate(follower, run)
    else:
        results = pathctl.simulate_sampled(
            follower, pathctl.NonIdeal(), pathctl.PinocchioPlant(robot), run
        )
    assert results.status == "stalled", results.reason
    assert "the pair link3/2 – post at 20 mm (margin 20 mm)" in results.reason
    assert "for 1 s" in results.reason
    held_at = float(results.reason.split("(s = ")[1].split(" m)")[0])
    assert 0.85 < held_at < 0.95  # the margin, about 0.1 m before the 1-m post
    assert 5.0 < results["t"][-1] < 7.0  # it stops there, not at the duration
    # the correction toward the path never takes the arm into the margin
    assert results["clearance"].min() > 0.02 - 2e-4
    text = summary_text(results)
    assert "slowed to" in text and "e-1" not in text.split("slowed to")[1][:20]


def test_the_watch_names_a_joint_at_its_limit_and_forgets_a_pace_that_recovers(default):
    follower = default.follower()
    run = pathctl.RunConfig(stall_time=1.0)
    watch = StallWatch(follower, run)
    q = follower.reset_state[0]
    name = follower.limits.names[2]
    watch.update(0.0, 0.1, 0.0, f"position {name}", q)
    watch.update(0.9, 0.1, 1e-4, f"position {name}", q)
    watch.update(1.0, 0.1, 0.5, "", q)  # the pace came back: the clock starts again
    watch.update(1.5, 0.1, 0.0, f"position {name}", q)
    with pytest.raises(Stalled, match=f"from t = 1.5 s .* joint {name} at its position limit"):
        watch.update(2.5, 0.1, 0.0, f"position {name}", q)
    never = StallWatch(follower, pathctl.RunConfig(stall_time=0.0))
    never.update(0.0, 0.1, 0.0, "saturated", q)
    never.update(100.0, 0.1, 0.0, "saturated", q)  # stall_time = 0: never stalls


def test_a_gain_no_integrator_can_follow_is_refused_before_integrating(default):
    """Kk = 1e9 once ran a minute of wall time, then failed with the integrator's message."""
    follower = default.replace(control={"Kk": 1e9}).follower()
    with pytest.raises(InvalidParameterError, match="the kinematic gain Kk makes the loop conv"):
        pathctl.simulate(follower, pathctl.RunConfig(duration=1.0))
    pathctl.simulate(default.follower(), pathctl.RunConfig(duration=0.05))  # the default passes


def test_an_integrator_stuck_at_one_instant_is_stopped_after_the_floor():
    """The work cap counts the last simulated second too: 5 s of a run within its budget, then an
    integrator that no longer advances (a law switching on and off at one instant) is over budget
    after the 20,000-evaluation floor, not after max_rate x 5 s = 2.5 million."""
    from pathctl.sim.continuous import StiffnessGuard

    guard = StiffnessGuard(None, max_rate=500_000.0)
    for k in range(1, 51):  # 0.1 s per step, 2000 evaluations each: 20,000 per simulated second
        assert not guard.over_budget(0.1 * k, 2000 * k)
    assert not guard.over_budget(5.0 + 1e-6, 100_000 + 15_000)
    assert guard.over_budget(5.0 + 2e-6, 100_000 + 25_000)
    assert not StiffnessGuard(None, max_rate=500_000.0).over_budget(5.0, 125_000)  # spread out


# -- an arm that leaves its path ----------------------------------------------------------------


def _xarm7_circle(tmp_path, extra=""):
    """A user's first scenario on xarm7: a 4-cm circle 2.4 mm from the card's start."""
    xarm = pathctl.Robot.load("xarm7")
    p0 = xarm.position(np.array(xarm.describe().start))
    centre = (p0 + np.array([-0.02, 0.01, 0.0])).tolist()
    path = tmp_path / "xarm7.toml"
    path.write_text(
        f'[robot]\nname = "xarm7"\n[path]\ntype = "circle"\nradius = 0.02\ncenter = {centre}\n'
        f"[simulation]\nduration = 2.0\npath_tolerance = 0.005\n{extra}"
    )
    return pathctl.Scenario.load(path)


def test_an_arm_that_leaves_its_path_ends_as_off_path_with_its_cause(tmp_path):
    """xarm7's URDF declares 10 N·m·s/rad of joint damping and 1 N·m of friction; a plant that
    applies them under a law that does not compensate them makes the arm lag (2-3 cm off its
    circle), and such a run once ended "completed". With a 5-mm process tolerance it ends
    off-path at the first sign, its record kept; compensated (friction = true, along the
    reference), the same arm keeps within it, and so does the default (neither models it)."""
    rough = "[plant]\nfriction = true\n"
    lagging = _xarm7_circle(tmp_path, rough).run()
    assert lagging.status == "off-path"
    assert "friction" in lagging.reason and "beyond 5 x path_tolerance = 5 mm" in lagging.reason
    d = np.linalg.norm(lagging["d"], axis=1)
    assert d[-1] > 0.025 and d[:-1].max() <= 0.025  # it stopped at the first sign
    assert lagging["t"][-1] < 1.9
    kept = _xarm7_circle(tmp_path, rough + "[control]\nfriction = true\n").run()
    assert kept.status == "completed", kept.reason
    assert np.linalg.norm(kept["d"], axis=1).max() < 0.005
    default = _xarm7_circle(tmp_path).run()
    assert default.status == "completed", default.reason
    settled = default["t"] > 0.5
    assert np.linalg.norm(default["d"][settled], axis=1).max() < 1e-3


def test_the_path_watch_spares_a_run_that_converges_from_far_off(default):
    follower = default.follower()
    watch = PathWatch(follower, pathctl.RunConfig())
    for t, dist in enumerate((0.08, 0.05, 0.01, 1e-4)):  # starts 8 cm off and converges
        watch.update(float(t), 0.1, np.array([0.0, dist, 0.0]))
    strays = PathWatch(follower, pathctl.RunConfig(path_tolerance=0.01))
    strays.update(0.0, 0.1, np.array([0.0, 0.002, 0.0]))
    strays.update(1.0, 0.1, np.array([0.0, 0.0, 0.0499]))  # a transient, 5 x the tolerance
    strays.update(2.0, 0.1, np.array([0.0, 0.0, 0.0099]), last=True)  # and it came back
    with pytest.raises(OffPath, match=r"at t = 2 s .* 50.1 mm from it, beyond 5 x path_tol"):
        strays.update(2.0, 0.1, np.array([0.0, 0.0501, 0.0]))
    with pytest.raises(OffPath, match=r"10.5 mm from it, beyond path_tolerance = 10 mm .* end"):
        strays.update(3.0, 0.1, np.array([0.0, 0.0105, 0.0]), last=True)
    never = PathWatch(follower, pathctl.RunConfig(path_tolerance=0.0))
    never.update(0.0, 0.1, np.zeros(3))
    never.update(1.0, 0.1, np.array([1.0, 0.0, 0.0]))
    with pytest.raises(InvalidParameterError, match="path_tolerance"):
        pathctl.RunConfig(path_tolerance=-1.0)
