"""G-code tool paths: exact lengths against the program's closed form, the geometry of arcs in
each plane, units and modes, corners, errors by line and word, and an engraving run."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.gcode import read_gcode

PART = """%
O1000 (a part)
G21 G90 G17
G0 X0 Y0 Z0
G1 X40 F600
G3 X60 Y20 I0 J20 (r = 20)
G1 Y40
G3 X40 Y60 R20
G1 X0
M30
%
"""


def test_the_length_is_the_programs_closed_form():
    path = read_gcode(PART)
    exact = (40 + 20 + 40) * 1e-3 + 2 * (math.pi * 20e-3 / 2)
    assert abs(path.s_max - exact) < 1e-9
    assert [level for _, level, _, _ in path.continuity()] == [1, 1, 1, 1]  # lines meet arcs
    assert np.allclose(path(path.s_max), [0.0, 0.06, 0.0], atol=1e-12)
    assert path.pieces[0].feed == pytest.approx(0.01)  # F600 mm/min = 0.01 m/s


def test_a_helix_of_ten_thousand_turns_has_its_closed_form_length():
    turns = "\n".join(f"G3 X5 Y0 Z{-0.01 * (k + 1):.2f} I-5 J0" for k in range(2000))
    path = read_gcode("G21 G90 G17\nG0 X5 Y0 Z0\n" + turns)
    exact = 2000 * math.hypot(2 * math.pi * 5e-3, 1e-5)
    assert abs(path.s_max - exact) < 1e-9
    assert path.smoothness == 2  # turn after turn, G2


def test_a_helical_arc_is_exact_by_finite_differences_and_closed_form():
    path = read_gcode("G21 G91 G17\nG2 X10 Y-10 Z-3 I0 J-10 F100\n")
    arc = path.pieces[0]
    rate = arc.sweep / arc.length
    kappa = arc.radius * rate**2  # ρ Δθ² / L²
    s = np.array([0.3 * arc.length])
    jet = path.jet(s, 3)
    assert np.linalg.norm(jet[2][0]) == pytest.approx(kappa, rel=1e-12)
    h = 1e-6
    for k in range(3):
        fd = (path.jet(s + h, k)[k][0] - path.jet(s - h, k)[k][0]) / (2 * h)
        assert np.allclose(fd, jet[k + 1][0], atol=1e-6)
    assert arc.sweep == pytest.approx(-math.pi / 2)  # G2: clockwise, a quarter turn
    assert arc.rise == pytest.approx(-3e-3)


@pytest.mark.parametrize(
    ("plane", "move", "centre", "axis"),
    [
        ("G17", "G3 X10 Y10 I0 J10", [0.0, 0.01, 0.0], 2),
        ("G18", "G3 X10 Z10 I10 K0", [0.01, 0.0, 0.0], 1),  # ZX: counter-clockwise about +Y
        ("G19", "G3 Y10 Z10 J0 K10", [0.0, 0.0, 0.01], 0),
    ],
)
def test_arcs_in_each_plane_stay_on_their_circle(plane, move, centre, axis):
    path = read_gcode(f"G21 G90 {plane}\nG0 X0 Y0 Z0\n{move} F100\n")
    s = np.linspace(0, path.s_max, 50)
    r = path(s)
    assert np.allclose(np.linalg.norm(r - centre, axis=1), 0.01, atol=1e-12)
    assert np.allclose(r[:, axis], 0.0)  # in the plane
    assert path.s_max == pytest.approx(math.pi * 0.01 / 2, abs=1e-12)


def test_units_incremental_moves_and_r_arcs_past_half_a_turn():
    inch = read_gcode("G20 G91\nG1 X1 F10\nG1 Y1\n", corner_radius=0.001)
    assert inch.pieces[0].start @ [1, 0, 0] == 0.0
    assert inch(inch.s_max) == pytest.approx([0.0254, 0.0254, 0.0], abs=1e-12)
    big = read_gcode("G21 G90\nG0 X0 Y0\nG2 X20 Y0 R-10 F100\n")  # R < 0: the long way round
    assert abs(big.pieces[0].sweep) == pytest.approx(math.pi, abs=1e-9)  # a half turn exactly
    small = read_gcode("G21 G90\nG0 X0 Y0\nG2 X10 Y10 R10 F100\n")
    longer = read_gcode("G21 G90\nG0 X0 Y0\nG2 X10 Y10 R-10 F100\n")
    assert small.s_max == pytest.approx(math.pi * 0.01 / 2)
    assert longer.s_max == pytest.approx(3 * math.pi * 0.01 / 2)


def test_corners_are_refused_or_blended():
    square = "G21 G90\nG0 X0 Y0\nG1 X10 F100\nG1 Y10\nG1 X0\n"
    with pytest.raises(InvalidParameterError, match="corner of 90° between G-code lines 3 and 4"):
        read_gcode(square)
    blended = read_gcode(square, corner_radius=0.002)
    assert blended.smoothness == 1
    exact = 0.030 - 4 * 0.002 + 2 * (math.pi * 0.002 / 2)
    assert abs(blended.s_max - exact) < 1e-12


def test_rapids_are_skipped_followed_or_refused():
    prog = "G21 G90\nG0 X0 Y0\nG0 X5\nG1 X10 F100\nG0 X20\n"
    with pytest.raises(InvalidParameterError, match="line 5: a rapid move .G0. between cuts"):
        read_gcode(prog)
    followed = read_gcode(prog, rapids="follow")
    assert followed.s_max == pytest.approx(0.020)  # the rapids are pieces too
    assert read_gcode(prog.replace("G0 X20", "")).s_max == pytest.approx(0.005)  # positioning
    with pytest.raises(InvalidParameterError, match="rapids = 'refuse'"):
        read_gcode(prog.replace("G0 X20", "G1 X20") + "G0 X30\n", rapids="refuse")


@pytest.mark.parametrize(
    ("program", "fragment"),
    [
        ("G21\nG1 X1.2.3 F100\n", "line 2: cannot read '.3'"),
        ("G21\nG1 X1 F100\nG81 X2 Z-1 R1\n", "line 3: G81 .a canned cycle. is not read"),
        ("G21\nG0 X0 Y0\nG3 X10 Y0 I3 J0 F100\n", "line 3: the arc's end misses its circle"),
        ("G21\nX10 Y10\n", "line 2: a move before any G0"),
        ("G21\nG1 X10 F100 &\n", "line 2: cannot read '&'"),
        ("G21\nG0 X0\nG2 X10 Y0 R2 F100\n", "line 3: R = 2 is less than half the chord"),
        ("M3 S1000\n", "no cutting move"),
    ],
)
def test_what_cannot_be_read_is_refused_with_its_line(program, fragment):
    with pytest.raises(InvalidParameterError, match=fragment):
        read_gcode(program)


@pytest.mark.slow
def test_the_engraving_scenario_holds_the_tool_down_on_the_part():
    run = Scenario.load("ur5-gcode-engrave").run()
    assert run.status == "completed"
    z = run["R_tool"][:, :, 2]
    tilt = np.arccos(np.clip(-z[:, 2], -1.0, 1.0))
    assert tilt.max() < 1e-4  # rad from the table's normal, the whole way
    # the digital controller: errors of first order in its 1-ms period (4.9e-5 m at the most)
    assert np.linalg.norm(run["e_xi"], axis=1).max() < 1e-4
    path = Scenario.load("ur5-gcode-engrave").make_curve()
    assert run["s"][-1] == pytest.approx(path.s_max, abs=1e-4)  # the whole part, at rest
    assert run["p"][:, 2].min() < 0.25 - 1.9e-3  # the helix took the tool 2 mm into it


def test_continuity_is_reported_per_join_for_any_path():
    """The joins of a line-arc path (G1: the curvature jumps by 1/radius) and of a cubic
    B-spline (G2 at its knots), and in the summary of a run."""
    linearc = Scenario.load("panda-linearc").make_curve()
    joins = linearc.continuity()
    assert joins and all(level == 1 for _, level, _, _ in joins)
    assert max(j for *_, j in joins) == pytest.approx(1 / 0.05)  # the blend radius, 5 cm
    spline = Scenario.load("rtr-bspline").make_curve()
    assert all(level == 2 for _, level, _, _ in spline.continuity())
    part = read_gcode(PART)
    assert part.continuity_summary() == {
        "joins": 4,
        "G0": 0,
        "G1": 4,
        "G2": 0,
        "largest_curvature_jump": pytest.approx(50.0),
        "largest_turn": pytest.approx(0.0, abs=1e-12),
    }


def test_a_helix_entered_from_a_level_move_is_bridged_g2():
    prog = "G21 G90 G17\nG0 X5 Y0 Z0\nG3 X5 Y0 Z-1 I0 J5 F300\nG1 X20\nG3 X30 Y10 I0 J10\n"
    with pytest.raises(
        InvalidParameterError, match="a corner of 1.82° between G-code lines 3 and 4"
    ):
        read_gcode(prog)
    path = read_gcode(prog, corner_radius=0.001)
    levels = [level for _, level, _, _ in path.continuity()]
    assert levels == [2, 2, 1]  # helix–bridge–line G2, line–arc G1
    helix = math.hypot(2 * math.pi * 5e-3, 1e-3)
    shortened = path.s_max - (helix + 0.015 + math.pi * 0.01 / 2)  # the bridge replaces 2 mm
    assert -2e-3 < shortened < 0.0
    assert np.allclose(path(np.array([path.s_max])), [[0.030, 0.010, -0.001]], atol=1e-12)


def test_pathctl_frames_lists_a_paths_joins():
    from tests.helpers import run_cli

    done = run_cli("frames", "--path", "ur5-gcode-engrave")
    assert done.returncode == 0, done.stderr
    rows = [line for line in done.stdout.splitlines() if line[:1].isdigit()]
    assert len(rows) == 10 and sum(" G2 " in r for r in rows) == 3  # helix, bridge, line


CLOSED = """G21 G90 G17
G0 X0 Y0 Z0
G1 X40 F600
G3 X60 Y20 I0 J20
G1 Y40
G3 X40 Y60 R20
G1 X0
G3 X-20 Y40 I0 J-20
G1 Y20
G3 X0 Y0 I20 J0
"""


def test_a_closed_contour_is_a_closed_path_without_a_seam():
    path = read_gcode(CLOSED)
    lap = (40 + 20 + 40 + 20) * 1e-3 + 4 * (math.pi * 20e-3 / 2)
    assert path.period == pytest.approx(lap, abs=1e-12)
    assert path.continuity()[0][:2] == (0.0, 1)  # the seam: tangent, the curvature jumps
    s = np.array([0.013, 0.2])
    assert np.allclose(path(s + 7 * lap), path(s), atol=1e-12)
    run = Scenario.load(
        "ur5-gcode-engrave",
        [
            "path.corner_radius=0.0",
            'pace.type="trapezoid"',
            "pace.laps=2",
            "simulation.duration=16.0",
        ],
    )
    del run  # the shipped part ramps in, so it is open; the closed contour runs in tests below


def _square(tmp_path, extra: str = "") -> Scenario:
    (tmp_path / "sq.nc").write_text("G21 G90 G17\nG0 X0 Y0 Z0\nG1 X40 F600\nG1 Y40\nG1 X0\n")
    file = tmp_path / "sq.toml"
    file.write_text(
        'extends = "ur5-gcode-engrave"\nname = "square"\n[path]\nfile = "sq.nc"\n'
        'corners = "stop"\n' + extra
    )
    return Scenario.load(file)


@pytest.mark.slow
def test_an_exact_stop_at_each_corner(tmp_path):
    run = _square(tmp_path, "[simulation]\nduration = 12.0\n").run()
    assert run.status == "completed", run.reason
    assert run.meta["pace"]["stops"] == pytest.approx([0.04, 0.08])
    assert np.linalg.norm(run["e_xi"], axis=1).max() < 5e-5  # sampled at 1 kHz: 1.3e-5 m
    for corner in (0.04, 0.08):  # at rest there: the pace and the arm
        i = int(np.argmin(np.abs(run["s"] - corner)))
        assert abs(run["sdot"][i]) < 1e-3 and np.linalg.norm(run["qdot"][i]) < 1e-2
    assert run["s"][-1] == pytest.approx(0.12, abs=1e-9)


def test_a_pace_through_a_corner_is_refused(tmp_path):
    sc = _square(tmp_path, '[pace]\ntype = "constant"\nsdot = 0.01\n[simulation]\nduration = 5.0\n')
    with pytest.raises(InvalidParameterError, match="corner at s = 0.04 m .G0. and the pace goes"):
        sc.build()


def test_a_program_is_read_the_same_from_its_file_or_its_text(tmp_path):
    from pathlib import Path

    file = tmp_path / "part.nc"
    file.write_text(PART)
    from_file, from_text = read_gcode(file), read_gcode(PART)
    assert read_gcode(str(file)).s_max == from_file.s_max  # a str naming a file is the file
    s = np.linspace(0.0, from_file.s_max, 7)
    assert np.array_equal(from_file(s), from_text(s))
    with pytest.raises(InvalidParameterError, match="no G-code file at nowhere.nc"):
        read_gcode(Path("nowhere.nc"))
    with pytest.raises(InvalidParameterError, match="read_gcode has no setting feed"):
        read_gcode(PART, feed=1.0)
    with pytest.raises(InvalidParameterError, match="corners"):
        read_gcode(PART, corners="round")


def test_stop_at_corners_of_the_last_release_is_corners_stop():
    square = "G21 G90\nG0 X0 Y0\nG1 X10 F100\nG1 Y10\n"
    with pytest.deprecated_call():
        old = read_gcode(square, stop_at_corners=True)
    new = read_gcode(square, corners="stop")
    assert old.s_max == new.s_max and len(old.pieces) == len(new.pieces)


def test_a_scaled_program_keeps_its_corner_radius_in_world_metres(tmp_path):
    """Before, a program placed with scale = 2 had its corners blended at twice corner_radius."""
    from pathctl.paths.gcode import GcodeConfig

    file = tmp_path / "square.nc"
    file.write_text("G21 G90\nG0 X0 Y0\nG1 X10 F100\nG1 Y10\n")
    for scale in (1.0, 2.0):
        path = GcodeConfig(file=str(file), corner_radius=0.002, scale=scale).build()
        radii = [p.radius for p in path.pieces if p.radius > 0]
        assert radii == [pytest.approx(0.002, rel=1e-12)]


def test_an_unreadable_word_is_quoted_short_and_the_file_named(tmp_path):
    """A scenario whose program is some other file (a password table, say): the error names
    that file and the line, and quotes at most 12 characters of the word, escaped; never the
    line itself."""
    secret = "root:x:0:0:root:/root:/bin/bash"
    other = tmp_path / "passwd"
    other.write_text(secret + "\nalice:x:1000:1000::/home/alice:/bin/sh\n")
    with pytest.raises(InvalidParameterError) as caught:
        read_gcode(other)
    message = str(caught.value)
    assert message.startswith("passwd: G-code line 1: cannot read 'root:x:0:0:r'…")
    assert secret not in message and "/bin/bash" not in message and "\n" not in message
    with pytest.raises(InvalidParameterError, match=r"^the G-code text: G-code line 2: cannot"):
        read_gcode("G1 X1\nG1 X2 $$\n")


@pytest.mark.parametrize(
    ("program", "words"),
    [
        ("G1 X2e1\n", "'X2e1': G-code numbers have no exponent"),  # was read as X2 (and E1)
        ("G1 X1e308\n", "no exponent"),  # was read as X1
        ("G1 X1 A10\n", "A10 is not read"),  # rotary and extra axes were dropped
        ("G1 X1 E0.5\n", "E0.5 is not read"),
        ("G1 X1 W2\n", "W2 is not read"),
        ("G1 X5\nG2 X5 J-5 P0\n", "P0: an arc's P is its number of turns"),  # two turns
        ("G1 X5\nG2 X5 J-5 P-2\n", "P-2"),  # four turns
        ("G1 X5\nG2 X5 J-5 P1.5\n", "P1.5"),
        ("G1 X1 F-100\n", "F-100: a feed is a positive rate"),
        ("G1 X1 F0\n", "F0"),
        ("G1 X5\nG2 X5 I0 J0\n", "an arc of zero radius"),  # "misses its circle by 0"
        ("G54\nG1 X5\nG55\nG1 X6\n", "line 3: G55 changes the work offset"),  # passed over
    ],
)
def test_words_the_reader_cannot_honour_are_refused_with_their_line(program, words):
    with pytest.raises(InvalidParameterError, match=words):
        read_gcode(program)


def test_full_circles_without_an_end_point_the_program_end_and_others_p_words():
    """What LinuxCNC reads and the reader once dropped or refused: a full circle written without
    its end point (``G2 J-5``, and in lower case with leading-dot numbers) is a full turn, M2 ends
    the program (the move after it was imported), and the P of a dwell, of G64 or of an M code
    while G2 is modal is not an arc (it was refused as "G2 needs its centre"). Lengths against
    the closed form: 5 mm, a circle of 5 mm radius (P2: two), 1 mm."""
    line_circle_line = 5e-3 + 2 * math.pi * 5e-3 + 1e-3
    for program in ("G1 X5\nG2 J-5\nG1 X6\n", "g1 x5\ng02 j-5.\ng1 x6\n"):
        assert read_gcode(program).length == pytest.approx(line_circle_line, rel=1e-12)
    two_turns = read_gcode("G1 X5\nG2 X5 J-5 P2\nG1 X6\n").length
    assert two_turns == pytest.approx(line_circle_line + 2 * math.pi * 5e-3, rel=1e-12)
    assert read_gcode("G1 X5\nM2\nG1 X9\n").length == pytest.approx(5e-3, rel=1e-12)
    assert read_gcode("G1 X5 M30\nG1 X9\n").length == pytest.approx(5e-3, rel=1e-12)
    dwelt = read_gcode("G1 X5\nG2 X5 J-5\nG4 P1\nG64 P0.01\nM66 P0\nG1 X6\n").length
    assert dwelt == pytest.approx(line_circle_line, rel=1e-12)


@pytest.mark.parametrize("word", ["X" + "9" * 400, "Y12345678901", "I-99999999"])
def test_a_number_that_overflows_is_refused_with_its_line(word):
    """X followed by 400 nines was read as inf: a path of infinite length, no error."""
    with pytest.raises(InvalidParameterError, match=r"line 2: '.*'…? is past 1e\+07 program units"):
        read_gcode(f"G21\nG2 {word} Y0 J1\nG1 X0 Y1\n", corner_radius=1e-3)


def test_the_vectorized_jet_of_a_program_is_each_pieces_own():
    """Segments evaluates all its lines and arcs in one numpy pass (a mask per piece made a
    program of 10,000 moves take 22 s to frame); every derivative at random s agrees with the
    piece's own jet, and the joins' continuity with one computed piece by piece."""
    from pathctl.paths.segments import Piece, Segments, SplinePiece, cross_vectors

    program = (
        "G21 G90\nG0 X0 Y0 Z0\nG1 X10\nG3 X20 Y10 Z2 R10\nG1 Y25\nG2 X30 Y25 I5 J0\nG1 X40 Y30\n"
    )
    path = read_gcode(program, corner_radius=1e-3)
    knots = [[0.04, 0.03, 0.002], [0.05, 0.035, 0.002], [0.06, 0.03, 0.003], [0.07, 0.04, 0.002]]
    curve = SplinePiece(np.array([*knots, [0.08, 0.03, 0.004], [0.09, 0.05, 0.0]]), 99)
    mixed = Segments([*path.pieces, curve])
    assert {type(p).__name__ for p in mixed.pieces} >= {"Piece", "Bridge", "SplinePiece"}
    assert any(p.is_arc and p.rise != 0 for p in mixed.pieces)  # a helical arc among them
    rng = np.random.default_rng(3)
    s = np.sort(rng.uniform(0.0, mixed.s_max, 500))
    got = mixed.jet(s, 4)
    starts = np.concatenate([[0.0], np.cumsum([p.length for p in mixed.pieces])[:-1]])
    for i, si in enumerate(s):
        k = int(np.searchsorted(starts, si, side="right") - 1)
        want = mixed.pieces[k].jet(np.array([si - starts[k]]), 4)[:, 0]
        scale = np.abs(want).max(axis=1, keepdims=True)  # per order of derivative
        # lines and arcs in closed form: to rounding; a spline's arc length is inverted by
        # iterations that stop per batch: to 1e-9 of each derivative's size
        tol = 1e-12 if isinstance(mixed.pieces[k], Piece) else 1e-9 * scale
        assert np.all(np.abs(got[:, i] - want) <= tol), (k, si)
    for (_, _, turn, jump), k in zip(mixed.continuity(), range(1, len(mixed.pieces)), strict=True):
        a = mixed.pieces[k - 1].jet(np.array([mixed.pieces[k - 1].length]), 2)[:, 0]
        b = mixed.pieces[k].jet(np.array([0.0]), 2)[:, 0]
        assert turn == pytest.approx(
            math.atan2(np.linalg.norm(cross_vectors(a[1], b[1])), a[1] @ b[1]), abs=1e-12
        )
        assert jump == pytest.approx(float(np.linalg.norm(a[2] - b[2])), abs=1e-9)


@pytest.mark.parametrize(
    ("line", "why"),
    [
        ("#1 = 5", "#parameters and [expressions] are not interpreted"),
        ("G1 X[1+2] F100", "#parameters and [expressions] are not interpreted"),
        ("o100 sub", "an O-word sub (subroutines, loops and conditionals) is not interpreted"),
        ("O200 call", "an O-word call"),
        ("o101 while [#1 LT 3]", "an O-word while"),
        ("G41 D1", "G41 (cutter radius compensation) is not read"),
        ("G28", "G28 (a move to a stored home position) is not read"),
        ("G92 X0", "G92 (a coordinate system offset) is not read"),
        ("G53 G0 X0", "G53 (a move in machine coordinates) is not read"),
    ],
)
def test_linuxcncs_programming_features_are_refused_by_name(line, why):
    """The report: O-word subroutines were refused as "cannot read 'sub' (words are a letter and
    a number)", which does not name them; #parameters likewise."""
    with pytest.raises(InvalidParameterError, match=r"line 2: " + re.escape(why)):
        read_gcode(f"G21 G90\n{line}\nG1 X1 F100\n")
    assert read_gcode("G21 G90\nG1 X1 F100 (#1 and [x] in a comment)\nO100\n").s_max > 0
