"""The reach check: true gaps (against a global optimizer and a closed form), no false refusals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import differential_evolution

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import Circle
from pathctl.robot.reach import reach
from tests.conftest import ARM4

SHOULDER = np.array([0.0, 0.0, 0.4])  # arm4: the pitch axes meet the yaw axis here
LENGTH = 0.9  # m, shoulder to tip when stretched


def _circle_points(radius: float, n: int = 60) -> np.ndarray:
    circle = Circle([0.3, 0.0, 0.7], radius)
    return circle(np.linspace(0.0, 2 * np.pi * radius, n))


def _global_gap(robot, target) -> float:
    lo, hi = robot.position_bounds()
    result = differential_evolution(
        lambda q: np.linalg.norm(robot.position(q) - target),
        list(zip(lo, hi, strict=True)),
        seed=1,
        tol=1e-12,
        polish=True,
    )
    return float(result.fun)


def test_small_circle_is_reachable_from_a_start_near_the_limits(arm4):
    # From the shoulder near its limit, one clipped damped-least-squares IK (the former check) ends
    # on the limits 1.6 mm away; continuation plus restarts reaches every point.
    q0 = np.array([0.0, 1.55, 0.1, 0.0])
    found = reach(arm4, _circle_points(0.15), q0)
    assert found.gaps.max() < 1e-6
    assert np.all(found.q >= arm4.lower_limits) and np.all(found.q <= arm4.upper_limits)
    assert np.allclose(arm4.positions(found.q), found.points, atol=1e-6)


@pytest.mark.slow
def test_gap_is_the_true_distance(arm4):
    pts = _circle_points(0.6)
    found = reach(arm4, pts, [0.0, 0.5, 1.0, 0.5])
    worst = found.points[found.worst]
    # Closed form: the far point of the circle is beyond the stretched arm.
    closed = np.linalg.norm(worst - SHOULDER) - LENGTH
    assert found.gaps.max() == pytest.approx(closed, abs=1e-7)
    for i in (found.worst, 45, 20):  # and against a global optimizer at three points
        assert found.gaps[i] == pytest.approx(_global_gap(arm4, found.points[i]), abs=1e-6)


def test_scenario_refuses_with_the_true_gap_or_skips(tmp_path):
    cfg = {
        "robot": {"name": str(ARM4), "frame": "tip"},
        "path": {"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.6},
        "control": {"Kd": 20.0},
        "initial": {"q": [0.0, 0.5, 1.0, 0.5], "window": [0.0, 1.0]},
        "simulation": {"duration": 30.0},
    }
    with pytest.raises(InvalidParameterError, match=r"is 0\.0487 m from .*check_reach = false"):
        Scenario(cfg).build()
    cfg["simulation"]["check_reach"] = False
    Scenario(cfg).build()
    cfg["path"]["radius"] = 0.15
    cfg["initial"]["q"] = [0.0, 1.55, 0.1, 0.0]
    cfg["simulation"]["check_reach"] = True
    Scenario(cfg).build()  # refused by the former check (1.6 mm)


def test_reach_refuses_bad_points(arm4):
    with pytest.raises(InvalidParameterError, match="points"):
        reach(arm4, [[0.0, np.nan, 0.0]], arm4.neutral())
