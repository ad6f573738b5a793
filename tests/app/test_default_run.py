"""Which run a scenario asks for: the idealized continuous one, or the digital controller."""

from __future__ import annotations

import textwrap

import pytest

from pathctl import Scenario
from pathctl.exceptions import PathctlError


def test_a_scenario_written_from_scratch_runs_the_loop_it_names(tmp_path):
    file = tmp_path / "mine.toml"
    file.write_text(
        textwrap.dedent(
            """
            name = "mine"
            [robot]
            name = "panda"
            frame = "panda_hand_tcp"
            [path]
            a = 0.1
            b = 0.02
            offset = [0.25, 0.0, 0.45]
            [pace]
            sdot = 0.05
            [initial]
            q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
            [simulation]
            duration = 0.05
            loop = "sampled"
            """
        )
    )
    scenario = Scenario.load(file)
    assert scenario.settings.loop == "sampled" and scenario.settings.sampled
    run = scenario.run()
    assert run.meta["method"].startswith("sampled 1000 Hz")
    assert run["t"][-1] == pytest.approx(0.05)
    again = scenario.replace(simulation={"loop": "continuous"}).run()
    assert not again.meta["method"].startswith("sampled")
    assert again["t"][-1] == pytest.approx(0.05)


def test_effects_or_another_plant_need_the_digital_controller():
    assert Scenario.load("default").settings.sampled  # the default run is the digital one
    paper = Scenario.load("paper-off-bishop-sf-init")  # the paper's case, idealized
    assert paper.settings.loop == "continuous" and not paper.settings.sampled
    assert paper.replace(nonideal={"enabled": True}).settings.sampled
    assert paper.replace(plant={"engine": "mujoco"}).settings.sampled
    assert paper.replace(simulation={"loop": "sampled"}).settings.sampled
    assert Scenario.load("panda-helix-table").settings.sampled


def test_an_unknown_loop_is_refused_with_the_choices():
    with pytest.raises(PathctlError) as info:
        _ = Scenario.load("default").replace(simulation={"loop": "stepped"}).settings
    message = str(info.value)
    assert "loop" in message and "sampled" in message and "continuous" in message
    assert "\n" not in message
