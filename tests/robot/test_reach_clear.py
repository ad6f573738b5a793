"""The pre-run collision check searches a redundant arm's null space before it refuses
(:func:`pathctl.robot.reach.reach_clear`), against the closed form of a planar arm's self-motion,
and reports the deepest overlap along the path."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.robot import Robot
from pathctl.robot.collision import CollisionConfig, Collisions
from pathctl.robot.reach import reach, reach_clear

_INERTIAL = (
    '<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0"'
    ' izz="0.01"/></inertial>'
)

#: A hand-written redundant arm: a vertical slide, then three links in the plane (0.4, 0.35 and
#: 0.3 m) and a 3-cm sphere on the elbow, the only collision body. Its tip's position (3 rows)
#: leaves one joint spare: the elbow E = 0.4 (cos q1, sin q1) moves on a circle while the tip
#: stays.
ARM = f"""<?xml version="1.0"?>
<robot name="planar3">
  <link name="base"/>
  <link name="column">{_INERTIAL}</link>
  <link name="upper">{_INERTIAL}</link>
  <link name="fore">{_INERTIAL}<collision><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <link name="hand">{_INERTIAL}</link>
  <link name="tip"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="column"/>
    <axis xyz="0 0 1"/><limit lower="-0.05" upper="0.05" effort="100" velocity="1"/></joint>
  <joint name="j1" type="revolute"><parent link="column"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10"
    velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="fore"/><child link="hand"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10"
    velocity="2"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="hand"/><child link="tip"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
"""


@pytest.fixture
def arm(tmp_path: Path) -> Robot:
    urdf = tmp_path / "planar3.urdf"
    urdf.write_text(ARM)
    return Robot.from_urdf(urdf, "tip")


def _best_elbow_clearance(target: np.ndarray, centre: np.ndarray, radius: float) -> float:
    """The closed form: the largest elbow-to-ball distance (surface to surface, m) over the
    self-motion that keeps the tip at ``target``: E(q1) = 0.4 (cos q1, sin q1) with the last two
    links (0.35, 0.3 m) able to span |target − E| (between 0.05 and 0.65 m)."""
    q1 = np.linspace(-3.0, 3.0, 200001)
    elbow = 0.4 * np.column_stack([np.cos(q1), np.sin(q1), np.zeros_like(q1)])
    span = np.linalg.norm(target[:2] - elbow[:, :2], axis=1)
    ok = (span >= 0.05) & (span <= 0.65)
    gap = np.linalg.norm(elbow[ok] - centre, axis=1) - radius - 0.03
    return float(gap.max())


def _ball(centre, radius: float) -> dict:
    return {
        "name": "ball",
        "shape": "sphere",
        "size": radius,
        "position": [float(c) for c in centre],
    }


def test_the_null_space_clears_a_ball_the_first_branch_touches(arm):
    q0 = np.array([0.0, 0.6, -1.2, 0.6])
    target = arm.position(q0)
    elbow = 0.4 * np.array([math.cos(0.6), math.sin(0.6), 0.0])
    along = np.array([-math.sin(0.6), math.cos(0.6), 0.0])  # the elbow's circle there
    centre = elbow + 0.04 * along + np.array([0.0, 0.0, 0.01])  # overlapping the elbow
    collisions = Collisions(arm, [_ball(centre, 0.03)])
    margin = CollisionConfig().margin
    first = collisions.closest(reach(arm, target[None], q0).q[0])
    assert first.distance < margin  # the continued branch stays there, under the margin
    found = reach_clear(arm, target[None], q0, collisions)
    q = found.q[0]
    assert np.linalg.norm(arm.position(q) - target) < 1e-6  # the tip kept
    lo, hi = arm.position_bounds()
    assert np.all(q >= lo) and np.all(q <= hi)
    assert found.distance[0] == pytest.approx(collisions.closest(q).distance, abs=1e-12)
    assert found.distance[0] >= margin - 1e-6  # cleared to the security distance
    assert _best_elbow_clearance(target, centre, 0.03) >= found.distance[0] - 1e-6


def test_an_arm_whose_self_motion_cannot_clear_reports_the_overlap_left(arm):
    # a ball round the base that every elbow position enters by 1 cm: 0.4 − 0.38 − 0.03
    collisions = Collisions(arm, [_ball([0.0, 0.0, 0.0], 0.38)])
    q0 = np.array([0.0, 0.6, -1.2, 0.6])
    target = arm.position(q0)
    found = reach_clear(arm, target[None], q0, collisions)
    best = _best_elbow_clearance(target, np.zeros(3), 0.38)
    assert best == pytest.approx(-0.01, abs=1e-9)
    assert found.distance[0] == pytest.approx(best, abs=1e-6)
    assert found.pair[0] == "fore – ball"


def _panda(tmp_path: Path, name: str, obstacle: str) -> Scenario:
    file = tmp_path / f"{name}.toml"
    file.write_text(
        f'extends = "panda-helix"\nname = "{name}"\n\n[[obstacles]]\n' + textwrap.dedent(obstacle)
    )
    return Scenario.load(file)


def test_a_table_the_forearm_can_pass_in_its_null_space_is_not_refused(tmp_path):
    # one IK configuration per sample puts panda_link4 into this table at s = 0.2 m; the stepped
    # controller passes it with 19.8 mm kept and the pace never yields (measured: 76 s run)
    table = 'name = "table"\nsize = [0.3, 0.4, 0.02]\nposition = [-0.37, 0.0, 0.69]\n'
    scenario = _panda(tmp_path, "table", table)
    built = scenario.build()
    assert built.follower.collisions is not None


def test_a_block_on_the_tools_line_is_refused_with_its_deepest_overlap(tmp_path):
    block = 'name = "block"\nsize = [0.06, 0.06, 0.06]\nposition = [0.25, 0.1, 0.47]\n'
    scenario = _panda(tmp_path, "block", block)
    with pytest.raises(InvalidParameterError) as info:
        scenario.build()
    message = str(info.value)
    assert "– block overlap by" in message and "the deepest of" in message
    assert "null space searched" in message
    depth = float(message.split("overlap by ")[1].split(" mm")[0]) / 1000
    # the branch without the null-space search, on the check's samples (every 2 cm here): its
    # first sample in contact is 0.14 mm deep, its deepest 30.4 mm; the search's branch, which
    # moved the elbow where it could, ends 32.1 mm deep (the fingers are on the path: no
    # posture clears them)
    (tmp_path / "unchecked.toml").write_text(
        'extends = "block.toml"\nname = "unchecked"\n[collisions]\ncheck_path = false\n'
    )
    built = Scenario.load(tmp_path / "unchecked.toml").build()
    collisions = built.follower.collisions
    lo, hi = built.follower.pace.span(20.0)
    s = np.linspace(lo, hi, int(np.ceil((hi - lo) / 0.02)) + 1)
    plain = reach(built.robot, built.curve(s), built.follower.reset_state[0], restarts=0)
    d = np.array([collisions.closest(q).distance for q in plain.q])
    assert d.min() < 0
    first = -d[np.flatnonzero(d < 0)[0]]
    assert first < 1e-3 < 0.02 < depth == pytest.approx(-d.min(), rel=0.1)
