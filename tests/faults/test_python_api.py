"""The Python API under misuse: a follower shared between threads, bad arguments, an absurd
recording rate.

From the third fault pass; each case runs what a user runs (the installed CLI, or pathctl's
functions) and checks what is left behind.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError, PathctlError
from pathctl.robot import Robot
from pathctl.sim import IntegratorConfig, RunConfig, simulate

# -- 9. the Python API -----------------------------------------------------------------------


class _GatePace:
    """A constant pace whose evaluation waits at a gate when it is armed (to hold one thread
    inside a step while another calls)."""

    def __init__(self) -> None:
        self.armed, self.inside, self.release = False, threading.Event(), threading.Event()

    def __call__(self, t: float) -> tuple[float, float, float]:
        if self.armed:
            self.inside.set()
            self.release.wait(10)
        return 0.1 * t, 0.1, 0.0

    def span(self, duration: float) -> tuple[float, float]:
        return (0.0, 0.1 * duration)

    def starting_at(self, s0: float) -> _GatePace:
        return self


def test_a_follower_refuses_a_second_thread_mid_step():
    from pathctl import PathFollower
    from pathctl.paths import Helix

    pace = _GatePace()
    follower = PathFollower(Robot.load("rtr"), Helix(1.0, 0.1), pace=pace, q0=[0.0, -0.8, 1.8])
    follower.reset()
    q, v = follower.q0, np.zeros(3)
    follower.step(0.0, q, v)
    pace.armed = True
    worker = threading.Thread(target=follower.step, args=(0.01, q, v))
    worker.start()
    assert pace.inside.wait(10)
    with pytest.raises(PathctlError, match="another thread"):
        follower.step(0.02, q, v)
    pace.release.set()
    worker.join(10)
    pace.armed = False
    assert follower.step(0.03, q, v).t == 0.03  # usable again once the first call is done


def test_bad_arguments_from_python_are_clear_errors():
    follower = Scenario.load("default").follower()
    follower.reset()
    q = follower.q0
    with pytest.raises(PathctlError, match="real numbers"):
        follower.step(0.0, q + 1j, np.zeros(3))
    with pytest.raises(PathctlError, match="t must be a finite time"):
        follower.step(None, q, np.zeros(3))
    for make, what in (
        (lambda: IntegratorConfig(rtol=-1), "rtol"),
        (lambda: IntegratorConfig(atol=0.0), "atol"),
        (lambda: RunConfig(duration=1e300), "duration"),
        (lambda: IntegratorConfig(method="Euler"), "method"),
    ):
        with pytest.raises(PathctlError, match=what):
            make()
    with pytest.raises(PathctlError, match="RunConfig or None"):
        simulate(follower, {"duration": 1.0})


def test_an_absurd_recording_rate_is_thinned_at_the_source():
    follower = Scenario.load("default").follower()
    res = simulate(follower, RunConfig(duration=0.2, output_rate=1e12, max_records=1000))
    assert res.status == "completed" and len(res["t"]) <= 1001
    assert res.meta["recording_decimated"] >= 2**20
    ref = simulate(follower, RunConfig(duration=0.2))
    np.testing.assert_allclose(res["q"][-1], ref["q"][-1], atol=1e-9)


def test_a_dict_scenario_extends_as_a_file_does(tmp_path, monkeypatch):
    """Scenario({"extends": "panda-helix", ...}) was completed from the defaults, its extends
    passed over: an RTR arm where the user asked for a panda, and no word."""
    from pathctl.app.scenario import Scenario

    (tmp_path / "s.toml").write_text(
        'name = "s"\nextends = "panda-helix"\n[simulation]\nduration = 2.0\n'
    )
    monkeypatch.chdir(tmp_path)
    given = Scenario({"name": "s", "extends": "panda-helix", "simulation": {"duration": 2.0}})
    assert given.config == Scenario.load(tmp_path / "s.toml").config
    assert given.settings.robot.name == "panda"
    with pytest.raises(InvalidParameterError, match="extends = 5 must name a shipped scenario"):
        Scenario({"extends": 5})
