"""Starting where users start: on an open path's first point, at rest, from a pace that starts
there; the virtual object waits at an end instead of leaving the path's domain."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.app.scenario import Scenario

#: The RTR on its straight line (domain [0, 4] m), placed at rest on r(s0), rest-to-rest.
TRAPEZOID = [
    "initial.place=true",
    'pace.type="trapezoid"',
    "pace.length=3.0",
    "pace.v_max=0.4",
    "pace.a_max=0.2",
    "simulation.duration=12.0",
]


@pytest.mark.slow
@pytest.mark.parametrize("s0", ["0.0", "1e-9"])
def test_a_rest_to_rest_run_from_the_first_point_completes(s0):
    """On main this stopped at t = 8.5 ms: "s = -7.3e-08 m lies outside the domain [0, 4] m"."""
    # the digital controller (the default run) and the idealized continuous one
    for loop, error, end in (("sampled", 5e-4, 1e-4), ("continuous", 1e-8, 1e-6)):
        over = [f"initial.start={s0}", *TRAPEZOID, f"simulation.loop={loop}"]
        run = Scenario.load("rtr-line-bishop", over).run()
        assert run.status == "completed", run.reason
        assert run["s"].min() >= 0.0
        # sampled: the torque held over 1 ms leaves a velocity error of first order in the
        # period (2.8e-4 rad/s at 1 kHz, 7e-5 at 4 kHz), 9.8e-5 m at the end
        assert np.linalg.norm(run["e_xi"][-1]) < error
        assert np.abs(run["d"][:, 0]).max() < 1e-9  # the orthogonality is kept at the end too
        assert run["s"][-1] == pytest.approx(3.0, abs=end)  # 3 m of path, at rest


def test_a_constant_pace_from_the_first_point_completes():
    over = ["initial.place=true", "initial.start=0.0", "pace.sdot=0.2", "simulation.duration=6"]
    run = Scenario.load("rtr-line-bishop", over).run()
    assert run.status == "completed", run.reason
    e = np.linalg.norm(run["e_xi"], axis=1)  # the pace jumps to 0.2 m/s: the arm catches up
    assert e[-1] < 0.2 * e.max() and run["s"].min() >= 0.0


def test_a_stepped_loop_from_the_first_point_keeps_s_on_the_path():
    follower = Scenario.load("rtr-line-bishop", ["initial.start=0.0", *TRAPEZOID]).follower()
    robot = follower.robot
    q, v = follower.reset_state
    dt = 1e-3
    for k in range(2000):
        cmd = follower.step(k * dt, q, v)
        q, v = robot.integrate(q, cmd.qdot_ref * dt), cmd.qdot_ref
        assert cmd.s >= -1e-12
    assert np.linalg.norm(cmd.e_xi) < 1e-3  # forward Euler at 1 kHz while the pace accelerates


def test_the_shipped_scenarios_start_on_the_first_point():
    for name in ("panda-linearc-toppra",):
        assert Scenario.load(name)["initial"]["start"] == 0.0
