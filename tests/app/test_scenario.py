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
from tests.helpers import write_scenario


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
    write_scenario(
        path,
        extends="default",
        path={"type": "line", "origin": [1.2, -1.0, 0.3], "direction": [0, 1, 0]},
        frame={"variant": "bishop-arbitrary", "n1_0": [0, 0, 1]},
        simulation={"duration": 2.0},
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


def test_an_old_key_name_still_works_with_a_warning():
    from pathctl.app.schema import RenamedKeyWarning

    with pytest.warns(RenamedKeyWarning, match=r"\[initial\] s is now \[initial\] start"):
        sc = Scenario.load("default", ["initial.s=0.5"])  # over a file that gives start
    assert sc["initial"]["start"] == 0.5 and "s" not in sc["initial"]


def test_python_and_toml_users_get_the_same_defaults_and_the_same_errors():
    from pathctl.control import FollowerConfig, KinematicConfig

    robot = pathctl.Robot.load("rtr")
    follower = pathctl.PathFollower(robot, pathctl.Helix())
    from pathctl.app.schema import complete

    empty = complete({})  # a scenario that sets nothing: every default
    for name, value in follower.kinematic.config.as_dict().items():
        assert empty["control"][name] == value
    assert empty["control"]["Kd"] == "auto" and empty["control"]["bandwidth"] == 20.0
    assert empty["initial"]["start"] == follower.config.start == "projection"
    assert empty["plant"]["engine"] == "pinocchio"
    assert follower.config == FollowerConfig() and follower.kinematic.config == KinematicConfig()
    with pytest.raises(InvalidParameterError) as from_file:
        Scenario.load("default", ["control.Kk=-1"])
    with pytest.raises(InvalidParameterError) as from_python:
        KinematicConfig(Kk=-1)
    assert str(from_file.value) == "[control] " + str(from_python.value)
    with pytest.raises(InvalidParameterError) as from_file:
        Scenario.load("default", ['control.Kd="fast"'])
    with pytest.raises(InvalidParameterError) as from_python:
        pathctl.ComputedTorqueConfig(Kd="fast")
    assert str(from_file.value) == "[control] " + str(from_python.value)
    # Kd = "auto" works from Python too (it was a raw ValueError)
    auto = pathctl.PathFollower(robot, pathctl.Helix(), dynamic=pathctl.ComputedTorqueConfig())
    assert auto.dynamic.Kd.shape == (3, 3)


def test_no_shipped_scenario_restates_a_default():
    """Each default lives once, in its config: a shipped scenario writes only what departs from it
    (or from the scenario it extends)."""
    import tomllib

    from pathctl.app.scenario import SCENARIO_DIR, _read
    from pathctl.app.schema import SECTIONS

    restated = []
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        raw = tomllib.loads(path.read_text())
        chosen = _read(path)
        parent = _read(raw["extends"]) if "extends" in raw else {}
        for name, table in raw.items():
            if name not in SECTIONS or not isinstance(table, dict):
                continue
            section = SECTIONS[name]
            defaults = {s.name: s.default for s in section.fixed()}
            if section.registry is not None:
                registry = section.registry
                kind = registry[chosen[name].get(registry.selector, registry.default)]
                defaults.update({s.name: s.default for s in kind.config.settings()})
            for key, value in table.items():
                inherited = parent.get(name, {}).get(key, defaults.get(key))
                if key in defaults and value == inherited:
                    restated.append(f"{path.name} [{name}] {key}")
    assert restated == []


def test_numbers_reach_a_scenario_as_numbers():
    sc = Scenario.load("default", values={"simulation": {"duration": 1.25}, "control": {"Kk": 2}})
    assert sc.settings.run.duration == 1.25 and sc.settings.cascade.kinematic.Kk == 2
    assert sc.settings.cascade.follower.horizon == 1.25  # the frame covers the run
    shorter = sc.replace(simulation={"duration": 0.5})
    assert shorter.settings.run.duration == 0.5 and sc.settings.run.duration == 1.25
    with pytest.raises(UnknownNameError, match="scenario section"):
        sc.replace(simulations={"duration": 0.5})
    with pytest.raises(InvalidParameterError, match=r"\[simulation\] duration"):
        Scenario.load("default", values={"simulation": {"duration": -1.0}})


def test_place_says_when_the_point_is_in_reach_but_the_tool_rotation_is_not():
    """A 4-joint arm reaches r(s0) but cannot also turn its tool to a given rotation there: the
    refusal had said the point was "0.2 m out of the guidance point's reach"."""
    import numpy as np

    from pathctl.app.build import place_on_path
    from pathctl.exceptions import InvalidParameterError
    from pathctl.paths import make_path
    from pathctl.robot import Robot
    from tests.conftest import ARM4

    arm = Robot.from_urdf(ARM4, "tip")
    curve = make_path("circle", center=[0.3, 0.0, 0.7], radius=0.15)
    q = np.array([0.0, 0.5, 1.0, 0.5])
    placed = place_on_path(arm, curve, 0.0, q)
    assert np.allclose(arm.position(placed), curve(0.0), atol=1e-6)
    with pytest.raises(
        InvalidParameterError, match="is in reach, but not with the tool at its rotation"
    ):
        place_on_path(arm, curve, 0.0, q, np.diag([1.0, -1.0, -1.0]))
