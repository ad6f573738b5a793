"""The summary's advice fits the settings it sees: no 'try Kd = "auto"' when Kd is auto, no 'set
k_limits' when it is set."""

from __future__ import annotations

import pytest

from pathctl.app.scenario import Scenario
from pathctl.sim.results import Results
from pathctl.sim.summary_text import summary_text


@pytest.fixture(scope="module")
def run():
    return Scenario.load("default", ["simulation.duration=1.0"]).run()


def _with(run: Results, **meta) -> str:
    return summary_text(Results(run.arrays, {**run.meta, **meta}))


def test_the_stiffness_hint_fits_the_damping_rule(run):
    switch = {"t": 0.5, "why": "12000 right-hand sides per second"}
    assert run.meta["Kd_rule"] == "given"  # the default scenario's Kd = 100
    given = _with(run, method_switch=switch)
    assert 'try Kd = "auto"' in given
    auto = _with(run, method_switch=switch, Kd_rule="auto")
    assert 'try Kd = "auto"' not in auto and "lower them" in auto
    auto_run = Scenario.load("default", ["simulation.duration=0.1", 'control.Kd="auto"']).run()
    assert auto_run.meta["Kd_rule"] == "auto"


def test_the_joint_limit_hint_fits_the_barrier(run):
    tight = [["q1", 0, -1e-6, 1e-6]]  # q1 moves: the record leaves this limit
    off = _with(run, position_limits=tight, k_limits=0.0)
    assert "EXCEEDED" in off and "set k_limits" in off
    on = _with(run, position_limits=tight, k_limits=0.5)
    assert "set k_limits" not in on and "raise k_limits (now 0.5)" in on
