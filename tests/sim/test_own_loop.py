"""One's own loop recorded as a run is: the same signals and metadata, read by plot, view and
export; the recorded state is the loop's own (checked against what the loop kept itself)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pathctl
from pathctl.exceptions import InvalidParameterError
from pathctl.sim import SIGNALS, Results
from tests.helpers import run_cli


def _loop(scenario, steps: int, every: int = 1):
    follower = scenario.follower()
    robot = follower.robot
    plant = pathctl.Robot.load(robot.urdf, robot.frame)  # the loop's own physics
    rec = scenario.recorder(follower, every=every)
    dt, q, v = 1e-3, follower.q0, np.zeros(robot.nv)
    follower.reset(q, v)
    kept = []
    for k in range(steps):
        cmd = follower.step(k * dt, q, v)
        rec.add(q, v, cmd)
        kept.append((k * dt, q.copy(), np.linalg.norm(cmd.e_xi)))
        v = v + dt * pin.aba(plant.model, plant.data, q, v, cmd.u)
        q = pin.integrate(plant.model, q, v * dt)
    return rec, kept


def test_a_loop_record_is_a_run_record(tmp_path):
    scenario = pathctl.Scenario.load("default")
    rec, kept = _loop(scenario, 1500)
    path = rec.save(tmp_path / "loop.npz")
    res = Results.load(path)
    assert set(res.arrays) >= {
        k
        for k in SIGNALS
        if k not in ("e_o", "R_tool", "omega", "contact_force", "distances", "clearance")
    }
    assert np.allclose(res["t"], [t for t, _, _ in kept])
    assert np.allclose(res["q"], [q for _, q, _ in kept])
    assert np.allclose(np.linalg.norm(res["e_xi"], axis=1), [e for *_, e in kept])
    assert res.meta["method"] == "your own loop" and res.meta["scenario_name"] == "default"
    assert res.status == "completed"
    for args in (["view", "loop.npz", "--html", "v.html"], ["plot", "loop.npz", "--out", "p"],
                 ["export", "loop.npz", "--out", "t.csv"]):  # fmt: skip
        done = run_cli(*args, cwd=tmp_path, timeout=120)
        assert done.returncode == 0, (args, done.stderr)
    assert (tmp_path / "v.html").is_file() and (tmp_path / "t.csv").is_file()


def test_a_thinned_record_and_the_loops_mistakes():
    scenario = pathctl.Scenario.load("default")
    rec, kept = _loop(scenario, 100, every=10)
    res = rec.results()
    assert len(res["t"]) == 10 and np.allclose(res["t"], [kept[k][0] for k in range(0, 100, 10)])
    assert res.meta["recording_decimated"] == 10
    last = scenario.follower()
    cmd = last.step(0.0, last.q0, np.zeros(last.robot.nv))
    with pytest.raises(InvalidParameterError, match="add the steps in time order"):
        rec.add(last.q0, np.zeros(last.robot.nv), cmd)
    with pytest.raises(InvalidParameterError, match="status must be one of completed"):
        rec.results(status="done")
    with pytest.raises(InvalidParameterError, match="nothing was recorded"):
        pathctl.LoopRecorder(last).results()
