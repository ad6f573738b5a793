"""SVG drawings: the document's units, lines and circular arcs exact, Béziers through svgelements'
own points, the y axis flipped, a work frame, errors naming what is wrong, and a drawing run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.svg import read_svg

HEAD = '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="60mm" viewBox="0 0 100 60">'


def _doc(tmp_path: Path, body: str, head: str = HEAD) -> Path:
    file = tmp_path / "d.svg"
    file.write_text(f"{head}{body}</svg>")
    return file


def test_lines_and_arcs_are_exact_in_the_documents_units(tmp_path):
    file = _doc(tmp_path, '<path d="M 10 50 L 50 50 A 10 10 0 0 0 60 40 L 60 10"/>')
    path = read_svg(file)
    assert abs(path.s_max - (0.040 + math.pi * 0.010 / 2 + 0.030)) < 1e-12
    assert np.allclose(path(np.array([0.0])), [[0.010, -0.050, 0.0]], atol=1e-12)  # y up
    assert np.allclose(path(np.array([path.s_max])), [[0.060, -0.010, 0.0]], atol=1e-12)
    inch = _doc(
        tmp_path,
        '<path d="M 0 0 L 1 0"/>',
        '<svg xmlns="http://www.w3.org/2000/svg" width="2in" height="1in" viewBox="0 0 2 1">',
    )
    assert read_svg(inch).s_max == pytest.approx(0.0254, rel=1e-6)


def test_beziers_follow_svgelements_points(tmp_path):
    import svgelements as se

    d = "M 10 50 C 10 20 40 20 50 30 Q 60 40 70 30"
    path = read_svg(_doc(tmp_path, f'<path d="{d}"/>'), spacing=0.5e-3)
    segments = [s for s in se.Path(d) if not isinstance(s, se.Move)]
    exact = sum(float(s.length()) for s in segments) * 1e-3  # user units are mm here
    assert path.s_max == pytest.approx(exact, rel=1e-7)
    for seg in segments:  # every point svgelements puts on the curve is on the path
        for t in (0.13, 0.5, 0.77):
            p = seg.point(t)
            target = np.array([p.x * 1e-3, -p.y * 1e-3, 0.0])
            s = np.linspace(0.0, path.s_max, 20001)
            assert np.linalg.norm(path(s) - target, axis=1).min() < 2e-6
    assert path.smoothness >= 1


def test_a_work_frame_places_the_drawing_on_a_tilted_board(tmp_path):
    from pathctl.paths.segments import WorkFrame, rpy_matrix

    file = _doc(tmp_path, '<path d="M 0 0 L 40 0 A 10 10 0 0 0 50 -10"/>')
    R = rpy_matrix(0.0, -0.5, 0.0)
    origin = np.array([0.3, 0.0, 0.55])
    flat = read_svg(file)
    board = WorkFrame(origin=tuple(origin), rpy=(0.0, -0.5, 0.0), scale=2.0).place(flat)
    assert board.s_max == pytest.approx(2 * flat.s_max)
    s = np.linspace(0.0, flat.s_max, 9)
    assert np.allclose(board(2 * s), (2 * flat(s)) @ R.T + origin, atol=1e-12)
    with pytest.deprecated_call():  # the placing keywords of the last release
        old = read_svg(file, R=R, origin=origin, scale=2.0)
    assert np.allclose(old(2 * s), board(2 * s), atol=1e-12)


def test_corners_blend_between_lines_and_are_refused_elsewhere(tmp_path):
    square = _doc(tmp_path, '<path d="M 10 10 L 50 10 L 50 50"/>')
    with pytest.raises(InvalidParameterError, match="corner of 90° between segments of d.svg"):
        read_svg(square)
    assert read_svg(square, corner_radius=0.002).smoothness == 1
    kink = _doc(tmp_path, '<path d="M 10 10 L 50 10 Q 60 40 70 10"/>')
    with pytest.raises(InvalidParameterError, match="corner of 71.6° between segments of d.svg"):
        read_svg(kink)
    bridged = read_svg(kink, corner_radius=0.002)  # a line meeting a Bézier: a G2 bridge
    assert [level for _, level, _, _ in bridged.continuity()] == [2, 2]


def test_strokes_are_joined_by_straight_moves_when_asked(tmp_path):
    file = _doc(tmp_path, '<path d="M 10 50 C 10 20 40 20 50 30 M 60 30 L 90 30"/>')
    with pytest.raises(InvalidParameterError, match='2 subpaths .pen lifts.*subpaths = "join"'):
        read_svg(file)
    joined = read_svg(file, subpaths="join", corner_radius=0.002)
    assert joined.smoothness >= 1
    assert np.allclose(joined(np.array([joined.s_max])), [[0.090, -0.030, 0.0]], atol=1e-9)


@pytest.mark.parametrize(
    ("body", "kwargs", "fragment"),
    [
        ('<path id="a" d="M 0 0 L 1 0"/><path id="b" d="M 0 5 L 1 5"/>', {}, "holds 2 paths"),
        ('<path id="a" d="M 0 0 L 1 0"/>', {"path": "c"}, "no path with id 'c'; its paths: 'a'"),
        ('<path d="M 0 0 L 10 0 M 0 5 L 10 5"/>', {}, "2 subpaths"),
    ],
)
def test_documents_that_are_not_one_stroke_are_refused(tmp_path, body, kwargs, fragment):
    with pytest.raises(InvalidParameterError, match=fragment):
        read_svg(_doc(tmp_path, body), **kwargs)


def test_a_missing_or_broken_document_is_one_line(tmp_path):
    with pytest.raises(InvalidParameterError, match="no SVG file at"):
        read_svg(tmp_path / "none.svg")
    broken = tmp_path / "b.svg"
    broken.write_text("<svg><path d='M 0 0 L")
    with pytest.raises(InvalidParameterError, match="not an SVG document"):
        read_svg(broken)


@pytest.mark.slow
def test_panda_draws_the_shipped_stroke_on_a_tilted_board():
    # the digital controller on a plant with the URDF's damping, which the law feeds forward:
    # errors of first order in its 1-ms period (2.4e-5 m at the most)
    run = Scenario.load("panda-svg-board", ["control.friction=true"]).run()
    assert run.status == "completed"
    assert np.linalg.norm(run["e_xi"], axis=1).max() < 1e-4
    path = Scenario.load("panda-svg-board").make_curve()
    assert run["s"][-1] == pytest.approx(path.s_max, abs=1e-4)  # to the stroke's end, at rest
    normal = np.array([-np.sin(0.5), 0.0, np.cos(0.5)])  # the board's normal
    offsets = (run["p"] - np.array([0.30, 0.0, 0.55])) @ normal
    assert np.abs(offsets).max() < 5e-5  # the pen stays on the board (2.1e-5 m, sampled)


def test_a_document_is_read_the_same_from_its_file_or_its_text(tmp_path):
    file = _doc(tmp_path, '<path d="M 0 0 L 40 0 A 10 10 0 0 0 50 -10"/>')
    from_file, from_text = read_svg(file), read_svg(file.read_text())
    s = np.linspace(0.0, from_file.s_max, 7)
    assert np.array_equal(from_file(s), from_text(s))
    with pytest.raises(InvalidParameterError, match="read_svg has no setting colour"):
        read_svg(file, colour="red")


def test_a_scaled_drawing_keeps_its_corner_radius_and_spacing_in_world_metres(tmp_path):
    """The scenario's corner_radius (m) is the world's whatever the work frame's scale."""
    from pathctl.paths.svg import SvgConfig

    file = _doc(tmp_path, '<path d="M 10 10 L 50 10 L 50 50"/>')
    for scale in (1.0, 3.0):
        path = SvgConfig(file=str(file), corner_radius=0.002, scale=scale).build()
        radii = [p.radius for p in path.pieces if p.radius > 0]
        assert radii == [pytest.approx(0.002, rel=1e-12)]
