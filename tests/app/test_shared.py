"""Runs in one process share their robot, path, frame and reach verdict (``pathctl.app.shared``):
the same objects are reused, an edited file is read again, and a run computes exactly what it would
alone."""

from __future__ import annotations

import shutil

import numpy as np

from pathctl.app import shared
from pathctl.app.build import build
from pathctl.app.scenario import Scenario
from tests.conftest import ARM4

NOISY = ["nonideal.enabled=true", "simulation.duration=1.0", "nonideal.noise_q=1e-3"]


def test_a_run_after_others_computes_what_it_computes_alone():
    shared.clear()
    alone = Scenario.load("default", NOISY).run()
    Scenario.load("default", [*NOISY, "control.Kk=1.0"]).run()  # warms every shared object
    again = Scenario.load("default", NOISY).run()
    assert alone.arrays.keys() == again.arrays.keys()
    for key, values in alone.arrays.items():
        assert np.array_equal(values, again[key], equal_nan=True), key


def test_builds_of_one_arm_and_path_share_them_and_an_edited_urdf_is_read_again(tmp_path):
    shared.clear()
    first = build(Scenario.load("default", ["control.Kk=0.4"]))
    second = build(Scenario.load("default", ["control.Kk=0.6"]))
    assert second.robot is first.robot and second.curve is first.curve
    assert second.frame is first.frame
    assert second.follower is not first.follower
    other = build(Scenario.load("default", ["path.a=1.1"]))
    assert other.curve is not first.curve and other.robot is first.robot

    urdf = tmp_path / "arm4.urdf"
    shutil.copy(ARM4, urdf)
    settings = {"robot": {"name": str(urdf), "frame": "tip"}}
    before = shared.shared("robot", shared.key_of(settings), lambda: object())
    assert shared.shared("robot", shared.key_of(settings), lambda: object()) is before
    urdf.write_text(urdf.read_text().replace('<mass value="0.5"/>', '<mass value="0.75"/>'))
    assert shared.shared("robot", shared.key_of(settings), lambda: object()) is not before
