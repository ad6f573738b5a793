"""A tool's centre point on the arm: where it is (the mounting frame's pose times the offset,
composed by hand), its Jacobian (finite differences), and a run guided by it end to end (the
recorded guidance point is the tool's, view and export read the run)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.robot import Robot, ToolConfig, load_robot, mounted
from tests.conftest import ARM4
from tests.helpers import assert_bad_input, run_cli, write_scenario


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """Rz(y) Ry(p) Rx(r), written out (independent of pinocchio's rpyToMatrix)."""
    cx, sx, cy, sy, cz, sz = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


@pytest.mark.parametrize("name", ["panda", "ur10", "z1"])
def test_the_tool_point_is_the_frames_pose_times_the_offset(name):
    arm = load_robot(name)
    offset, rpy = np.array([0.03, -0.02, 0.22]), (0.1, -0.4, 0.7)
    torch = arm.with_tool(offset=list(offset), rpy=list(rpy))
    assert torch.frame == "tool" and torch.nq == arm.nq and arm.frame != "tool"
    rng = np.random.default_rng(1)
    lo, hi = arm.position_bounds()
    for _ in range(5):
        q = rng.uniform(np.maximum(lo, -2.5), np.minimum(hi, 2.5))
        flange = arm.placement(q)
        want = flange.rotation @ offset + flange.translation
        assert np.allclose(torch.position(q), want, atol=1e-12)
        assert np.allclose(torch.placement(q).rotation, flange.rotation @ _rpy(*rpy), atol=1e-12)
        J = torch.jacobian(q)
        h = 1e-6
        fd = np.column_stack(
            [
                (torch.position(q + h * e) - torch.position(q - h * e)) / (2 * h)
                for e in np.eye(arm.nv)
            ]
        )
        assert np.allclose(J, fd, atol=1e-7)


def test_a_tool_on_another_frame_and_the_errors_are_one_line():
    arm = Robot.from_urdf(ARM4, "tip")
    on_hand = mounted(arm, ToolConfig(offset=[0.0, 0.0, 0.15], frame="hand"))
    q = np.array([0.2, 0.5, 1.0, 0.3])
    # the tip sits 0.15 m along the hand link: a tool 0.15 m out on the hand is the tip
    assert np.allclose(on_hand.position(q), arm.position(q), atol=1e-12)
    assert mounted(arm, ToolConfig()) is arm  # the defaults are no tool
    with pytest.raises(UnknownNameError, match="no_such"):
        mounted(arm, ToolConfig(frame="no_such"))
    with pytest.raises(InvalidParameterError, match="is a frame of arm4 already"):
        mounted(arm, ToolConfig(offset=[0, 0, 0.1], name="hand"))
    with pytest.raises(InvalidParameterError, match=r"220 m from its frame.*\(m, not mm\?\)"):
        ToolConfig(offset=[0, 0, 220])


def test_a_run_is_guided_by_the_tool_and_viewed_and_exported(tmp_path):
    (tmp_path / "arm.urdf").write_text(ARM4.read_text())
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "hand"},
        tool={"offset": [0.0, 0.0, 0.15]},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.5, 1.0, 0.5]},
        simulation={"duration": 0.5},
    )
    done = run_cli("run", "s.toml", "--out", "out", "--no-plots", "--no-html", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    from pathctl.sim import Results

    res = Results.load(tmp_path / "out" / "results.npz")
    assert res.meta["guidance_frame"] == "tool"
    tip = Robot.from_urdf(tmp_path / "arm.urdf", "tip")  # the tool is where the tip is
    assert np.allclose(res["p"], tip.positions(res["q"]), atol=1e-9)
    assert run_cli("view", "out/results.npz", "--html", "v.html", cwd=tmp_path).returncode == 0
    assert run_cli("export", "out/results.npz", "--out", "t.csv", cwd=tmp_path).returncode == 0
    write_scenario(tmp_path / "bad.toml", robot={"name": "arm.urdf"}, tool={"offset": [0.0, 0.1]})
    assert_bad_input(run_cli("run", "bad.toml", cwd=tmp_path), "[tool] offset")
