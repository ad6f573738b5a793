"""Every fixed-base arm of example-robot-data follows a small circle from its card's start, every
setting at its default: a user's first scenario, written from scratch in another folder."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl import Robot, Scenario

#: The fixed-base arms of example-robot-data (its hands, pendulums and mobile bases aside), and
#: so100/so101, which its loaders mount on a free flyer although they are bolted to a table.
ARMS = [
    "panda",
    "panda_collision",
    "ur3",
    "ur3_gripper",
    "ur3_limited",
    "ur5",
    "ur5_gripper",
    "ur5_limited",
    "ur10",
    "ur10_limited",
    "z1",
    "xarm7",
    "kinova",
    "talos_arm",
    "bravo7_gripper",
    "bravo7_no_ee",
    "finger_edu",
    "baxter",
    "so100",
    "so101",
]

#: The largest distance from the circle after the first second (m). bravo7's joints 2, 3, 5 have
#: velocity limits of 0.5 rad/s and its joint 2 an effort limit of 9 N·m, which the circle's pace
#: reaches once a lap: its QP hands the motion to joints 1, 4, 6, which have no limits at all,
#: and each cut of the pace then leaves it a few mm further off (8.3 and 8.0 mm in these 3 s;
#: 16 mm by 5 s). Every other arm stays within 1.3 mm.
BOUND = {"bravo7_gripper": 1.2e-2, "bravo7_no_ee": 1.2e-2}


@pytest.mark.slow
@pytest.mark.parametrize("name", ARMS)
def test_every_arm_follows_a_small_circle_from_its_cards_start(name, tmp_path):
    frame = "right_hand_range_link" if name == "baxter" else None  # two arms: one is named
    robot = Robot.load(name, frame=frame)
    card = robot.describe()
    assert not card.start_check.problems, card.start_check.problems
    q0 = np.array(card.start)
    centre = robot.position(q0) + np.array([-0.02, 0.01, 0.0])  # the tool 2.4 mm off the circle
    lines = [f'[robot]\nname = "{name}"']
    if frame:
        lines.append(f'frame = "{frame}"')
    lines += [
        f"[initial]\nq = {q0.tolist()}",
        f'[path]\ntype = "circle"\nradius = 0.02\ncenter = {centre.tolist()}',
        "[simulation]\nduration = 3.0",
    ]
    (tmp_path / "first.toml").write_text("\n".join(lines) + "\n")
    run = Scenario.load(tmp_path / "first.toml").run()
    assert run.status == "completed", run.reason
    assert run["s"][-1] - run["s"][0] > 0.1  # it went most of the way round, at least
    d = np.linalg.norm(run["d"], axis=1)[run["t"] >= 1.0]
    assert d.max() < BOUND.get(name, 2e-3), d.max()
    limits = robot.velocity_limits
    assert np.all(np.abs(run["qdot"]) <= limits * (1 + 1e-3))
