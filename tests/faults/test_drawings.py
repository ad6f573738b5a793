"""SVG drawings a user brings, or an attacker crafts: transforms and units read as a browser
would, or refused with one line naming the element; bombs and overflows bounded before any work."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pathctl.exceptions import InvalidParameterError
from pathctl.paths import svg
from pathctl.paths.svg import read_svg

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def _doc(body: str, size: str = 'width="100mm" height="100mm" viewBox="0 0 100 100"') -> str:
    return f"<svg {NS} {size}>{body}</svg>"


def _ends(path) -> np.ndarray:
    return path(np.array([0.0, path.s_max]))


def test_a_shapes_own_transform_and_the_documents_scale_are_applied():
    # Inkscape writes a rotated rectangle as <rect transform="rotate(…)">: a 20 x 10 mm one turned
    # 90° and moved 10 mm by its group covers x in [0, 10] mm and y in [0, 20] mm (y down)
    body = '<g transform="translate(10,0)"><rect id="r" width="20" height="10" transform="rotate(90)"/></g>'
    path = read_svg(_doc(body), corner_radius=1e-3)
    # three corners blend (the start stays sharp): each cuts 2 r and adds a quarter circle
    corners = 3 * (2 - math.pi / 2) * 1e-3
    assert path.s_max == pytest.approx(0.060 - corners, abs=1e-12)
    pts = path(np.linspace(0.0, path.s_max, 400))
    assert pts[:, 0].min() == pytest.approx(0.0, abs=1e-9)
    assert pts[:, 0].max() == pytest.approx(0.010, abs=1e-9)
    assert pts[:, 1].min() == pytest.approx(-0.020, abs=1e-9)
    assert pts[:, 1].max() == pytest.approx(0.0, abs=1e-9)
    # an ellipse squashed by its own scale is an ellipse: its samples sit on x²/a² + y²/b² = 1,
    # and its four arcs meet tangentially, a closed loop (they were refused as 0.0005° corners)
    body = '<ellipse id="e" cx="0" cy="0" rx="10" ry="10" transform="translate(50,50) scale(2,1)"/>'
    path = read_svg(_doc(body))
    assert path.period == pytest.approx(0.0968844822, rel=1e-6)  # Ramanujan's perimeter, a=2b
    pts = path(np.linspace(0.0, path.period, 97))
    u, v = (pts[:, 0] - 0.050) / 0.020, (pts[:, 1] + 0.050) / 0.010
    assert np.allclose(u**2 + v**2, 1.0, atol=1e-6)
    ds = path.period / 4000
    tangents = path.jet(np.arange(4001) * ds, 1)[1]
    turn = np.arccos(np.clip(np.sum(tangents[1:] * tangents[:-1], axis=1), -1.0, 1.0))
    assert turn.max() < 1.001 * (0.020 / 0.010**2) * ds  # κ ≤ a/b² everywhere: no kink, seam too


@pytest.mark.parametrize(
    ("size", "unit"),
    [
        ('width="2in" height="1in" viewBox="0 0 2 1"', 0.0254),
        ('width="192" height="96" viewBox="0 0 2 1"', 0.0254),  # px
        ('width="144pt" height="72pt" viewBox="0 0 2 1"', 0.0254),
        ('width="50.8mm" height="25.4mm" viewBox="0 0 2 1"', 0.0254),
        ('width="5.08cm" height="2.54cm" viewBox="0 0 2 1"', 0.0254),
        ('viewBox="0 0 2 1"', 0.0254 / 96),  # no size: user units are px
    ],
)
def test_every_unit_is_exact(size, unit):
    # svgelements counts 0.0393701 inch per mm; pathctl undoes it per document, so a user unit
    # of an inch is 25.4 mm to 1e-12 whether the document is sized in in, px, pt, mm or cm
    path = read_svg(_doc('<path d="M 0 0 L 1 0"/>', size))
    assert path.s_max == pytest.approx(unit, rel=1e-12)


@pytest.mark.parametrize(
    ("size", "body", "fragment"),
    [
        ('width="100furlong" height="1in"', '<path d="M 0 0 L 1 0"/>', "unit 'furlong'"),
        ('width="100mm"', '<rect width="10em" height="1"/>', "<rect> width '10em'"),
        ('width="abc"', '<path d="M 0 0 L 1 0"/>', "the width 'abc' is not a length"),
        (
            'width="1in"',
            '<path id="q" d="M 0 0 L 10mm 5mm"/>',
            "'q' of the SVG text: its d is not path data at 'mm 5mm'",
        ),
        ('width="1in"', '<path id="q" d="M 0 0 L nan 5"/>', "at 'nan 5'"),
        ('width="1in"', '<path id="q" d="M 0 0 L 1 2 Q"/>', "inside its last command"),
        ('width="1in"', '<path id="q" transform="scale(1e308)" d="M 1 1 L 2 2"/>', "overflows"),
        ('width="1in"', '<path id="q" d="M 0 0 L 1e309 2"/>', "overflows"),
        ('width="1in"', '<path id="q" d="M 0 0 L 1e300 2"/>', "past the 10000 m"),
        (
            'width="1in"',
            '<rect id="q" width="1" height="1" transform-origin="5 5"/>',
            "transform-origin",
        ),
        (
            'width="1in"',
            '<g style="transform-origin: 1px 1px"><path d="M 0 0 L 1 0"/></g>',
            "transform-origin",
        ),
    ],
)
def test_units_data_and_numbers_svgelements_would_misread_are_refused(size, body, fragment):
    with pytest.raises(InvalidParameterError, match=None) as info:
        read_svg(f"<svg {NS} {size}>{body}</svg>")
    message = str(info.value)
    assert fragment in message and "\n" not in message


def test_what_is_not_an_svg_document_is_one_line():
    for text, fragment in [
        ("<html><body>x</body></html>", "its root element is <html>, not <svg>"),
        ("<svg><path d='M 0 0 L 1 0'></svg>", "is not an SVG document: mismatched tag"),
    ]:
        with pytest.raises(InvalidParameterError, match=fragment):
            read_svg(text)


def test_an_arc_of_zero_radius_is_the_line_between_its_ends():
    # SVG 1.1 F.6.2: rx = 0 or ry = 0 draws a straight line (svgelements' arc divides by zero)
    path = read_svg(_doc('<path d="M 0 0 L 10 0 A 0 0 0 0 1 20 0 L 30 0"/>'))
    assert path.s_max == pytest.approx(0.030, abs=1e-12)


def test_use_bombs_cycles_and_deep_nesting_are_refused_before_any_copy():
    # ten <use> of ten of ten …: 10^7 elements once expanded (svgelements took 60 s and 2.6 GB)
    defs = '<path id="l0" d="M 0 0 L 1 0"/>' + "".join(
        f'<g id="l{k}">' + f'<use xlink:href="#l{k - 1}"/>' * 10 + "</g>" for k in range(1, 8)
    )
    with pytest.raises(InvalidParameterError, match="more than 100000 elements"):
        read_svg(_doc(f'<defs>{defs}</defs><use xlink:href="#l7"/>'))  # from its 80 elements
    cycle = '<g id="a"><use href="#b"/></g><g id="b"><use href="#a"/></g><path d="M 0 0 L 1 0"/>'
    with pytest.raises(InvalidParameterError, match="a <use> copies an element that holds it"):
        read_svg(_doc(cycle))
    deep = "<g>" * 5000 + '<path d="M 0 0 L 1 0"/>' + "</g>" * 5000  # svgelements: RecursionError
    with pytest.raises(InvalidParameterError, match="nests deeper than 256"):
        read_svg(_doc(deep))
    # the bound is not in the way of a document within it: 250 levels are read
    fine = "<g>" * 250 + '<path d="M 0 0 L 1 0"/>' + "</g>" * 250
    assert read_svg(_doc(fine)).s_max == pytest.approx(1e-3, rel=1e-12)


@pytest.mark.parametrize("spacing", [1e-12, 1e-8])
def test_a_spacing_that_would_sample_past_the_bound_is_refused_with_the_factor(spacing):
    body = '<path id="c" d="M 0 0 C 30 0 70 100 100 100"/>'  # about 150 mm of Bézier
    with pytest.raises(
        InvalidParameterError, match=r"past 20000: give a spacing [0-9.e+]+ times larger"
    ):
        read_svg(_doc(body), spacing=spacing)
    ok = read_svg(_doc(body), spacing=1e-5)  # 15 000 points: within the bound, and read
    assert ok.s_max == pytest.approx(0.15, rel=0.1)


def test_thousands_of_ids_are_listed_in_a_short_line():
    body = "".join(f'<path id="p{k}" d="M 0 {k} L 1 {k}"/>' for k in range(20_000))
    with pytest.raises(InvalidParameterError) as info:
        read_svg(_doc(body))
    message = str(info.value)
    assert "holds 20000 paths" in message and "(20000 in all)" in message and len(message) < 400


def test_path_data_past_the_bounds_is_refused_before_svgelements_reads_it():
    # a 9 MiB d took svgelements 18 s to read and pathctl 12 s more; refused from its count
    d = "M 0 0 " + " ".join(f"L {k % 1000} {k // 1000}" for k in range(1_000_000))
    with pytest.raises(InvalidParameterError, match="holds 2000002 numbers, past the 200000"):
        read_svg(_doc(f'<path id="p" d="{d}"/>'))
    d = "M 0 0 " + " ".join(f"L {k % 2} {k}" for k in range(svg.MAX_SEGMENTS + 1))
    with pytest.raises(InvalidParameterError, match="has 50002 segments, past the 50000"):
        read_svg(_doc(f'<path id="p" d="{d}"/>'))


def test_a_huge_token_is_read_in_one_piece(tmp_path):
    """svgelements pulls a document in 16 KiB chunks and expat 2.5 scans a token again at each:
    a 15 MiB comment took 14.6 s, a 15 MiB attribute 17.2 s (7 MiB of each here). pathctl hands
    it the whole text at once (:class:`~pathctl.files.WholeText`); the drawing is the same."""
    from pathctl.files import WholeText

    stream = WholeText("x" * 100_000)
    assert len(stream.read(16 * 1024)) == 100_000 and stream.read(16 * 1024) == ""
    pad = "x" * (7 * 2**20)
    body = f'<!-- {pad} --><path id="p" d="M 0 0 L 10 0" class="{pad}"/>'
    assert read_svg(_doc(body)).s_max == pytest.approx(0.010, abs=1e-12)


def test_paths_without_ids_are_listed_by_their_place_and_chosen_by_it():
    """Paths with no id were listed "among None, None, ..." and only the first could be reached."""
    body = '<path d="M 0 0 L 10 0"/><path id="b" d="M 0 5 L 30 5"/><path d="M 0 9 L 20 9"/>'
    with pytest.raises(InvalidParameterError) as info:
        read_svg(_doc(body))
    message = str(info.value)
    assert "path = 1 (no id), 'b', path = 3 (no id)" in message and "None" not in message
    assert read_svg(_doc(body), path=3).s_max == pytest.approx(0.020, abs=1e-12)
    assert read_svg(_doc(body), path="b").s_max == pytest.approx(0.030, abs=1e-12)
    with pytest.raises(InvalidParameterError, match="path = 4 is past them"):
        read_svg(_doc(body), path=4)
    with pytest.raises(InvalidParameterError, match="path"):
        read_svg(_doc(body), path=0)


def test_pen_lifts_are_rapids_a_feeds_pace_runs_at_its_rapid_speed():
    from pathctl.control.feed_pace import FeedsConfig, piece_speeds

    body = '<path id="p" d="M 0 0 L 10 0 M 10 20 L 30 20"/>'
    strokes = read_svg(_doc(body), subpaths="join", corner_radius=1e-3)
    rapids = [p for p in strokes.pieces if getattr(p, "rapid", False)]
    assert len(rapids) == 1
    speeds = {round(v, 6) for _, _, v in piece_speeds(strokes, FeedsConfig(feed=0.01, rapid=0.2))}
    assert speeds == {0.01, 0.2}  # the cuts at the given feed, the lift at the rapid speed
