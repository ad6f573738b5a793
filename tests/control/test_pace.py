"""Pace profiles: consistency by finite differences, limits, rest at the end, toppra's pace."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.control.pace import ConstantPace, SCurvePace, TabulatedPace, TrapezoidPace
from pathctl.exceptions import InvalidParameterError

PACES = [
    ConstantPace(0.2, 0.3),
    TrapezoidPace(0.1, 3.0, 0.4, 0.2),
    TrapezoidPace(0.1, 0.3, 0.4, 0.2),  # too short for v_max: a triangle
    TrapezoidPace(2.0, 0.5, 0.3, 0.5, dwell=1.5, back=True),
    TabulatedPace((0.0, 0.5, 1.0, 2.0), (0.0, 0.6, 0.6, 0.0)),
    SCurvePace(TrapezoidPace(0.1, 3.0, 0.4, 0.2), jerk=0.4),
    SCurvePace(TrapezoidPace(2.0, 0.5, 0.3, 0.5, dwell=1.5, back=True), jerk=2.0),
]


@pytest.mark.parametrize("pace", PACES, ids=lambda p: type(p).__name__)
def test_profiles_are_consistent_by_finite_differences(pace):
    h = 1e-6
    horizon = getattr(pace, "duration", 10.0) + 1.0
    checked = 0
    for t in np.linspace(h, horizon, 397):
        s, v, a = pace(t)
        sp, vp, _ = pace(t + h)
        sm, vm, _ = pace(t - h)
        assert (sp - sm) / (2 * h) == pytest.approx(v, abs=1e-6)
        if abs((vp - v) - (v - vm)) < 1e-9:  # skip the instants where s̈ jumps
            assert (vp - vm) / (2 * h) == pytest.approx(a, abs=1e-5)
            checked += 1
    assert checked > 350


@pytest.mark.parametrize("pace", PACES[1:4], ids=["trapezoid", "triangle", "dwell-back"])
def test_trapezoid_limits_and_rest(pace):
    t = np.linspace(0.0, pace.duration + 2.0, 5001)
    values = np.array([pace(x) for x in t])
    assert np.abs(values[:, 1]).max() <= pace.v_max + 1e-12
    assert np.abs(values[:, 2]).max() <= pace.a_max + 1e-12
    end = pace.s_start if pace.back else pace.s_end
    assert values[-1, 0] == pytest.approx(end, abs=1e-12) and values[-1, 1] == 0.0
    assert values[0, 1] == 0.0
    lo, hi = pace.span(0.0)
    assert values[:, 0].min() >= lo - 1e-12 and values[:, 0].max() <= hi + 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("pace", PACES[5:], ids=["s-curve", "s-curve-back"])
def test_s_curve_limits_jerk_speed_and_acceleration(pace):
    base = pace.base
    t = np.linspace(0.0, pace.duration + 1.0, 20001)
    values = np.array([pace(x) for x in t])
    jerk = np.abs(np.diff(values[:, 2]) / np.diff(t))
    assert jerk.max() <= pace.jerk * (1 + 1e-9)
    assert np.abs(values[:, 1]).max() <= base.v_max + 1e-12
    assert np.abs(values[:, 2]).max() <= base.a_max + 1e-12
    end = base.s_start if base.back else base.s_end
    assert values[-1, 0] == pytest.approx(end, abs=1e-12) and values[-1, 1] == pytest.approx(0.0)
    assert pace.duration == pytest.approx(base.duration + base.a_max / pace.jerk)


def test_bad_paces():
    with pytest.raises(InvalidParameterError, match="v_max > 0"):
        TrapezoidPace(0.0, 1.0, 0.0, 1.0)
    with pytest.raises(InvalidParameterError, match="increasing s"):
        TabulatedPace((0.0, 0.0), (0.0, 1.0))
    with pytest.raises(InvalidParameterError, match="length"):
        Scenario.load(
            "default", ['pace.type="trapezoid"', "pace.v_max=0.3", "pace.a_max=0.1"]
        ).build()


@pytest.mark.slow
def test_the_arm_ends_at_rest_on_the_path():
    r = Scenario.load("rtr-helix-trapezoid").run()
    assert r.status == "completed"
    assert np.linalg.norm(r["e_xi"][-1]) < 1e-6  # on the path, at s_end
    assert np.abs(r["qdot"][-1]).max() < 1e-6  # at rest
    assert r["xi_d"][-1, 0] == pytest.approx(r["xi_d"][0, 0] + 6.0, abs=1e-12)


@pytest.mark.slow
def test_toppra_pace_respects_the_limits():
    sc = Scenario.load("rtr-helix-toppra")
    built = sc.build()
    report = built.pace_report
    assert report["maneuver_time"] < 30.0  # faster than the constant 0.2 m/s over 6 m
    # The feed-forward never asks for more than the limits (toppra's factor, to interpolation).
    assert report["peak_feedforward_ratio"] <= 0.5 * 1.02
    r = sc.run()
    limits = built.robot.effort_limits
    assert r.status == "completed"
    assert np.all(np.abs(r["u"]).max(axis=0) < limits)
    assert np.linalg.norm(r["e_xi"][-1]) < 1e-3 and np.abs(r["qdot"][-1]).max() < 1e-3


@pytest.mark.slow
def test_panda_rest_to_rest_on_a_toppra_pace():
    # the plant applies the URDF's joint damping: the law feeds it forward
    sc = Scenario.load("panda-linearc-toppra", ["simulation.duration=2.0", "control.friction=true"])
    r = sc.run()
    assert r.status == "completed"
    limits = sc.make_robot().effort_limits
    assert np.all(np.abs(r["u"]).max(axis=0) < limits)  # within the torque limits
    assert r.meta["pace"]["peak_feedforward_ratio"] <= 0.5 * 1.05
    # the digital controller: 6.0e-4 m at the end, most of it from the curvature jumps at the
    # line-arc joins, met inside a 1-ms period (1.6e-3 before the pace's acceleration was read
    # as its mean over the period and s as the projection); the idealized run: 5e-10
    assert np.linalg.norm(r["e_xi"][-1]) < 1e-3
    ideal = Scenario.load(
        "panda-linearc-toppra",
        ["simulation.duration=2.0", "control.friction=true", "simulation.loop=continuous"],
    ).run()
    assert np.linalg.norm(ideal["e_xi"][-1]) < 1e-4
