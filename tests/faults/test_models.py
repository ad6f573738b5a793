"""A robot's impossible physics refused at load, naming the part, and paths that cannot be
followed (a B-spline that turns back) refused with the way out.

From the third fault pass; each case runs what a user runs (the installed CLI, or pathctl's
functions) and checks what is left behind.
"""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.exceptions import PathctlError, RobotModelError
from pathctl.robot import Robot
from tests.conftest import ARM4
from tests.helpers import (
    assert_bad_input,
    run_cli,
    write_scenario,
)

# -- 6. a robot's physics ----------------------------------------------------------------------

_HAND = '<inertia ixx="0.001" iyy="0.001" izz="0.0002" ixy="0" ixz="0" iyz="0"/>'


@pytest.mark.parametrize(
    ("old", "new", "what"),
    [
        ('<mass value="0.5"/>', '<mass value="-0.5"/>', "link 'hand' has negative mass"),
        (
            _HAND,
            _HAND.replace('ixx="0.001"', 'ixx="nan"'),
            "link 'hand' has an inertia that is not",
        ),
        (_HAND, _HAND.replace('ixy="0"', 'ixy="0.01"'), "link 'hand' has an inertia that is not"),
        (_HAND, _HAND.replace('izz="0.0002"', 'izz="0.01"'), "triangle inequality"),
        (
            '<axis xyz="0 1 0"/>\n    <limit lower="-2.0"',
            '<axis xyz="0 0 0"/>\n    <limit lower="-2.0"',
            "joint 'wrist' has the axis",
        ),
        ('lower="-2.5" upper="2.5"', 'lower="2.5" upper="-2.5"', "joint 'elbow' has lower = 2.5"),
        ('effort="10" velocity="3.0"', 'effort="-10" velocity="3.0"', "negative effort"),
    ],
)
def test_impossible_physics_is_refused_at_load_naming_the_part(tmp_path, old, new, what):
    text = ARM4.read_text()
    assert old in text
    (tmp_path / "arm.urdf").write_text(text.replace(old, new, 1))
    with pytest.raises(RobotModelError, match=what.replace("(", r"\(")):
        Robot.from_urdf(tmp_path / "arm.urdf", "tip")
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
    )
    assert_bad_input(run_cli("run", "s.toml", cwd=tmp_path, timeout=60), what)


def test_every_shipped_and_example_robot_passes_the_physics_check():
    for name in ("rtr", "ur3", "ur5", "panda", "kinova", "talos_arm"):
        Robot.load(name)
    Robot.load("baxter", frame="left_gripper")  # two arms and a head: the frame is not implied


# -- 7. paths ----------------------------------------------------------------------------------


def test_a_b_spline_that_turns_back_is_refused(tmp_path):
    write_scenario(
        tmp_path / "s.toml",
        extends="default",
        path={
            "type": "bspline",
            "points": [[1, 0, 0], [1.2, 0, 0], [1.4, 0, 0], [1.2, 0, 0], [1, 0, 0]],
        },
    )
    assert_bad_input(run_cli("run", "s.toml", cwd=tmp_path, timeout=60), "cusp")


def test_the_suggested_n1_0_is_accepted(tmp_path):
    from pathctl.frames import make_frame
    from pathctl.paths import Line

    line = Line([1.2, -1.0, 0.3], [0.3, 1.0, 0.2], s_min=0.0, s_max=2.0)
    with pytest.raises(PathctlError, match="n1_0 = ") as caught:
        make_frame("bishop-from-sf", line)
    text = str(caught.value).split("n1_0 = ")[1].split("]")[0] + "]"
    n1 = [float(x) for x in text.strip("[]").split(",")]
    frame = make_frame("bishop-arbitrary", line, n1_0=n1)
    assert abs(np.linalg.norm(frame(0.5).S[:, 1]) - 1) < 1e-12


# -- inputs bounded in size before they are parsed ----------------------------------------------


def test_inputs_past_their_size_are_refused_before_parsing(tmp_path):
    """A URDF with a 17 MiB comment (a 100 MB one kept urdfdom busy past 120 s, deaf to
    SIGTERM), an SVG and a G-code program past 16 MiB, a point table of 20,001 points and a
    program of 50,001 moves: each refused in one line naming the file and the bound (the size
    read before the parser runs)."""
    from pathctl.exceptions import InvalidParameterError
    from pathctl.files import MAX_INPUT_BYTES
    from pathctl.paths.gcode import MAX_MOVES, read_gcode
    from pathctl.paths.registry import MAX_POINTS, load_points
    from pathctl.paths.svg import read_svg
    from pathctl.robot import Robot

    pad = "x" * (MAX_INPUT_BYTES + 1024)
    urdf = tmp_path / "big.urdf"
    urdf.write_text(f'<robot name="r"><!-- {pad} --><link name="base"/></robot>')
    svg = tmp_path / "big.svg"
    svg.write_text(f'<svg xmlns="http://www.w3.org/2000/svg"><!-- {pad} --></svg>')
    program = tmp_path / "big.nc"
    program.write_text(f"({pad})\nG1 X1\n")
    for call, name in (
        (lambda: Robot.from_urdf(urdf), "big.urdf"),
        (lambda: read_svg(svg), "big.svg"),
        (lambda: read_gcode(program), "big.nc"),
    ):
        with pytest.raises(InvalidParameterError, match=rf"{name} is 16\.\d MiB, past the 16 MiB"):
            call()
    table = tmp_path / "many.csv"
    table.write_text("".join(f"{i},0,0\n" for i in range(MAX_POINTS + 1)))
    with pytest.raises(InvalidParameterError, match=f"holds {MAX_POINTS + 1} points, past the"):
        load_points(str(table))
    table.write_text("0,0,0\n1,0,0\n")
    assert load_points(str(table)).shape == (2, 3)
    moves = "".join(f"G1 X{(i % 2) * 1e-3:.3f} Y{i * 1e-3:.3f}\n" for i in range(MAX_MOVES + 2))
    with pytest.raises(InvalidParameterError, match=f"more than {MAX_MOVES} moves"):
        read_gcode(moves, corner_radius=1e-5)


@pytest.mark.parametrize(
    ("shape", "why"),
    [
        ('<box size="0.1 nan 0.1"/>', "box size = '0.1 nan 0.1'"),  # urdfdom: 12 lines, dropped
        ('<box size="0.1 0.0 0.1"/>', "box size"),  # flat: coal's QhullError
        ('<sphere radius="-0.05"/>', "sphere radius = '-0.05'"),
        ('<cylinder radius="0.02" length="inf"/>', "cylinder radius = '0.02', length = 'inf'"),
    ],
)
def test_a_collision_shape_that_is_not_positive_and_finite_is_refused(tmp_path, shape, why):
    """A NaN in a ``<collision>`` box made urdfdom print twelve ``Error:`` lines and drop the
    element, and the run checked 3 pairs instead of 5 with exit 0; a flat box stopped coal with
    a QhullError. Each is refused in one line naming the link and the shape."""
    from pathctl.exceptions import RobotModelError
    from pathctl.robot import Robot
    from tests.conftest import ARM4

    text = ARM4.read_text()
    link = text.index("<link ")
    at = text.index(">", link) + 1  # inside the first link
    element = f"<collision><geometry>{shape}</geometry></collision>"
    (tmp_path / "arm.urdf").write_text(text[:at] + element + text[at:])
    with pytest.raises(RobotModelError, match=f"<collision> {why}.*positive finite"):
        Robot.from_urdf(tmp_path / "arm.urdf", "tip")


# -- meshes and URDFs that the C++ libraries misread or explain in many lines ------------------


def _stl(path, triangles: np.ndarray) -> None:
    """An ASCII STL of ``triangles`` (n, 3, 3)."""
    facets = "".join(
        "facet normal 0 0 0\nouter loop\n"
        + "".join(f"vertex {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in tri)
        + "endloop\nendfacet\n"
        for tri in triangles
    )
    path.write_text(f"solid m\n{facets}endsolid m\n")


def _cylinder(sides: int) -> np.ndarray:
    """A closed cylinder of radius 1 and height 1 as triangles, its ends fans about a rim point."""
    t = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t), np.zeros(sides)]
    top = ring + [0.0, 0.0, 1.0]
    tris = []
    for k in range(sides):
        n = (k + 1) % sides
        tris += [(ring[k], ring[n], top[n]), (ring[k], top[n], top[k])]
        if 0 < k < sides - 1:
            tris += [(ring[0], ring[n], ring[k]), (top[0], top[k], top[n])]
    return np.array(tris)


def test_a_fine_cylinder_mesh_is_an_obstacle_and_a_cone_tip_is_refused_in_one_line(tmp_path):
    """coal holds 255 neighbours a vertex; qhull cut a flat end into a fan, so a cylinder of 300
    sides was refused as "flat or degenerate" (coal's "Too many neighbors"). Its ends are now
    strips; a vertex where 300 facets truly meet is refused saying so."""
    import coal

    from pathctl.exceptions import InvalidParameterError
    from pathctl.robot.obstacles import Obstacle

    _stl(tmp_path / "pipe.stl", _cylinder(300))
    pipe = Obstacle(name="pipe", shape="mesh", mesh=str(tmp_path / "pipe.stl")).geometry()
    ball, where = coal.Sphere(0.1), coal.Transform3s()
    where.setTranslation(np.array([3.0, 0.0, 0.5]))
    gap = coal.distance(
        pipe, coal.Transform3s(), ball, where, coal.DistanceRequest(), coal.DistanceResult()
    )
    assert gap == pytest.approx(3.0 - 1.0 - 0.1, abs=1e-9)  # a rim vertex faces +x
    t = np.linspace(0.0, 2 * np.pi, 300, endpoint=False)
    rim = np.c_[np.cos(t), np.sin(t), np.zeros(300)]
    apex = np.array([0.0, 0.0, 1.0])
    cone = np.array([(rim[k], rim[(k + 1) % 300], apex) for k in range(300)])
    cone = np.vstack([cone, [(rim[0], rim[k + 1], rim[k]) for k in range(1, 299)]])
    _stl(tmp_path / "cone.stl", cone)
    with pytest.raises(
        InvalidParameterError,
        match=r"obstacle 'c': the mesh .*cone.stl: its convex hull has a vertex, at \(0, 0, 1\) m,"
        " where 300 facets meet, past the 255",
    ):
        Obstacle(name="c", shape="mesh", mesh=str(tmp_path / "cone.stl")).geometry()


def test_flat_broken_and_oversized_meshes_are_one_line(tmp_path):
    from pathctl.exceptions import InvalidParameterError
    from pathctl.robot.obstacles import Obstacle

    _stl(
        tmp_path / "flat.stl",
        np.array([[(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(1, 0, 0), (1, 1, 0), (0, 1, 0)]]),
    )
    (tmp_path / "broken.stl").write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n")
    with open(tmp_path / "huge.stl", "wb") as f:
        f.truncate(17 * 2**20)  # sparse: the size is read, never the bytes
    for file, why in (
        ("flat.stl", "its points span no volume"),
        ("broken.stl", "does not load (Could not load resource"),
        ("huge.stl", "mesh huge.stl is 17.0 MiB, past the 16 MiB"),
    ):
        with pytest.raises(InvalidParameterError) as info:
            Obstacle(name="o", shape="mesh", mesh=str(tmp_path / file)).geometry()
        message = str(info.value)
        assert why in message and "\n" not in message and "From file" not in message, message


@pytest.mark.parametrize(
    ("edit", "why"),
    [
        (
            ('<origin xyz="0 0 0.3"/>', '<origin xyz="0 nan 0.3"/>'),
            "Unable to parse component [nan] to a double",
        ),
        (('<child link="tip"/>', '<child link="nolink"/>'), "child link [nolink] of joint"),
    ],
)
def test_urdfdoms_reasons_are_one_line_without_its_source_lines(tmp_path, edit, why):
    """urdfdom wrote its reasons as 'Error:' lines, each with the C++ file and line, and pinocchio
    then said only "does not contain a valid URDF model"; the reason is now the error's line."""
    text = ARM4.read_text()
    assert edit[0] in text
    (tmp_path / "arm.urdf").write_text(text.replace(edit[0], edit[1], 1))
    done = run_cli("robot", "./arm.urdf", cwd=tmp_path, timeout=60)
    assert_bad_input(done, why)
    assert "Error:" not in done.stderr and ".cpp" not in done.stderr


def test_a_kinematic_loop_and_a_500_joint_chain_are_refused_before_pinocchio(tmp_path):
    """A loop made pinocchio say "Model does not have any body named l3" of a link the file has;
    a chain of 500 joints took `pathctl robot` to 8 GB."""
    text = ARM4.read_text()
    at = text.rindex("</robot>")
    loop = '<joint name="back" type="fixed"><parent link="tip"/><child link="upper_arm"/></joint>'
    assert '<link name="upper_arm"' in text
    (tmp_path / "loop.urdf").write_text(text[:at] + loop + text[at:])
    assert_bad_input(
        run_cli("robot", "./loop.urdf", cwd=tmp_path, timeout=60),
        "link 'upper_arm' is the child of two joints",
        "a kinematic loop",
    )
    links = "".join(f'<link name="l{k}"/>' for k in range(501))
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for k in range(500)
    )
    (tmp_path / "chain.urdf").write_text(f'<robot name="c">{links}{joints}</robot>')
    assert_bad_input(
        run_cli("robot", "./chain.urdf", cwd=tmp_path, timeout=60),
        "has 500 moving joints, past the 100",
    )


def test_a_link_whose_collision_mesh_is_flat_is_named(tmp_path):
    """A flat ``<collision>`` mesh stopped the collision model with a QhullError traceback."""
    from pathctl.robot.geometry import robot_geometry

    _stl(tmp_path / "plate.stl", np.array([[(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0)]]))
    text = ARM4.read_text()
    at = text.index(">", text.index('<link name="forearm"')) + 1
    mesh = '<collision><geometry><mesh filename="plate.stl"/></geometry></collision>'
    (tmp_path / "arm.urdf").write_text(text[:at] + mesh + text[at:])
    robot = Robot.from_urdf(tmp_path / "arm.urdf", "tip")
    with pytest.raises(
        RobotModelError,
        match="arm.urdf: link 'forearm''s collision geometry: its points span no volume",
    ):
        robot_geometry(robot)


def test_a_mesh_is_read_once_until_it_changes(tmp_path):
    """The fault pass saw coal open one obstacle's mesh 42 times in a run."""
    import os

    from pathctl.robot.obstacles import Obstacle

    _stl(tmp_path / "pipe.stl", _cylinder(40))
    pipe = Obstacle(name="pipe", shape="mesh", mesh=str(tmp_path / "pipe.stl"))
    first = pipe.geometry()
    assert pipe.geometry() is first and pipe.extent() > 0 and pipe.geometry() is first
    _stl(tmp_path / "pipe.stl", 2.0 * _cylinder(40))  # edited: read again
    os.utime(tmp_path / "pipe.stl", ns=(1, 1))
    again = pipe.geometry()
    assert again is not first
    assert np.abs(np.array(again.points())).max() == pytest.approx(2.0, abs=1e-6)


def test_a_cpp_error_is_said_without_its_source_lines():
    from pathctl.exceptions import native_message

    coal_says = ValueError(
        "From file: /project/src/mesh_loader/assimp.cpp\nin function: void load()\nat line: 91\n"
        "message: Could not load resource m.stl\nSTL: Invalid number of vertices\n"
    )
    assert (
        native_message(coal_says)
        == "Could not load resource m.stl; STL: Invalid number of vertices"
    )
    assert (
        native_message(ValueError("a name 'x\ny' kept")) == "a name 'x\ny' kept"
    )  # not C++: as is
