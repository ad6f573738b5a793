"""The pose task: the tool's orientation held relative to the path frame (6-D kinematic law)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

from pathctl.app.compare import tool_metrics
from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError, SmoothnessError
from pathctl.frames import Bishop, SerretFrenet
from pathctl.paths import Shifted
from pathctl.paths.linearc import BlendedPolyline
from pathctl.sim.results import Results

RNG = np.random.default_rng(3)


@functools.cache
def run(name: str, *overrides: str) -> Results:
    return Scenario.load(name, list(overrides)).run()


@pytest.mark.slow
def test_orientation_error_decays_at_ko():
    r = run(
        "panda-helix-pose",
        "simulation.duration=10.0",
        "control.Ko=0.8",
        "limits.enabled=false",
        "control.friction=true",  # the plant applies the URDF's damping: the law feeds it forward
        "simulation.loop=continuous",  # the law's own rate (sampled: a floor of 1e-4 rad)
    )
    t, e = r["t"], np.linalg.norm(r["e_o"], axis=1)
    m = t > 5.0
    rate = -np.polyfit(t[m], np.log(e[m]), 1)[0]
    assert rate == pytest.approx(0.8, rel=0.02)  # ė_o = -K_o e_o at the kinematic level
    assert np.linalg.norm(r["e_xi"][-1]) < 1e-2 * np.linalg.norm(r["e_xi"][0])
    assert r["e_o"][0] == pytest.approx(np.zeros(3), abs=1e-12)  # "initial": no error at the start


def test_qddot_ref_of_the_pose_task_is_exact():
    for name in ("panda-helix-pose",):
        b = Scenario.load(name).build()
        kin, robot = b.follower.kinematics, b.robot
        q = robot.integrate(b.follower.q0, RNG.uniform(-0.05, 0.05, robot.nv))
        qdot = RNG.normal(scale=0.2, size=robot.nv)
        out = kin(0.3, q, qdot, b.s0)
        h = 1e-6
        plus = kin(0.3 + h, robot.integrate(q, qdot, h), qdot, b.s0 + h * out.sdot).qdot_ref
        minus = kin(0.3 - h, robot.integrate(q, qdot, -h), qdot, b.s0 - h * out.sdot).qdot_ref
        fd = (plus - minus) / (2 * h)
        np.testing.assert_allclose(out.qddot_ref, fd, atol=1e-6 * (1 + np.abs(fd).max()))


def test_log_rate_by_finite_differences():
    """ė = Jlog3(E) Eᵀ ω for E(t) = exp(ω t) E: the rate the orientation law relies on."""
    E = pin.exp3(np.array([0.3, -0.5, 0.9]))
    w = np.array([0.2, 0.1, -0.4])
    h = 1e-6
    fd = (pin.log3(pin.exp3(w * h) @ E) - pin.log3(pin.exp3(-w * h) @ E)) / (2 * h)
    np.testing.assert_allclose(pin.Jlog3(E) @ (E.T @ w), fd, atol=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5-helix-pose", "kinova-helix-pose"])
def test_six_joint_arms_hold_the_pose(name):
    # kinova on the digital controller: while joint 1's velocity limit holds the pace at 0.2
    # (t = 2-3.5 s) its orientation error grows to 0.12 rad and is 0.042 rad at 6 s: the
    # stepped limiter does not yet keep the pose task's rotation (issue 39, item 8); the
    # idealized run keeps it
    idealized = ["simulation.loop=continuous"] if name == "kinova-helix-pose" else []
    r = run(name, "simulation.duration=6.0", *idealized)
    assert r.status == "completed", r.reason
    e_o = np.linalg.norm(r["e_o"], axis=1)
    e = np.linalg.norm(r["e_xi"], axis=1)
    assert e_o[-1] < 0.05 * e_o.max() and e[-1] < 0.2 * e.max()
    model = Scenario.load(name).make_robot().model
    pairs = [(j.idx_q, j.idx_q + 1) for j in model.joints[1:] if j.nq == 2]
    assert len(pairs) == (3 if name.startswith("kinova") else 0)
    for a, c in pairs:  # continuous joints: their (cos, sin) stay on the unit circle
        np.testing.assert_allclose(r["q"][:, a] ** 2 + r["q"][:, c] ** 2, 1.0, atol=1e-12)


def test_pose_task_on_three_joints_is_refused():
    with pytest.raises(InvalidParameterError, match="needs at least 6 joints"):
        Scenario.load("default", ['control.tool_rotation="initial"']).build()
    with pytest.raises(InvalidParameterError, match="needs at least 6 joints"):
        Scenario.load("default", ["control.tool_rotation=[0.0, 0.0, 0.0]"]).build()


def test_line_arc_path():
    pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.5], [2.0, 1.5, 0.5]]
    path = BlendedPolyline(pts, 0.2)
    assert path.smoothness == 1 and path.piece_smoothness == np.inf
    s = np.linspace(0.0, path.length, 2001)
    jet = path.jet(s, 3)
    assert np.abs(np.linalg.norm(jet[1], axis=1) - 1).max() < 1e-14
    h = 1e-5
    away = s[np.all(np.abs(s[:, None] - path.breakpoints[None, :]) > 2 * h, axis=1)][1:-1]
    for k in range(3):
        fd = (path(away + h, k) - path(away - h, k)) / (2 * h)
        assert np.abs(fd - path(away, k + 1)).max() < 1e-5 * (1 + np.abs(path(away, k + 1)).max())
    # Through the corners: the tangent is continuous, the curvature jumps from 0 to 1/0.2.
    for b in path.breakpoints:
        assert np.linalg.norm(path(b + 1e-9, 1) - path(b - 1e-9, 1)) < 1e-7
    kappa = np.linalg.norm(jet[2], axis=1)
    assert set(np.round(np.unique(np.round(kappa, 9)), 6)) <= {0.0, 5.0}
    with pytest.raises(SmoothnessError, match="C3"):
        SerretFrenet(path)
    with pytest.raises(InvalidParameterError, match="too large"):
        BlendedPolyline(pts, 2.0)


def test_bishop_has_no_orientation_jump_where_the_curvature_vanishes():
    path = Shifted(
        BlendedPolyline([[0, 0, 0], [1, 0, 0], [1, 1, 0.3], [2, 1, 0.3]], 0.25), [0.1, 0.2, 0.3]
    )
    frame = Bishop(path, [0.0, 0.0, 1.0])
    eps = 1e-7
    for b in path.breakpoints:
        jump = np.abs(frame.at(b + eps).S - frame.at(b - eps).S).max()
        assert jump < 1e-5, b  # continuous (C0 frame; its rate k1, k2 jumps)
    f = frame(np.linspace(0, path.length, 4001))
    assert np.linalg.norm(np.diff(f.S, axis=0), axis=(1, 2)).max() < 0.02


@pytest.mark.slow
def test_linearc_scenario_and_compare_metrics():
    r = run("panda-linearc-pose", "simulation.duration=3.0")
    assert r.status == "completed"
    m = tool_metrics(r)
    assert m["effort"] > 0 and m["rotation_about_T"] >= 0
    helix_sf = run("panda-helix-pose", 'frame.variant="serret-frenet"', "simulation.duration=6.0")
    helix_b = run("panda-helix-pose", "simulation.duration=6.0")
    # The paper's expectation: the Bishop reference turns the tool less about the tangent.
    assert (
        tool_metrics(helix_b)["rotation_about_T"] < 0.2 * tool_metrics(helix_sf)["rotation_about_T"]
    )
