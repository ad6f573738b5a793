"""Scenarios: each kind declares its keys (a helix refuses radius), required keys are named,
extends and overrides that change a kind drop the old kind's keys, a file in another folder
works, and a registered kind is usable by name."""

from __future__ import annotations

import numpy as np
import pytest
from pathctl.app.registry import PATHS, REGISTRIES, REQUIRED, Key

from pathctl.app.scenario import SCHEMA, Scenario, scenario_names
from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.paths import Line


def test_a_helix_refuses_a_circle_key():
    with pytest.raises(UnknownNameError, match=r"radius.*; valid: type, offset, a, b"):
        Scenario.load("default", ["path.radius=0.5"])


def test_a_required_key_is_named_with_its_meaning():
    with pytest.raises(InvalidParameterError, match=r"circle path type needs \[path\] radius"):
        Scenario.load("default", ['path.type="circle"', "path.center=[1.0, 0.0, 0.0]"])


def test_an_override_that_changes_the_kind_drops_the_old_kinds_keys():
    cfg = Scenario.load(
        "default", ['path.type="circle"', "path.center=[0, 0, 0.5]", "path.radius=1.5"]
    ).config["path"]
    assert "a" not in cfg and "b" not in cfg and cfg["radius"] == 1.5
    assert cfg["normal"] is None  # the circle's own optional key, completed with its default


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
    for keys in SCHEMA.values():
        for key in keys.values():
            assert key.doc
    for registry in REGISTRIES.values():
        for kind in registry.kinds.values():
            assert kind.doc and all(k.doc for k in kind.keys)


def test_a_registered_path_kind_is_usable_by_name():
    @PATHS.register(
        "test-vertical",
        "a vertical line",
        Key("x", REQUIRED, "m", "its x"),
        Key("y", 0.0, "m", "y"),
    )
    def _vertical(c):
        return Line([c["x"], c["y"], 0.0], [0.0, 0.0, 1.0])

    try:
        sc = Scenario.load("default", ['path.type="test-vertical"', "path.x=1.5"])
        curve = sc.make_curve()
        np.testing.assert_allclose(curve(0.3), [1.5, 0.0, 0.3])
        with pytest.raises(UnknownNameError, match="test-vertical"):
            Scenario.load("default", ['path.type="nope"'])
    finally:
        del PATHS.kinds["test-vertical"]
