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
