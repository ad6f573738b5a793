"""Frames on closed paths: read lap after lap with no horizon, closed on themselves, their
invariants consistent with their derivatives (finite differences), and a 20-lap run."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.control import PathFollower
from pathctl.frames import make_frame
from pathctl.frames.base import FrameSample
from pathctl.frames.periodic import Periodic
from pathctl.paths import PATHS
from pathctl.robot import Robot
from pathctl.sim import RunConfig

CIRCLE = {"center": [1.5, 0.0, 0.3], "radius": 0.5}


@pytest.mark.parametrize("variant", ["serret-frenet", "bishop-sf-init", "bishop-arbitrary"])
def test_a_frame_on_a_circle_repeats_every_lap(variant):
    circle = PATHS.build("circle", **CIRCLE)
    frame = make_frame(variant, circle, s0=0.3)
    assert isinstance(frame, Periodic) and frame.holonomy == 0.0  # a planar curve
    P = circle.period
    assert P == pytest.approx(2 * np.pi * 0.5)
    for s in (0.31, 1.7, 3.0):
        one = np.array(frame.values_at(s))
        for lap in (-3, 1, 8, 20, 1000):
            assert np.allclose(frame.values_at(s + lap * P), one, atol=1e-9)
        exact = frame.base.at_exact(s)
        assert np.allclose(frame.at(s).S, exact.S, atol=1e-12)


def _derivative_check(frame, s: float, h: float = 1e-5) -> None:
    """dS/ds = S W and the invariants' rates, against central differences."""
    at = lambda x: FrameSample.from_values(x, frame.values_at(x))  # noqa: E731
    mid, lo, hi = at(s), at(s - h), at(s + h)
    dS = (hi.S - lo.S) / (2 * h)
    assert np.allclose(dS, mid.S @ mid.W, atol=1e-7)
    for name, rate in (("c1", "dc1"), ("c2", "dc2"), ("w", "dw")):
        fd = (getattr(hi, name) - getattr(lo, name)) / (2 * h)
        assert fd == pytest.approx(getattr(mid, rate), abs=1e-6)


def test_the_closing_twist_keeps_the_frame_equations():
    """A frame turned by ψ(s) = ψ' (s − s0) about T (what closes a Bishop frame with holonomy)
    still obeys dS/ds = S W with the rotated invariants and w + ψ'."""
    helix_like = PATHS.build("circle", **CIRCLE)
    frame = make_frame("serret-frenet", helix_like, s0=0.0)
    frame.twist = 0.37  # rad/m: as if the base frame had turned by −0.37 P over a lap
    for s in (0.2, 1.1, 2.9):
        _derivative_check(frame, s)
    start = FrameSample.from_values(0.0, frame.values_at(0.0))
    end = FrameSample.from_values(0.0, frame.values_at(frame.period - 1e-12))
    turn = np.arctan2(end.M1 @ start.M2, end.M1 @ start.M1)
    assert turn == pytest.approx(
        0.37 * frame.period - 2 * np.pi * round(0.37 * frame.period / (2 * np.pi)), abs=1e-9
    )


@pytest.mark.slow
def test_twenty_laps_of_a_circle_end_without_an_error():
    """On main a PathFollower given its frame by name died after 8 laps: "s = 5.00000634 m lies
    outside the span [-2, 5] m"."""
    from pathctl.sim import simulate

    robot = Robot.load("rtr")
    circle = PATHS.build("circle", **CIRCLE)
    q0 = np.array([0.2, 0.3, 0.5])  # near r(0) = (2.0, 0.0, 0.3), off the singular q3 = 0
    follower = PathFollower(robot, circle, "bishop-sf-init", q0=q0, limits=None)
    laps = 20
    duration = laps * circle.period / 0.2  # the default pace, 0.2 m/s
    run = simulate(follower, RunConfig(duration=duration, output_rate=10.0))
    assert run.status == "completed", run.reason
    assert run["s"][-1] > laps * circle.period
    assert np.linalg.norm(run["e_xi"][-1]) < 1e-8


def test_a_closed_point_list_is_a_periodic_spline_without_a_seam():
    """On main the last-equals-first list was an open spline with a kink at the seam."""
    from pathctl.paths.splines import WaypointSpline

    t = np.linspace(0.0, 2 * np.pi, 13)
    pts = np.column_stack([0.3 * np.cos(t), 0.2 * np.sin(t), 0.02 * np.sin(2 * t)])
    pts[-1] = pts[0]
    for degree in (3, 5):
        spline = WaypointSpline(pts, degree)
        L = spline.period
        assert L is not None and spline.s_min == -np.inf
        h = 1e-6
        before, after = spline.jet(np.array([L - h]), 2)[:, 0], spline.jet(np.array([h]), 2)[:, 0]
        assert np.linalg.norm(before[1] - after[1]) < 10 * h * np.linalg.norm(after[2]) + 1e-9
        assert np.linalg.norm(before[2] - after[2]) < 1e-3  # curvature continuous across it
        assert spline.continuity()[0][:2] == (0.0, 2)  # the seam is a G2 join
        assert np.allclose(spline(np.array([0.37 + 20 * L])), spline(np.array([0.37])), atol=1e-12)


@pytest.mark.slow
def test_three_laps_of_a_closed_csv_track_at_rest_to_rest():
    from pathctl.app.scenario import Scenario

    run = Scenario.load("rtr-track-laps").run()
    assert run.status == "completed", run.reason
    lap = Scenario.load("rtr-track-laps").make_curve().period
    # the digital controller: errors of first order in its 1-ms period (4.0e-4 m at the most,
    # 5e-5 m at the end)
    assert run["s"][-1] == pytest.approx(3 * lap, abs=1e-4)
    assert np.abs(run["sdot"][-1]) < 1e-4  # at rest after the third lap
    assert np.linalg.norm(run["e_xi"], axis=1).max() < 5e-4


def test_laps_need_a_closed_path():
    from pathctl.app.scenario import Scenario
    from pathctl.exceptions import InvalidParameterError

    over = ['pace.type="trapezoid"', "pace.laps=2", "pace.v_max=0.2", "pace.a_max=0.2"]
    with pytest.raises(InvalidParameterError, match="laps = 2 is for a closed path"):
        Scenario.load("rtr-line-bishop", over).build()
