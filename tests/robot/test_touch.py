"""An obstacle the tool may touch: the part an engraving, a weld or a dispense works on. The
links it names are not checked against it (the run is not refused as "starts in contact"); the
rest of the arm still is."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.exceptions import UnknownNameError
from pathctl.robot import load_robot
from pathctl.robot.collision import Collisions
from pathctl.robot.obstacles import Obstacle
from tests.helpers import assert_bad_input, run_cli

TOOL = ["panda_hand", "panda_leftfinger", "panda_rightfinger"]


def _part(arm, q, touches=None) -> Obstacle:
    """A 6-cm block around the fingertips at q."""
    tip = arm.placement(q).translation
    return Obstacle(
        name="part", shape="box", size=[0.06, 0.06, 0.06], position=list(tip), touches=touches
    )


def test_the_tool_may_touch_its_part_and_the_arm_may_not():
    arm = load_robot("panda")
    q = arm.neutral()
    touching = Collisions(arm, [_part(arm, q)])
    hit = touching.first_contact(q[None, :])
    assert hit is not None and "part" in hit[1].pair  # without touches: in contact
    allowed = Collisions(arm, [_part(arm, q, TOOL)])
    assert allowed.first_contact(q[None, :]) is None
    assert sorted(allowed.allowed) == sorted(f"{link} – part" for link in TOOL)
    assert "panda_link5 – part" in allowed.names and "panda_hand – part" not in allowed.names
    assert len(allowed.pairs) == len(touching.pairs) - 3
    assert allowed.metadata()["allowed"] == allowed.allowed
    # the rest of the arm is still kept clear: the part moved onto link 4 is a contact again
    data = arm.model.createData()
    import pinocchio as pin

    pin.framesForwardKinematics(arm.model, data, q)
    on_elbow = Obstacle(name="part", shape="box", size=[0.06] * 3, touches=TOOL,
                        position=list(data.oMf[arm.model.getFrameId("panda_link4")].translation))  # fmt: skip
    hit = Collisions(arm, [on_elbow]).first_contact(q[None, :])
    assert hit is not None and "part" in hit[1].pair
    with pytest.raises(UnknownNameError, match="no_link"):
        Collisions(arm, [_part(arm, q, ["no_link"])])


def test_a_scenario_whose_tool_starts_on_its_part_runs(tmp_path):
    """The fault report: "the arm starts in contact: panda_rightfinger - part overlap by 0.0095 m"
    for a part the tool works on; with touches the run goes, without it is still refused."""
    arm = load_robot("panda")
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])  # panda-helix's start
    x, y, z = arm.placement(q).translation
    block = f'name = "part"\nshape = "box"\nsize = [0.06, 0.06, 0.06]\nposition = [{x}, {y}, {z}]\n'
    head = 'extends = "panda-helix"\n[simulation]\nduration = 0.3\n'
    (tmp_path / "s.toml").write_text(
        f"{head}[[obstacles]]\n{block}touches = {TOOL!r}\n".replace("'", '"')
    )
    done = run_cli("run", "s.toml", "--no-plots", "--no-html", cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    (tmp_path / "bad.toml").write_text(f"{head}[[obstacles]]\n{block}")
    assert_bad_input(run_cli("run", "bad.toml", cwd=tmp_path), "the arm starts in contact")
