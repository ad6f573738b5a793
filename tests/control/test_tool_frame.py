"""The tool held in the world (tool_frame = "world"): R_d fixed whatever the path frame does,
its rate exact by finite differences, the error decaying at K_o, and a 104° turn of the path no
longer a wrist flip."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.app.scenario import Scenario

RNG = np.random.default_rng(11)
WORLD = ['control.tool_frame="world"']


def _assert_exact_rate(built, ds: float = 0.0) -> None:
    """q̈_ref of the built scenario's law against central differences of q̇_ref along (q̇, ṡ),
    at a perturbed start and ds (m) further along the path."""
    kin, robot = built.follower.kinematics, built.robot
    q = robot.integrate(built.follower.q0, RNG.uniform(-0.05, 0.05, robot.nv))
    qdot = RNG.normal(scale=0.2, size=robot.nv)
    s = built.s0 + ds
    out = kin(0.3, q, qdot, s)
    h = 1e-6
    plus = kin(0.3 + h, robot.integrate(q, qdot, h), qdot, s + h * out.sdot).qdot_ref
    minus = kin(0.3 - h, robot.integrate(q, qdot, -h), qdot, s - h * out.sdot).qdot_ref
    fd = (plus - minus) / (2 * h)
    np.testing.assert_allclose(out.qddot_ref, fd, atol=1e-6 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("name", ["panda-helix-pose", "ur5-helix-pose"])
def test_qddot_ref_with_the_tool_held_in_the_world_is_exact(name):
    _assert_exact_rate(Scenario.load(name, WORLD).build())


@pytest.mark.slow
def test_the_tool_keeps_its_start_rotation_in_the_world():
    run = Scenario.load("ur5-helix-pose", [*WORLD, "simulation.duration=8.0"]).run()
    R = run["R_tool"]
    turn = [np.linalg.norm(np.arccos(np.clip((np.trace(R[0].T @ Rk) - 1) / 2, -1, 1))) for Rk in R]
    assert max(turn) < 5e-3  # rad (the transient of the position error), while the frame turns
    S = run["S"]
    frame_turn = np.arccos(np.clip((np.trace(S[0].T @ S[-1]) - 1) / 2, -1, 1))
    assert frame_turn > 0.5  # the path frame did turn
    assert np.linalg.norm(run["e_xi"][-1]) < 0.1 * np.linalg.norm(run["e_xi"]).max()


@pytest.mark.slow
def test_a_world_rotation_given_as_a_matrix_is_held():
    down = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]  # tool z pointing down
    over = [*WORLD, f"control.tool_rotation={down}", "simulation.duration=6.0"]
    run = Scenario.load("panda-helix-pose", over).run()
    e = np.linalg.norm(run["e_o"], axis=1)
    # the digital controller decays it to its floor (7.5e-5 rad at 6 s from 4e-4)
    assert e[0] > 1e-4 and e[-1] < 2e-4
    ideal = Scenario.load("panda-helix-pose", [*over, "simulation.loop=continuous"]).run()
    e = np.linalg.norm(ideal["e_o"], axis=1)
    assert e[-1] < 0.1 * e[0]  # the law's decay
    z = run["R_tool"][-1][:, 2]
    assert z @ np.array([0.0, 0.0, -1.0]) > np.cos(1e-3)


def _up_normal() -> list[float]:
    """N1(0) for the engraving: the table's normal made orthogonal to T(0) (the part starts down
    a helix)."""
    t0 = Scenario.load("ur5-gcode-engrave").make_curve().jet(np.array([0.0]), 1)[1][0]
    n = np.array([0.0, 0.0, 1.0]) - t0[2] * t0
    return (n / np.linalg.norm(n)).tolist()


TANGENT = [
    'control.tool_frame="path"',
    'control.tool_rotation="tangent"',
    "control.tool_lead=0.2",
    "control.tool_tilt=0.1",
    f"frame.n1_0={_up_normal()}",  # M1: the table's normal, up
]


def test_qddot_ref_with_a_tangent_tool_is_exact():
    _assert_exact_rate(Scenario.load("ur5-gcode-engrave", TANGENT).build(), ds=0.05)


PLANAR = """G21 G90 G17
G0 X0 Y0 Z0
G1 X40 F600
G3 X60 Y20 I0 J20
G1 Y40
G3 X40 Y60 R20
G1 X0
"""


@pytest.mark.slow
def test_a_tangent_tool_leads_and_tilts_as_asked(tmp_path):
    from pathctl.control.kinematic_config import tangent_rotation

    R = tangent_rotation(0.2, 0.1)
    assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    # tool z against −M1: cos = cos(lead) cos(tilt); tool x stays in the T-M1 plane tilted by lead
    assert R[:, 2] @ np.array([0.0, -1.0, 0.0]) == pytest.approx(np.cos(0.2) * np.cos(0.1))
    assert tangent_rotation(0.0, 0.0) @ np.array([0.0, 0.0, 1.0]) == pytest.approx([0, -1, 0])
    (tmp_path / "part.nc").write_text(PLANAR)  # level: M1 stays on the table's normal
    file = tmp_path / "s.toml"
    file.write_text('extends = "ur5-gcode-engrave"\n[path]\nfile = "part.nc"\n')
    over = [*TANGENT[:-1], "frame.n1_0=[0.0, 0.0, 1.0]", "simulation.duration=8.0"]
    run = Scenario.load(file, over).run()
    S, Rt = run["S"][-1], run["R_tool"][-1]
    angle = np.arccos(np.clip(Rt[:, 2] @ -S[:, 1], -1, 1))
    assert angle == pytest.approx(np.arccos(np.cos(0.2) * np.cos(0.1)), abs=2e-3)
    assert Rt[:, 0] @ S[:, 0] > 0.9  # x along the direction of travel


def _axis_scenario(extra=()):
    # the engraving with the tool's axis held down and its rotation about it left free
    from pathctl.app.scenario import Scenario as S

    sc = S.load("ur5-gcode-engrave", list(extra))
    return sc.replace(control={"tool_rotation": None, "tool_axis": [0.0, 0.0, -1.0]})


def test_qddot_ref_of_the_axis_task_is_exact():
    _assert_exact_rate(_axis_scenario().build(), ds=0.05)


@pytest.mark.slow
def test_the_axis_task_holds_the_tool_down_and_leaves_its_spin_free():
    run = _axis_scenario().run()
    assert run.status == "completed"
    z = run["R_tool"][:, :, 2]
    tilt = np.arccos(np.clip(-z[:, 2], -1.0, 1.0))
    assert tilt.max() < 1e-4  # placed with the tool down, it stays down
    # the digital controller: a torque held over 1 ms leaves errors of first order in T (5e-5 m)
    assert np.linalg.norm(run["e_xi"], axis=1).max() < 1e-4
    x = run["R_tool"][:, :, 0]
    spin = np.arctan2(x[:, 1], x[:, 0])
    assert np.ptp(np.unwrap(spin)) > 1e-3  # the rotation about the axis is not held


def test_tool_axis_and_tool_rotation_together_are_refused():
    from pathctl.control import KinematicConfig
    from pathctl.exceptions import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="tool_rotation .a 6-D pose task. or tool_axis"):
        KinematicConfig(tool_rotation="initial", tool_axis=[0.0, 0.0, 1.0])


@pytest.mark.slow
def test_a_104_degree_turn_is_no_wrist_flip_with_the_tool_held_in_the_world():
    """A line-arc path with a 104° corner (its tangent turns by 76°): a tool held in the path
    frame turns with it (its x axis, along the travel, by those 76°; wrist 3 had swept 2.85 rad
    when place did not start it at its rotation); held in the world it stays down and the wrist
    barely moves."""
    import math

    ang = math.radians(104)
    corner = np.array([0.5, 0.1, 0.3])
    points = [
        (corner - [0.15, 0.0, 0.0]).tolist(),
        corner.tolist(),
        (corner + 0.15 * np.array([-math.cos(ang), math.sin(ang), 0.0])).tolist(),
    ]
    base = [
        'path.type="polyline"',
        f"path.points={points}",
        "path.blend_radius=0.03",
        "path.offset=[0.0, 0.0, 0.0]",
        'frame.variant="bishop-arbitrary"',
        "frame.n1_0=[0.0, 0.0, 1.0]",
        "initial.place=true",
        "initial.start=0.0",
        'pace.type="trapezoid"',
        "pace.v_max=0.05",
        "pace.a_max=0.1",
        "simulation.duration=10.0",
    ]
    turned = Scenario.load("ur5-helix-pose", [*base, 'control.tool_rotation="tangent"']).run()
    down = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]
    held = Scenario.load("ur5-helix-pose", [*base, *WORLD, f"control.tool_rotation={down}"]).run()
    x = turned["R_tool"][:, :, 0]  # the tool's x: along the travel
    heading = np.unwrap(np.arctan2(x[:, 1], x[:, 0]))
    assert abs(heading[-1] - heading[0]) == pytest.approx(math.pi - ang, abs=math.radians(0.5))
    assert np.ptp(held["q"][:, 5]) < 0.5 and np.ptp(held["q"][:, 4]) < 0.1
    z = held["R_tool"][:, :, 2]
    assert np.arccos(np.clip(-z[:, 2], -1, 1)).max() < 1e-4
    assert not held.summary()["joint_limit_violations"]


def test_place_starts_a_tangent_tool_at_its_lead_and_work_angles(tmp_path):
    """A UR5 seam with a 10° lead and a 30° work angle held to the path frame: place = true put
    the tool on r(0) but not at its rotation (2.66 rad off, swinging round); it now starts at
    S(0) R_rel, so that its z axis makes cos(lead) cos(work) with the seam's down, sin(lead)
    cos(work) along the travel and −sin(work) across."""
    import math

    (tmp_path / "seam.toml").write_text(
        'name = "seam"\nextends = "ur5-helix-pose"\n'
        '[path]\ntype = "line"\norigin = [0.45, -0.10, 0.25]\ndirection = [0.0, 1.0, 0.0]\n'
        "length = 0.2\noffset = [0.0, 0.0, 0.0]\n"
        '[frame]\nvariant = "bishop-arbitrary"\nn1_0 = [0.0, 0.0, 1.0]\n'
        '[control]\ntool_rotation = "tangent"\ntool_lead = 0.1745\ntool_tilt = 0.5236\n'
        '[pace]\ntype = "trapezoid"\nv_max = 0.02\na_max = 0.1\n'
        "[initial]\nplace = true\nstart = 0.0\n[simulation]\nduration = 0.5\n"
    )
    res = Scenario.load(tmp_path / "seam.toml").run()
    assert res.status == "completed", res.reason
    assert np.linalg.norm(res["e_o"], axis=1).max() < 1e-4  # was 2.66 rad at t = 0
    z = res["R_tool"][0][:, 2]
    lead, work = 0.1745, 0.5236
    travel, up, across = np.array([0, 1.0, 0]), np.array([0, 0, 1.0]), np.array([1.0, 0, 0])
    assert z @ -up == pytest.approx(math.cos(lead) * math.cos(work), abs=1e-6)
    assert z @ travel == pytest.approx(math.sin(lead) * math.cos(work), abs=1e-6)
    assert z @ across == pytest.approx(-math.sin(work), abs=1e-6)
    assert np.linalg.norm(res["e_xi"][0]) < 1e-9 and res["s"][0] == 0.0
