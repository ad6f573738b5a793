"""Scenarios: each kind declares its keys (a helix refuses radius), required keys are named,
extends and overrides that change a kind drop the old kind's keys, a file in another folder
works, and a registered kind is usable by name."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import pathctl
from pathctl.app.scenario import Scenario, scenario_names
from pathctl.app.schema import SECTIONS
from pathctl.config import REQUIRED, Config, setting
from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.paths import PATHS, Line


def test_a_helix_refuses_a_circle_key():
    with pytest.raises(
        InvalidParameterError,
        match=r"\[path\] radius is a setting of type = 'circle', not of 'helix'; valid here: type,"
        " offset, a, b",
    ):
        Scenario.load("default", ["path.radius=0.5"])


def test_a_required_key_is_named_with_its_meaning():
    with pytest.raises(
        InvalidParameterError, match=r"a line path needs \[path\] direction \(direction: its dir"
    ):
        Scenario.load("default", ['path.type="line"', "path.origin=[1.0, 0.0, 0.0]"])
    with pytest.raises(InvalidParameterError, match=r"^a line path needs direction \(direction"):
        pathctl.make_path("line", origin=[1.0, 0.0, 0.0])  # the same words from Python


def test_an_override_that_changes_the_kind_drops_the_old_kinds_keys():
    cfg = Scenario.load(
        "default", ['path.type="circle"', "path.center=[0, 0, 0.5]", "path.radius=1.5"]
    ).config["path"]
    assert "a" not in cfg and "b" not in cfg and cfg["radius"] == 1.5
    assert cfg["normal"] == [0.0, 0.0, 1.0]  # the circle's own key, completed with its default


def test_a_scenario_in_another_folder_extends_a_shipped_one(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(
        'extends = "default"\n[path]\ntype = "line"\norigin = [1.2, -1.0, 0.3]\n'
        'direction = [0, 1, 0]\n[frame]\nvariant = "bishop-arbitrary"\n'
        "n1_0 = [0, 0, 1]\n[simulation]\nduration = 2.0\n"
    )
    sc = Scenario.load(path)
    assert sc.name == "mine" and "a" not in sc["path"]
    built = sc.build()
    assert isinstance(built.curve, Line)
    r = sc.run()
    assert r.status == "completed" and r["t"][-1] == pytest.approx(2.0)


def test_every_shipped_scenario_loads_and_every_key_is_documented():
    for name in scenario_names():
        Scenario.load(name)
    for section in SECTIONS.values():
        assert all(key.doc for key in section.fixed())
        for kind in section.registry or ():
            assert kind.doc and all(k.doc for k in kind.config.settings())


def test_a_registered_path_kind_is_usable_by_name():
    @dataclass(frozen=True)
    class Vertical(Config):
        what = "a vertical line"
        x: float = setting(REQUIRED, unit="m", doc="its x")
        y: float = setting(0.0, unit="m", doc="its y")

    @PATHS.register("test-vertical", "a vertical line", Vertical)
    def _vertical(c):
        return Line([c.x, c.y, 0.0], [0.0, 0.0, 1.0])

    try:
        sc = Scenario.load("default", ['path.type="test-vertical"', "path.x=1.5"])
        curve = sc.make_curve()
        np.testing.assert_allclose(curve(0.3), [1.5, 0.0, 0.3])
        with pytest.raises(UnknownNameError, match="test-vertical"):
            Scenario.load("default", ['path.type="nope"'])
    finally:
        del PATHS.kinds["test-vertical"]
