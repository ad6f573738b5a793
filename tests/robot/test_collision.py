"""Collisions: geometry, distances against closed forms and finite differences, pairs of interest,
obstacles' errors, the path refused before the run, the margin kept during it, and MuJoCo's
contact where pathctl's check flags it."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError, PathctlError
from pathctl.robot import Robot
from pathctl.robot.collision import CollisionConfig, Collisions
from pathctl.robot.obstacles import Obstacle
from tests.helpers import assert_bad_input, run_cli

#: A hand-written arm: a vertical slide (2 cm each way), then two links in the plane, 0.4 and
#: 0.35 m long, a 5-cm sphere on the tip; folded back (|q3| > 2.9 rad) the sphere hits the base.
TWO_LINK = """<?xml version="1.0"?>
<robot name="twolink">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="column">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="upper">
    <inertial><mass value="1"/><origin xyz="0.2 0 0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0.25 0 0"/><geometry><box size="0.3 0.04 0.04"/></geometry></collision>
  </link>
  <link name="fore">
    <inertial><mass value="1"/><origin xyz="0.15 0 0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0.35 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="tip"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="column"/>
    <axis xyz="0 0 1"/><limit lower="-0.02" upper="0.02" effort="100" velocity="1"/></joint>
  <joint name="j1" type="revolute"><parent link="column"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="2"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="fore"/><child link="tip"/>
    <origin xyz="0.35 0 0"/></joint>
</robot>
"""


@pytest.fixture
def two_link(tmp_path: Path) -> Robot:
    urdf = tmp_path / "twolink.urdf"
    urdf.write_text(TWO_LINK)
    return Robot.from_urdf(urdf, "tip")


def _tip(q: np.ndarray) -> np.ndarray:
    z, a, b = q
    return np.array(
        [0.4 * np.cos(a) + 0.35 * np.cos(a + b), 0.4 * np.sin(a) + 0.35 * np.sin(a + b), z]
    )


def test_sphere_distance_and_its_rate_match_closed_form_and_finite_differences(two_link):
    ball = Obstacle(name="ball", shape="sphere", size=0.1, position=[0.5, 0.4, 0.0])
    col = Collisions(two_link, [ball])
    k = col.names.index("fore – ball")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform([-0.02, -0.5, -1.0], [0.02, 0.8, 1.0])
        exact = np.linalg.norm(_tip(q) - np.array(ball.position)) - 0.05 - 0.1
        d = col.distances(q)[k]
        assert d == pytest.approx(exact, abs=1e-6)
        if d < col.config.influence:
            G, h, which = col.damper(q)
            row = which.index(k)
            v = rng.normal(size=3)
            eps = 1e-6
            fd = (col.distances(q + eps * v)[k] - col.distances(q - eps * v)[k]) / (2 * eps)
            assert -G[row] @ v == pytest.approx(fd, rel=1e-5, abs=1e-8)
            assert h[row] == pytest.approx(col.config.gain * max(d - col.config.margin, 0.0))


def _tip_jacobian_and_hessians(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """∂tip/∂q (3 x 3) and the Hessian of each component (3 x 3 x 3), by hand."""
    _, a, b = q
    c1, s1, c12, s12 = np.cos(a), np.sin(a), np.cos(a + b), np.sin(a + b)
    J = np.array(
        [
            [0.0, -0.4 * s1 - 0.35 * s12, -0.35 * s12],
            [0.0, 0.4 * c1 + 0.35 * c12, 0.35 * c12],
            [1.0, 0.0, 0.0],
        ]
    )
    H = np.zeros((3, 3, 3))
    H[0, 1:, 1:] = [[-0.4 * c1 - 0.35 * c12, -0.35 * c12], [-0.35 * c12, -0.35 * c12]]
    H[1, 1:, 1:] = [[-0.4 * s1 - 0.35 * s12, -0.35 * s12], [-0.35 * s12, -0.35 * s12]]
    return J, H


def test_the_damper_rows_turn_as_the_closed_form_hessian_says(two_link):
    """Ġ = −(∇²d q̇)ᵀ for the tip's sphere against a ball: ∇²d = J_cᵀ (I − n nᵀ) J_c / ρ +
    Σ_i n_i ∇²c_i, c the sphere's centre and ρ = |c − o|."""
    ball = Obstacle(name="ball", shape="sphere", size=0.1, position=[0.5, 0.4, 0.0])
    col = Collisions(two_link, [ball])
    k = col.names.index("fore – ball")
    o = np.array(ball.position)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(20):
        q = rng.uniform([-0.02, -0.5, -1.0], [0.02, 0.8, 1.0])
        G, h, which = col.damper(q)
        if k not in which:
            continue
        v = rng.normal(size=3)
        c = _tip(q)
        rho = np.linalg.norm(c - o)
        n = (c - o) / rho
        J, H = _tip_jacobian_and_hessians(q)
        hessian = J.T @ (np.eye(3) - np.outer(n, n)) @ J / rho + np.einsum("i,ijk->jk", n, H)
        turn = col.damper_turn(q, v, which)[which.index(k)]
        np.testing.assert_allclose(turn, -(hessian @ v), rtol=1e-6, atol=1e-8)
        # the pairs' results are left as they were at q
        np.testing.assert_allclose(col.damper(q)[0], G, atol=1e-12)
        checked += 1
    assert checked >= 3


def test_a_pair_inside_the_margin_may_not_close_in_but_is_not_pushed_apart(two_link):
    q = np.array([0.0, 0.3, 0.4])
    centre = _tip(q) + np.array([0.0, 0.0, 0.16])  # 1 cm from the tip's sphere: inside 2 cm
    col = Collisions(two_link, [Obstacle(name="ball", shape="sphere", size=0.1, position=centre)])
    k = col.names.index("fore – ball")
    assert col.distances(q)[k] == pytest.approx(0.01, abs=1e-6)
    G, h, which = col.damper(q)
    row = which.index(k)
    assert h[row] == 0.0  # ḋ >= 0: at rest the arm is within it, no push it may not give


def test_pairs_close_by_construction_keep_a_quarter_of_the_margin(tmp_path):
    """UR's base and upper arm, forearm and wrist_2 sit 19 mm apart wherever the arm is; z1's
    link04 and link06 likewise: found by sampling (and cached), they keep 5 mm, not 20."""
    ur10 = Collisions(Robot.load("ur10"), cache=tmp_path)
    assert set(ur10.close_pairs) == {"base_link – upper_arm_link", "forearm_link – wrist_2_link"}
    assert all(m == pytest.approx(0.25 * ur10.config.margin) for m in ur10.close_pairs.values())
    k = ur10.names.index("forearm_link – wrist_2_link")
    assert ur10.margins[k] == pytest.approx(0.005)
    assert list(tmp_path.glob("close-pairs-*.json"))  # cached: the next arm reads it
    again = Collisions(Robot.load("ur10"), cache=tmp_path)
    assert again.close_pairs == ur10.close_pairs
    assert Collisions(Robot.load("panda")).close_pairs == {}
    assert "link04 – link06" in Collisions(Robot.load("z1")).close_pairs
    assert ur10.metadata()["close_pairs"] == ur10.close_pairs


def test_penetration_is_a_negative_depth(two_link):
    q = np.array([0.0, 0.3, 0.4])
    centre = _tip(q) + np.array([0.0, 0.0, 0.12])  # 12 cm above the tip's sphere: 3 cm deep
    col = Collisions(two_link, [Obstacle(name="ball", shape="sphere", size=0.1, position=centre)])
    hit = col.closest(q)
    assert hit.pair == "fore – ball"
    assert hit.distance == pytest.approx(0.12 - 0.15, abs=1e-6)


def test_adjacent_links_are_left_out_and_sampled_pairs_are_cached(two_link, tmp_path):
    col = Collisions(two_link, cache=tmp_path / "cache")
    # upper–fore are adjacent; base–upper never touch (3 cm apart at the least); base–fore
    # touch when the arm folds back
    assert "upper – fore" not in col.names and "base – upper" not in col.names
    assert col.names == ["base – fore"]
    cached = list((tmp_path / "cache").glob("collision-pairs-*.json"))
    assert len(cached) == 1
    assert json.loads(cached[0].read_text())["pairs"] == [["base", "fore"]]
    # the cache is read (a valid one is not written again) but never trusted to switch the
    # checks off: an empty list, or one naming pairs this arm does not have, is sampled again
    before = cached[0].stat().st_mtime_ns
    assert Collisions(two_link, cache=tmp_path / "cache").names == ["base – fore"]
    assert cached[0].stat().st_mtime_ns == before
    for tampered in ([], [["base", "elsewhere"]], [["base", "fore"], ["x", "y"]], [3]):
        cached[0].write_text(json.dumps({"pairs": tampered}))
        assert Collisions(two_link, cache=tmp_path / "cache").names == ["base – fore"]
        assert json.loads(cached[0].read_text())["pairs"] == [["base", "fore"]]


def test_a_tampered_close_pair_cache_is_sampled_again(tmp_path):
    """ur10's sampled close pairs (held at a smaller margin) and unmoved pairs (not watched):
    a cache naming pairs the arm does not have is computed again, not read."""
    first = Collisions(Robot.load("ur10"), cache=tmp_path)
    path = next(tmp_path.glob("close-pairs-*.json"))
    stored = json.loads(path.read_text())
    stored["fixed"] = [*stored["fixed"], "no_link – other_link"]
    path.write_text(json.dumps(stored))
    again = Collisions(Robot.load("ur10"), cache=tmp_path)
    assert again.names == first.names
    assert "no_link – other_link" not in json.loads(path.read_text())["fixed"]


def test_srdf_disables_its_pairs():
    panda = Robot.load("panda")
    col = Collisions(panda)
    assert col.srdf is not None and col.srdf.name == "panda.srdf"
    assert "panda_link5 – panda_link7" not in col.names  # "Default" in the SRDF
    assert "panda_link1 – panda_link6" in col.names


def test_srdf_pairs_are_links_whatever_shapes_each_link_has():
    """panda_collision gives each link several collision shapes ("panda_link1/1"); the SRDF names
    links, so it disables every shape pair of a disabled link pair (link1 – link3 overlap by 34 mm
    at the neutral posture, by design, and once kept the arm from ever starting), and keeps every
    shape pair of an enabled one."""
    arm = Robot.load("panda_collision")
    col = Collisions(arm)
    assert col.srdf is not None and col.srdf.name == "panda.srdf"
    links = {tuple(sorted(name.split("/")[0] for name in pair.split(" – "))) for pair in col.names}
    assert ("panda_link1", "panda_link3") not in links
    assert ("panda_link1", "panda_link6") in links
    shapes = [
        p
        for p in col.names
        if {n.split("/")[0] for n in p.split(" – ")} == {"panda_link1", "panda_link6"}
    ]
    assert len(shapes) > 1  # every shape of each
    assert col.distances(arm.default_start()).min() > 0  # the neutral posture is clear


def _pair_distances(robot, first, second, n=200):
    """The distance between two of the robot's collision shapes over n random configurations,
    from Pinocchio's own geometry model (not through :class:`Collisions`)."""
    from pathctl.robot.geometry import robot_geometry

    geoms = robot_geometry(robot)
    names = [g.name for g in geoms.geometryObjects]
    geoms.removeAllCollisionPairs()
    geoms.addCollisionPair(pin.CollisionPair(names.index(first), names.index(second)))
    data, kin = pin.GeometryData(geoms), robot.model.createData()
    lo, hi = robot.position_bounds()
    rng = np.random.default_rng(5)
    out = []
    for _ in range(n):
        q = pin.integrate(
            robot.model, robot.neutral(), rng.uniform(np.maximum(lo, -3), np.minimum(hi, 3))
        )
        pin.computeDistances(robot.model, kin, geoms, data, q)
        out.append(data.distanceResults[0].min_distance)
    return np.array(out)


@pytest.mark.parametrize(
    ("name", "pair", "why"),
    [
        ("z1", ("link00", "link02/0"), "rigid"),  # 20 mm apart whatever the joints do
        ("finger_edu", ("finger_base_link", "finger_middle_link"), "touching"),  # by design
    ],
)
def test_pairs_no_joint_moves_are_not_watched(name, pair, why):
    """A pair at a constant distance has a damper row of rounding noise (z1's, at exactly its
    20-mm margin, made the QP flip between two solutions each step and held the pace at 0.05);
    a pair in contact in every posture holds the arm wherever it starts (finger_edu's, which its
    SRDF does not disable). Neither is watched; the pairs the joints do move still are."""
    robot = Robot.load(name)
    col = Collisions(robot)
    assert " – ".join(pair) not in col.names
    d = _pair_distances(robot, *pair)
    if why == "rigid":
        assert np.ptp(d) < 1e-5 and d.min() > 0
    else:
        assert np.mean(d < 0) > 0.95
    assert col.names  # the rest are watched
    moving = [n for n in col.names if "/" not in n][:3]
    for other in moving:
        a, b = other.split(" – ")
        assert np.ptp(_pair_distances(robot, a, b, 50)) > 1e-3


def test_visuals_stand_in_with_a_warning():
    from tests.conftest import ARM4

    with pytest.warns(UserWarning, match="no <collision> geometry"):
        col = Collisions(Robot.from_urdf(ARM4, "tip"))
    assert col.n_links == 5  # one per link with a visual


def test_the_shipped_rtr_has_collision_geometry():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        col = Collisions(Robot.load("rtr"))
    assert col.n_links == 6 and col.names == ["base_link – link2"]  # link2 can sink to the base


@pytest.mark.parametrize(
    ("table", "fragment"),
    [
        ({"name": "t", "shape": "box", "size": [0.1, 0.2]}, "obstacle 't': size = [0.1, 0.2]"),
        ({"name": "t", "shape": "box", "size": [0.1, -0.2, 0.1]}, "obstacle 't'"),
        ({"name": "t", "shape": "cone", "size": 0.1}, "cone"),
        ({"name": "t", "shape": "sphere", "size": 0.1, "position": [0, 1]}, "position"),
        ({"name": "t", "shape": "mesh", "mesh": "/no/such/part.stl"}, "obstacle 't': no mesh file"),
        ({"name": "t", "shape": "mesh"}, "obstacle 't': shape = 'mesh' needs mesh"),
    ],
)
def test_bad_obstacles_are_one_line_errors_naming_them(table, fragment, tmp_path):
    with pytest.raises(PathctlError) as info:
        Collisions(Robot.load("rtr"), [table], CollisionConfig(samples=0))
    message = str(info.value)
    assert fragment in message and "\n" not in message


def test_bad_obstacle_on_the_cli_exits_2(tmp_path):
    file = tmp_path / "bad.toml"
    file.write_text(
        'extends = "rtr-line-bishop"\n[[obstacles]]\nname = "crate"\nshape = "box"\n'
        "size = [0.5, 0.5]\n"
    )
    done = run_cli("run", str(file), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert_bad_input(done, "crate", "size")


# -- the shipped 7-joint scenario with a table top ------------------------------------------------


def _panda_table(tmp_path: Path, x: float, extra: str = "") -> Scenario:
    """panda-helix with a table top 0.3 x 0.4 x 0.02 m centred at (x, 0, 0.69): at x = -0.37 it
    cuts the swept volume of the forearm (panda_link4, panda_link5) late in the first turn."""
    file = tmp_path / f"table{x}.toml"
    file.write_text(
        textwrap.dedent(
            f"""
            extends = "panda-helix"
            name = "panda-table"

            [[obstacles]]
            name = "table"
            size = [0.3, 0.4, 0.02]
            position = [{x}, 0.0, 0.69]
            """
        )
        + textwrap.dedent(extra)
    )
    return Scenario.load(file)


@pytest.mark.slow
def test_the_table_moved_clear_keeps_the_margin_and_the_path(tmp_path):
    stepped = '[simulation]\nloop = "sampled"\n'  # the digital controller: its QP
    kept = _panda_table(tmp_path, -0.42, stepped).run()
    assert kept.meta["method"].startswith("sampled 1000 Hz")
    blind = _panda_table(tmp_path, -0.42, stepped + "[collisions]\navoid = false\n").run()
    margin = CollisionConfig().margin
    assert blind.summary()["min_clearance"] < margin - 0.01  # unavoided, it comes within 1 cm
    s = kept.summary()
    assert s["status"] == "completed" and s["contact"] is None
    assert s["min_clearance"] >= margin - 2e-4
    assert s["min_scale"] == 1.0  # the null space moved, the pace never yielded
    e = np.linalg.norm(kept["e_xi"], axis=1)
    t = kept["t"]
    # 1.04e-4 at 14 s with the half-period prediction (under 1e-4 before; K_k's decay alone from
    # 5.6 cm would leave 5.1e-5: the damper's null-space motion costs the rest)
    assert e[np.searchsorted(t, 14.0)] < 1.1e-4 and e.max() == pytest.approx(e[0], rel=0.2)
    assert e[-1] < 2e-4  # while the damper holds the forearm off the table (7.4e-5 measured)


@pytest.mark.slow
def test_the_continuous_run_stops_the_pace_at_the_margin(tmp_path):
    # the idealized run on the model's own plant, which applies the URDF's damping: compensated
    idealized = '[simulation]\nduration = 8.0\nloop = "continuous"\n[control]\nfriction = true\n'
    run = _panda_table(tmp_path, -0.42, idealized).run()
    # the forearm reaches the margin at 5.9 s and the pace is held there: the run says so once
    # held for stall_time (2 s), naming the pair (it had ended "completed" when held 1.9 s)
    assert run.status == "stalled", run.reason
    assert "table" in run.reason and "at 20 mm" in run.reason
    s = run.summary()
    assert s["min_clearance"] >= CollisionConfig().margin - 2e-4
    assert s["min_scale"] < 1e-4  # the pace yields to zero rather than cutting through


@pytest.mark.slow
def test_collisions_stop_ends_the_run_at_the_contact(tmp_path):
    extra = """
        [collisions]
        check_path = false
        avoid = false

        [simulation]
        duration = 6.0
        collisions = "stop"
        """
    run = _panda_table(tmp_path, -0.37, extra).run()
    assert run.status == "stopped" and "panda_link4 – table touch" in run.reason
    assert 3.5 < run["t"][-1] < 4.5


@pytest.mark.slow
def test_mujoco_shows_the_contact_force_where_pathctl_flags_contact(tmp_path):
    extra = """
        [collisions]
        check_path = false
        avoid = false

        [plant]
        engine = "mujoco"

        [simulation]
        duration = 5.0
        """
    run = _panda_table(tmp_path, -0.37, extra).run()
    clearance, force = run["clearance"], run["contact_force"]
    touching = clearance < 0.0
    assert touching.sum() > 50  # pathctl flags contact (on MuJoCo's own states) ...
    assert run.summary()["contact"]["pair"] == "panda_link4 – table"
    assert (force[touching] > 0).mean() > 0.85  # ... and MuJoCo pushes back there (0.90)
    assert np.all(force[clearance > 0.005] == 0.0)  # and nowhere clear of the table
    first_flag = run["t"][np.flatnonzero(touching)[0]]
    first_force = run["t"][np.flatnonzero(force > 0)[0]]
    assert abs(first_flag - first_force) <= 0.02


# -- a 6-joint arm folding its wrist onto its upper arm ------------------------------------------


@pytest.mark.slow
def test_a_wrist_folded_onto_the_upper_arm_is_passed_by_the_null_space(tmp_path):
    """A path whose joint-space original folds ur5's wrist onto its upper arm: one IK
    configuration per sample touches, but a 6-joint arm on a position task has three spare
    joints. The pre-run check finds clear configurations there, and the digital controller
    follows with the margin kept (measured: 19.96 mm, full pace, |e| 9.5e-5 m at the end)."""
    ur5 = Robot.load("ur5")
    fold = np.linspace(1.5, 3.1, 40)
    qs = np.array([[0.0, -1.2, q3, -1.9, -1.57, 0.0] for q3 in fold])
    points = ur5.positions(qs)
    chord = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    duration = round(0.97 * chord / 0.05, 1)  # to near the path's end, where the wrist folds most
    file = tmp_path / "fold.toml"
    file.write_text(
        textwrap.dedent(
            f"""
            name = "ur5-fold"
            [robot]
            name = "ur5"
            [path]
            type = "waypoints"
            points = {json.dumps(np.round(points, 6).tolist())}
            [initial]
            q = {json.dumps(qs[0].tolist())}
            start = 0.01
            [pace]
            sdot = 0.05
            [simulation]
            duration = {duration}
            """
        )
    )
    scenario = Scenario.load(file)
    built = scenario.build()
    collisions = built.follower.collisions
    first = collisions.first_contact(qs)  # the folding joint path itself touches
    assert first is not None and first[1].pair == "upper_arm_link – wrist_1_link"
    run = scenario.run()
    s = run.summary()
    assert run.status == "completed" and s["contact"] is None
    assert s["min_clearance"] >= CollisionConfig().margin - 1e-3 and s["min_scale"] == 1.0
    assert np.linalg.norm(run["e_xi"][-1]) < 2e-4


def test_a_start_in_contact_is_refused(two_link):
    from pathctl.control import PathFollower
    from pathctl.frames import FRAMES
    from pathctl.paths import PATHS

    q = np.array([0.0, 0.3, 0.4])
    ball = Obstacle(name="ball", shape="sphere", size=0.1, position=_tip(q).tolist())
    follower = PathFollower(
        two_link,
        PATHS.build("line", origin=[0.5, 0.3, 0.0], direction=[0.0, 1.0, 0.0]),
        FRAMES.choose("bishop-arbitrary", n1_0=[1.0, 0.0, 0.0]),
        q0=q,
        collisions=Collisions(two_link, [ball]),
    )
    with pytest.raises(InvalidParameterError, match="starts in contact: fore – ball"):
        follower.reset(q)


def test_placement_is_the_urdf_convention():
    box = Obstacle(name="b", size=[1, 2, 3], position=[0.1, 0.2, 0.3], rpy=[0.0, 0.0, np.pi / 2])
    M = box.placement
    assert np.allclose(M.rotation @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(M.translation, [0.1, 0.2, 0.3])
    assert box.geometry().halfSide.tolist() == [0.5, 1.0, 1.5]


@pytest.mark.slow
def test_the_viewer_draws_the_obstacles_and_marks_the_closest_pair(tmp_path):
    import msgpack

    from pathctl.viz.static import recording_visualizer
    from pathctl.viz.viewer import build_playback

    stepped = "[simulation]\nduration = 3.0\n"
    scenario = _panda_table(tmp_path, -0.45, stepped)
    run = scenario.run()
    vis = recording_visualizer()
    build_playback(vis, run, scenario.make_robot(), scenario.make_curve())
    commands = [msgpack.unpackb(c, strict_map_key=False) for c in vis.window.commands]
    paths = {c.get("path") for c in commands}
    assert "/meshcat/obstacles/table" in paths
    table = next(
        c for c in commands if c.get("path") == "/meshcat/obstacles/table" and "object" in c
    )
    assert table["object"]["geometries"][0]["type"] == "BoxGeometry"
    clips = next(c for c in commands if c.get("type") == "set_animation")["animations"]
    assert any(clip["path"] == "/meshcat/closest" for clip in clips)


def test_the_skipped_pairs_never_hide_one_within_the_influence_distance():
    """The lever-arm bound lets far pairs be skipped; along a random walk of panda's joints, the
    pairs it reports within 8 cm, and their distances, are those of the full query."""
    panda = Robot.load("panda", frame="panda_hand_tcp")
    table = Obstacle(name="table", size=[0.3, 0.4, 0.02], position=[0.35, 0.0, 0.35])
    walk, full = Collisions(panda, [table]), Collisions(panda, [table])
    rng = np.random.default_rng(7)
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    lo, hi = panda.position_bounds()
    seen = 0
    for _ in range(400):
        q = np.clip(q + rng.normal(scale=0.03, size=7), lo, hi)
        close, d = walk._within(q, walk.config.influence)
        exact = full.distances(q)
        expected = np.flatnonzero(exact < walk.config.influence).tolist()
        assert close == expected
        assert np.allclose(d[close], exact[close], atol=1e-6)
        assert np.all(d <= exact + 2e-6)  # the others: lower bounds (GJK agrees to ~1e-7 m)
        seen += len(close)
    assert seen > 50  # the walk came near the table


@pytest.mark.slow
def test_a_ur10_from_an_ordinary_posture_follows_at_full_pace(tmp_path):
    """A scenario written from scratch: ur10 in a common working posture (its forearm and wrist_2
    18.9 mm apart, inside the 20-mm margin) follows a 5-cm circle from 4.7 cm off it. Before, the
    damper asked for a push apart the arm could not give: the pace held at 0 from t = 0 and the
    start error stayed."""
    file = tmp_path / "elsewhere" / "ur10.toml"
    file.parent.mkdir()
    file.write_text(
        textwrap.dedent(
            """
            name = "ur10-circle"
            [robot]
            name = "ur10"
            frame = "tool0"
            [path]
            type = "circle"
            radius = 0.05
            center = [0.86, 0.16, 0.40]
            [pace]
            sdot = 0.05
            [initial]
            q = [0.0, -1.2, 1.6, -1.97, -1.57, 0.0]
            window = [0.0, 0.32]
            [simulation]
            duration = 6.0
            """
        )
    )
    run = Scenario.load(file).run()
    s = run.summary()
    assert run.status == "completed" and s["min_scale"] > 0.9
    e = np.linalg.norm(run["e_xi"], axis=1)
    assert e[0] > 0.04 and e[-1] < 0.06 * e[0]  # ė = −K_k e at K_k = 0.5 1/s: e^-3 = 0.05
    assert s["contact"] is None and s["margin_kept"]
    assert "forearm_link – wrist_2_link" in s["close_pairs"]


def test_the_damper_rows_of_an_arms_own_pairs_are_the_distances_rate():
    """panda's own pairs (both bodies move) and a table, with a wide influence distance: each
    row of G, read from the world Jacobian with each body's support (one product for all pairs),
    is −∂d/∂q along a random q̇, against a centred difference of coal's distances."""
    from pathctl.robot.collision import CollisionConfig

    robot = Robot.load("panda")
    table = Obstacle(name="table", shape="box", size=[1.0, 1.0, 0.05], position=[0.5, 0.0, 0.1])
    col = Collisions(robot, [table], CollisionConfig(influence=0.3))
    rng = np.random.default_rng(11)
    q0 = np.array(robot.describe().start)
    checked = 0
    for _ in range(6):
        q = q0 + rng.uniform(-0.3, 0.3, robot.nv)
        G, _, which = col.damper(q)
        v = rng.normal(size=robot.nv)
        eps = 1e-4  # coal's GJK rounds a distance near 1e-7 m: a smaller step differences noise
        ahead = col.distances(pin.integrate(robot.model, q, eps * v))
        behind = col.distances(pin.integrate(robot.model, q, -eps * v))
        for row, k in enumerate(which):
            fd = (ahead[k] - behind[k]) / (2 * eps)
            assert -G[row] @ v == pytest.approx(fd, rel=1e-3, abs=1e-5), col.names[k]
            checked += 1
    assert checked > 10


def test_an_srdf_of_another_arm_or_not_an_srdf_is_refused(tmp_path):
    """An SRDF whose root is <html>, or one naming no pair of this arm's links (another arm's),
    was accepted silently; each is refused in one line. A whole robot's SRDF for one of its arms
    (talos.srdf for talos_arm: some of its pairs are the arm's) is read."""
    from pathctl.robot.collision import CollisionConfig

    panda = Robot.load("panda")
    page = tmp_path / "page.srdf"
    page.write_text("<html><body>not an SRDF</body></html>")
    with pytest.raises(InvalidParameterError, match=r"is not an SRDF \(its root is <html>"):
        Collisions(panda, config=CollisionConfig(srdf=str(page)))
    other = tmp_path / "other.srdf"
    other.write_text(
        '<robot name="r"><disable_collisions link1="arm_a" link2="arm_b" reason="Adjacent"/>'
        "</robot>"
    )
    with pytest.raises(InvalidParameterError, match="names no pair of panda's links"):
        Collisions(panda, config=CollisionConfig(srdf=str(other)))
    talos = Collisions(Robot.load("talos_arm"))
    assert talos.srdf is not None and talos.srdf.name == "talos.srdf" and talos.pairs


def test_a_huge_or_deeply_nested_cache_is_computed_again(two_link, tmp_path):
    """A cache file of 2 MB (a 300 MB one raised MemoryError) or nested 100,000 deep (a
    RecursionError) is damaged: the pairs are sampled again and the file rewritten."""
    Collisions(two_link, cache=tmp_path)
    path = next(tmp_path.glob("collision-pairs-*.json"))
    for junk in ('{"pairs": [' + "0," * 1_000_000 + "0]}", "[" * 100_000 + "]" * 100_000):
        path.write_text(junk)
        assert Collisions(two_link, cache=tmp_path).names == ["base – fore"]
        assert json.loads(path.read_text())["pairs"] == [["base", "fore"]]
