"""Joint damping and friction from the URDF: applied by the Pinocchio plant, compensated by the
dynamic laws, and the MuJoCo plant (which applies the URDF's damping itself) followed as closely
as the undamped arm."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl import Scenario
from pathctl.robot import Robot
from pathctl.robot.friction import SMOOTHING, JointFriction
from pathctl.sim.summary_text import summary_text
from tests.conftest import ARM4
from tests.helpers import write_scenario

CIRCLE = {"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15}
START = {"q": [0.0, 0.5, 1.0, 0.5]}


def _arm(tmp_path, damping: float, friction: float) -> str:
    text = ARM4.read_text()
    if damping or friction:
        tag = f'<dynamics damping="{damping}" friction="{friction}"/>'
        text = text.replace("</joint>", f"  {tag}\n  </joint>")
    path = tmp_path / f"arm_{damping}_{friction}.urdf"
    path.write_text(text)
    return str(path)


def _run(tmp_path, urdf: str, *extra: str, **sections):
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": urdf, "frame": "tip"},
        path=CIRCLE,
        initial=START,
        simulation={"duration": 10.0},
        **sections,
    )
    return Scenario.load(tmp_path / "s.toml", list(extra)).run()


def test_the_friction_torque_is_the_urdfs(tmp_path):
    robot = Robot.from_urdf(_arm(tmp_path, 0.7, 0.3), "tip")
    f = JointFriction(robot.model)
    v = np.array([0.2, -0.01, 0.0, 3.0])
    expected = 0.7 * v + 0.3 * np.tanh(v / SMOOTHING)  # written out by hand
    np.testing.assert_allclose(f.torque(v), expected, rtol=0, atol=1e-15)
    assert f.active and not JointFriction(Robot.from_urdf(ARM4, "tip").model).active


@pytest.mark.slow
def test_compensated_friction_cancels_exactly(tmp_path):
    clean = _run(tmp_path, str(ARM4))
    rough = _arm(tmp_path, 0.7, 0.3)
    compensated = _run(tmp_path, rough)
    np.testing.assert_allclose(compensated["q"], clean["q"], rtol=0, atol=1e-8)
    # the same plant with the law told to ignore it tracks far worse
    ignored = _run(tmp_path, rough, "control.friction=false")
    e_clean = np.linalg.norm(clean["e_xi"][-1])
    e_ignored = np.linalg.norm(ignored["e_xi"][-1])
    assert e_ignored > 10 * max(e_clean, 1e-9)
    # and a plant told not to apply it while the law compensates: the mirror image
    over = _run(tmp_path, rough, "plant.friction=false", nonideal={"enabled": True})
    assert np.linalg.norm(over["e_xi"][-1]) > 10 * max(e_clean, 1e-9)


@pytest.mark.slow
def test_mujoco_with_the_urdfs_damping_is_followed_as_closely_as_without(tmp_path):
    damped = _arm(tmp_path, 0.7, 0.0)
    plant = {"engine": "mujoco"}
    clean = _run(tmp_path, str(ARM4), plant=plant)
    comp = _run(tmp_path, damped, plant=plant)
    raw = _run(tmp_path, damped, "control.friction=false", plant=plant)
    assert comp.meta["plant"]["damping"][0] == pytest.approx(0.7)  # MuJoCo applied it
    e = {
        k: np.linalg.norm(r["e_xi"][-1])
        for k, r in (("clean", clean), ("comp", comp), ("raw", raw))
    }
    assert e["comp"] < 2 * e["clean"] + 1e-6, e
    assert e["raw"] > 10 * e["comp"], e


def test_a_plant_that_models_more_than_the_controller_is_named(tmp_path):
    damped = _arm(tmp_path, 0.7, 0.0)
    plant = {"engine": "mujoco"}
    raw = _run(tmp_path, damped, "control.friction=false", "simulation.duration=0.5", plant=plant)
    assert "models what the controller does not: joint damping [0.7" in summary_text(raw)
    comp = _run(tmp_path, damped, "simulation.duration=0.5", plant=plant)
    assert "models what the controller does not" not in summary_text(comp)
