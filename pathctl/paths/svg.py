"""SVG drawings as tool paths: one path of a document, in its units, placed by a work frame.

The document is read by svgelements. It applies the transforms (a group's and a shape's own), the
viewBox and the units, gives coordinates in CSS pixels (96 per inch), and turns shapes (rect,
circle, polygon…) into paths. pathctl turns one path of it into
:class:`~pathctl.paths.segments.Segments`:

- lines stay exact lines, and circular arcs (rx = ry) exact arcs; an arc with rx or ry 0 is the
  line between its ends (SVG 1.1, F.6.2);
- quadratic and cubic Béziers and elliptical arcs become quintic splines by arc length through
  points that svgelements computes on them, one every ``spacing`` along the curve (at least 16 per
  segment). Such a spline is C4 and has the segment's ends, and its end tangents and curvatures
  in closed form, so curves that meet tangentially (an ellipse's four arcs) meet so here;
- "close path" becomes a line back to the start.

Units: none is px; px, pt, pc, in, mm and cm all come out exact (:data:`PX`, :data:`PX_METRIC`);
a root sized in % or not at all reads user units as px; any other unit, a ``transform-origin``
(which svgelements would ignore), path data svgelements would cut short (units or ``nan`` in
``d``), and coordinates that overflow are refused with the element they are on.

The drawing's plane is mapped to the work frame's x-y plane with y up, (x, y)_svg → (x, −y). A
drawing therefore reads the same seen from above the frame's z axis as it does on screen.
Corners are blended with ``corner_radius`` as G-code's are (see :mod:`pathctl.paths.gcode`: an
arc between two lines, a G2 bridge where a curve meets), or refused with where they are. A path
of several subpaths (pen lifts) is refused, or with ``subpaths = "join"`` its strokes are joined
by straight moves in the drawing's plane. ``path`` picks a path by its id when the document holds
several.

Bounds, checked before the work they bound: :data:`~pathctl.files.MAX_INPUT_BYTES` of text,
:data:`MAX_ELEMENTS` elements with their ``<use>`` copies, :data:`MAX_DEPTH` levels,
:data:`MAX_NUMBERS` numbers of path data, :data:`MAX_SEGMENTS` segments in the path followed and
:data:`MAX_SAMPLES` points on its curves.
"""

from __future__ import annotations

import math
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.config import POSITIVE, REQUIRED, Choice, Number, Text, either, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.files import WholeText
from pathctl.paths.base import MAX_EXTENT
from pathctl.paths.gcode import MAX_MOVES, blend_corners
from pathctl.paths.segments import ImportConfig, Piece, Segments, SplinePiece
from pathctl.paths.source import source_text

#: Metres per CSS pixel: 96 pixels per inch, so px, pt, pc and in documents come out exact.
PX = 0.0254 / 96.0
#: Metres per CSS pixel in a document sized in mm or cm: svgelements turns mm into pixels with a
#: rounded 0.0393701 inch per mm, which this undoes (so mm come out exact; a length given in
#: inches inside such a document, or in mm inside a px one, is 5.4e-7 of itself off).
PX_METRIC = 1e-3 / (96.0 * 0.0393701)
#: The units a length may carry (none is px); ``%`` and no size read user units as px.
UNITS = ("px", "mm", "cm", "in", "pt", "pc")
#: Elements a document may expand to, each ``<use>`` counted with what it copies (a chain of
#: ``<use>`` multiplies: ten of ten of ten…), and how deep they may nest.
MAX_ELEMENTS = 100_000
MAX_DEPTH = 256
#: Numbers in all the document's path data (``d``, ``points``): svgelements reads 10⁵ in ~2 s.
MAX_NUMBERS = 200_000
#: Segments of the path followed (G-code's :data:`~pathctl.paths.gcode.MAX_MOVES`).
MAX_SEGMENTS = MAX_MOVES
#: Points sampled on a path's Béziers and elliptical arcs, all together (see ``spacing``).
MAX_SAMPLES = 20_000
#: Attributes that hold a length, checked for their unit.
LENGTHS = ("x", "y", "width", "height", "cx", "cy", "r", "rx", "ry", "x1", "y1", "x2", "y2")
_LENGTH = re.compile(r"\s*[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\s*([A-Za-z%]*)\s*")
#: How many numbers each path command takes, per repetition.
_ARITY = {"M": 2, "L": 2, "T": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "A": 7}
SEPARATORS = " \t\r\n,"
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
#: One token of path data: a command letter or a number, after separators.
_PATH_TOKEN = re.compile(
    r"[\s,]*(?:[MmZzLlHhVvCcSsQqTtAa]|[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
)


@dataclass(frozen=True)
class SvgConfig(ImportConfig):
    """One path of an SVG document placed by a work frame (:func:`read_svg`)."""

    what = "an SVG path"
    file: str = setting(
        REQUIRED, doc="the document (relative to the scenario's folder)", check=Text()
    )
    path: str | int | None = setting(
        None,
        doc="the path to follow: its id, or its place among the document's paths (a whole number"
        " from 1: for paths with no id); default: the only one",
        check=either(Text(), Number(1, 1e6, integer=True)),
    )
    spacing: float = setting(
        0.5e-3, unit="m", doc="points per Bézier or elliptical arc: one every this", check=POSITIVE
    )
    subpaths: str = setting(
        "refuse",
        doc='a path of several strokes: "refuse", or "join" them by straight moves in the plane'
        " (their corners then need corner_radius)",
        check=Choice(("refuse", "join")),
    )

    def build(self) -> Segments:
        """The drawing's path in the world (``spacing`` and ``corner_radius`` are the world's,
        m: the drawing is read at those over ``scale``, then placed)."""
        path = read_svg(
            Path(self.file),
            path=self.path,
            spacing=self.spacing / self.scale,
            subpaths=self.subpaths,
            corner_radius=self.corner_radius / self.scale,
        )
        return self.place(path)


def _tag(element: Any) -> str:
    """An XML element's name without its namespace."""
    return str(element.tag).rpartition("}")[2]


def _unit(value: str, what: str, name: str) -> str:
    """The unit of the length ``value`` (``what`` names it in the errors); refused unless SVG's."""
    match = _LENGTH.fullmatch(value)
    if match is None:
        raise InvalidParameterError(f"{name}: {what} {value[:24]!r} is not a length")
    unit = match.group(1)
    if unit not in ("", "%", *UNITS):
        raise InvalidParameterError(
            f"{name}: {what} {value[:24]!r} has the unit {unit[:12]!r}; SVG's: {', '.join(UNITS)}"
            " (none is px)"
        )
    return unit


def _survey(text: str, name: str) -> float:
    """The document ``text`` checked before svgelements reads it, and its metres per pixel.

    Refused with one line: markup that is not XML or not ``<svg>``; a length with a unit SVG has
    not; ``transform-origin`` (svgelements does not apply it); a ``<use>`` that copies itself;
    more than :data:`MAX_ELEMENTS` elements once the ``<use>`` copies are counted, or nesting past
    :data:`MAX_DEPTH`. The walk is iterative and visits each element once."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InvalidParameterError(f"{name} is not an SVG document: {exc}") from exc
    if _tag(root) != "svg":
        raise InvalidParameterError(
            f"{name} is not an SVG document: its root element is <{_tag(root)[:24]}>, not <svg>"
        )
    width = root.get("width")
    metric = width is not None and _unit(width, "the width", name) in ("mm", "cm")
    ids = {el.get("id"): el for el in root.iter() if el.get("id")}
    size: dict[int, tuple[int, int]] = {}  # id(element): (elements it expands to, their depth)
    numbers = sum(len(_NUMBER.findall(el.get("d") or el.get("points") or "")) for el in root.iter())
    if numbers > MAX_NUMBERS:
        raise InvalidParameterError(
            f"{name}'s path data holds {numbers} numbers, past the {MAX_NUMBERS} pathctl reads:"
            " keep only the tool path in the document, or simplify it"
        )
    open_: set[int] = set()
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        element, finished = stack.pop()
        key = id(element)
        if key in size:
            continue
        href = element.get("href") or element.get("{http://www.w3.org/1999/xlink}href") or ""
        copied = ids.get(href[1:]) if _tag(element) == "use" and href.startswith("#") else None
        inside = [*element, *([copied] if copied is not None else [])]
        if finished:
            open_.discard(key)
            count = 1 + sum(size[id(k)][0] for k in inside)
            depth = 1 + max((size[id(k)][1] for k in inside), default=0)
            if count > MAX_ELEMENTS or depth > MAX_DEPTH:
                raise InvalidParameterError(
                    f"{name} expands to more than {MAX_ELEMENTS} elements or nests deeper than"
                    f" {MAX_DEPTH} (its <use> copies counted); pathctl reads drawings within both"
                )
            size[key] = (count, depth)
            continue
        if key in open_:
            raise InvalidParameterError(
                f"{name}: a <use> copies an element that holds it"
                f" ({element.get('id', _tag(element))[:24]!r}): the document never ends"
            )
        open_.add(key)
        stack.append((element, True))
        stack.extend((k, False) for k in inside if id(k) not in size)
        for attribute in LENGTHS:
            if element.get(attribute) is not None and element is not root:
                _unit(element.get(attribute), f"<{_tag(element)}> {attribute}", name)
        origin = element.get("transform-origin") or (
            "transform-origin" in (element.get("style") or "") and "given in its style"
        )
        if origin:
            raise InvalidParameterError(
                f"{name}: <{_tag(element)}> {element.get('id', '')[:24]!r} has a"
                " transform-origin, which svgelements does not apply: write it into its"
                " transform (translate(o) … translate(-o))"
            )
    return PX_METRIC if metric else PX


def _check_data(element: Any, name: str) -> None:
    """Refuse a ``<path>`` whose ``d`` svgelements would cut short (units, ``nan``, a stray
    letter: it drops the rest silently), naming where it stops."""
    import svgelements as se

    data = element.values.get("d")
    if not data:
        return
    try:
        se.Path(data)
        return
    except (ValueError, IndexError):
        pass
    at, command, count = 0, "", 0
    while (match := _PATH_TOKEN.match(data, at)) is not None:
        token = match.group().lstrip(SEPARATORS)
        if token.isalpha():
            if command.upper() in _ARITY and (count == 0 or count % _ARITY[command.upper()]):
                break  # a letter before its command has its numbers ("10mm": 10, then m m)
            command, count = token, 0
        else:
            count += 1
        at = match.end()
    rest = data[at:].lstrip(SEPARATORS)
    where = f"at {rest[:12]!r}" if rest else "inside its last command"
    raise InvalidParameterError(
        f"the path {str(element.id)[:24]!r} of {name}: its d is not path data {where} (numbers"
        " without units, and the letters MLHVCSQTAZ)"
    )


def _plane(z: Any, px: float) -> np.ndarray:
    """An svgelements point (px, y down) as metres in the drawing's x-y plane, y up."""
    return np.array([float(z.x) * px, -float(z.y) * px, 0.0])


def _samples(seg: Any, px: float, spacing: float) -> int:
    """How many intervals :func:`_sampled` cuts ``seg`` into."""
    length = float(seg.length()) * px / spacing
    return max(16, int(math.ceil(length))) if math.isfinite(length) else MAX_SAMPLES + 1


def _sampled(seg: Any, px: float, n: int) -> np.ndarray:
    """``n + 1`` points on an svgelements segment, evenly in its parameter, ends included."""
    return np.array([_plane(seg.point(t), px) for t in np.linspace(0.0, 1.0, n + 1)])


def _derivatives(seg: Any, px: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """dr/dt and d²r/dt² (m, in the drawing's plane) at t = 0 and t = 1 of a Bézier or an
    elliptical arc, in closed form: a cubic's are 3 (c1 − p0) and 6 (p0 − 2 c1 + c2) at its start;
    svgelements' arc is c + a cos θ u + b sin θ v with θ = θ0 + Δθ t."""
    import svgelements as se

    def xy(*points: Any) -> list[np.ndarray]:
        return [np.array([float(z.x) * px, -float(z.y) * px, 0.0]) for z in points]

    if isinstance(seg, se.CubicBezier):
        p0, c1, c2, p1 = xy(seg.start, seg.control1, seg.control2, seg.end)
        return [(3 * (c1 - p0), 6 * (p0 - 2 * c1 + c2)), (3 * (p1 - c2), 6 * (c1 - 2 * c2 + p1))]
    if isinstance(seg, se.QuadraticBezier):
        p0, c, p1 = xy(seg.start, seg.control, seg.end)
        return [(2 * (c - p0), 2 * (p0 - 2 * c + p1)), (2 * (p1 - c), 2 * (p0 - 2 * c + p1))]
    rho, a, b, sweep = seg.get_rotation(), float(seg.rx), float(seg.ry), float(seg.sweep)
    u = np.array([math.cos(rho), -math.sin(rho), 0.0]) * a * px  # y flipped
    v = np.array([-math.sin(rho), -math.cos(rho), 0.0]) * b * px
    out = []
    for theta in (seg.get_start_t(), seg.get_start_t() + sweep):
        cos, sin = math.cos(theta), math.sin(theta)
        out.append((sweep * (-sin * u + cos * v), -(sweep**2) * (cos * u + sin * v)))
    return out


def _ends(seg: Any, px: float) -> Any:
    """The unit tangents and curvature vectors (1/m) at both ends of a sampled segment, for
    :class:`~pathctl.paths.segments.SplinePiece`; None where an end has no speed (a Bézier whose
    control point is its end: its tangent is then left to the samples)."""
    ends = []
    for d1, d2 in _derivatives(seg, px):
        speed = float(np.linalg.norm(d1))
        if not speed > 1e-9 * max(float(np.linalg.norm(d2)), 1e-300):
            return None
        t = d1 / speed
        ends.append((t, (d2 - (d2 @ t) * t) / speed**2))
    return tuple(ends)


def _listing(ids: list[str | None]) -> str:
    """The paths for a message, each by its id or, without one, its place: the first ten, then
    how many in all."""
    named = [repr(i[:48]) if i else f"path = {k} (no id)" for k, i in enumerate(ids[:10], 1)]
    shown = ", ".join(named)
    return (shown + f" … ({len(ids)} in all)" if len(ids) > 10 else shown) or "none"


def read_svg(
    source: str | Path,
    *,
    path: str | int | None = SvgConfig.path,
    spacing: float = SvgConfig.spacing,
    subpaths: str = SvgConfig.subpaths,
    corner_radius: float = SvgConfig.corner_radius,
    **deprecated: Any,
) -> Segments:
    """The path ``path`` (its id, or its place from 1; default: the only one) of an SVG
    document as exact pieces, in
    the drawing's coordinates (m, y up; place it with a
    :class:`~pathctl.paths.segments.WorkFrame`), see the module's docstring. ``source``: a file or
    the document's text (:func:`~pathctl.paths.source.source_text`); the keywords are
    :class:`SvgConfig`'s."""
    old = {
        k: deprecated.pop(k) for k in ("path_id", "join", "R", "origin", "scale") if k in deprecated
    }
    if deprecated:
        raise InvalidParameterError(
            f"read_svg has no setting {', '.join(sorted(deprecated))}; its settings: path,"
            " spacing, subpaths, corner_radius"
        )
    if old:
        warnings.warn(
            "read_svg(path_id=, join=, R=, origin=, scale=) is deprecated: give path=, subpaths="
            '"join" and place the result with WorkFrame(origin=, rpy=, scale=).place(path)'
            " (read until the next release)",
            DeprecationWarning,
            stacklevel=2,
        )
        path = old.get("path_id", path)
        subpaths = "join" if old.get("join") else subpaths
        scale = float(old.get("scale", 1.0))
        unplaced = read_svg(
            source, path=path, spacing=spacing / scale, subpaths=subpaths,
            corner_radius=corner_radius / scale,
        )  # fmt: skip
        R = np.eye(3) if old.get("R") is None else np.asarray(old["R"], dtype=float)
        origin = np.zeros(3) if old.get("origin") is None else np.asarray(old["origin"], float)
        return unplaced.placed(R, origin, scale)
    for name, value in (("path", path), ("spacing", spacing), ("subpaths", subpaths)):
        SvgConfig.check(name, value)
    SvgConfig.check("corner_radius", corner_radius)
    path_id, join = path, subpaths == "join"
    import svgelements as se

    text, name = source_text(source, "SVG")
    px = _survey(text, name)
    try:
        svg = se.SVG.parse(WholeText(text))
    except Exception as exc:  # svgelements raises what its XML parser raises
        raise InvalidParameterError(f"{name} is not an SVG document: {exc}") from exc
    shapes = [e for e in svg.elements() if isinstance(e, se.Shape) and not isinstance(e, se.Text)]
    for shape in shapes:
        if isinstance(shape, se.Path):
            _check_data(shape, name)
    # a shape's own transform (Inkscape writes rect and ellipse so) and the document's scale are
    # applied here: svgelements leaves them to the reader where they rotate or skew
    paths = [abs(se.Path(e)) for e in shapes]
    paths = [p for p in paths if len(p) > 1]
    ids = [str(p.id) if p.id else None for p in paths]
    if isinstance(path_id, str):
        if path_id not in ids:
            raise InvalidParameterError(
                f"{name} has no path with id {path_id!r}; its paths: {_listing(ids)}"
            )
        chosen = paths[ids.index(path_id)]
    elif path_id is not None:
        if path_id > len(paths):
            raise InvalidParameterError(
                f"{name} holds {len(paths)} paths: path = {path_id} is past them (from 1)"
            )
        chosen = paths[int(path_id) - 1]
    elif len(paths) != 1:
        raise InvalidParameterError(
            f"{name} holds {len(paths)} paths: pick one with path = its id or its place (from"
            f" 1), among {_listing(ids)}"
        )
    else:
        chosen = paths[0]
    strokes = list(chosen.as_subpaths())
    if len(strokes) > 1 and not join:
        raise InvalidParameterError(
            f"the path {chosen.id!r} of {name} has {len(strokes)} subpaths (pen lifts): a"
            ' tool path is one stroke; split the drawing, or join them (subpaths = "join")'
        )
    segments = [seg for sub in strokes for seg in se.Path(sub)]
    if len(segments) > MAX_SEGMENTS:
        raise InvalidParameterError(
            f"the path {chosen.id!r} of {name} has {len(segments)} segments, past the"
            f" {MAX_SEGMENTS} a tool path may have"
        )
    _check_extent(segments, px, f"the path {chosen.id!r} of {name}")
    curved = [_samples(seg, px, spacing) if _is_curve(seg) else 0 for seg in segments]
    if sum(curved) > MAX_SAMPLES:
        raise InvalidParameterError(
            f"the path {chosen.id!r} of {name}: its curves, sampled one point every spacing, take"
            f" {float(sum(curved)):.3g} points, past {MAX_SAMPLES}: give a spacing"
            f" {sum(curved) / MAX_SAMPLES:.3g} times larger (or a smaller scale)"
        )
    pieces: list[Any] = []
    for k, seg in enumerate(segments):
        if isinstance(seg, se.Move) or seg.start is None:
            if pieces and seg.end is not None:  # a pen lift: a straight move to the next stroke
                b = _plane(seg.end, px)
                if np.linalg.norm(b - pieces[-1].end()) > 1e-12:
                    lift = Piece.line_from(pieces[-1].end(), b, None, k)
                    pieces.append(replace(lift, rapid=True))  # the pen up: a rapid
            continue
        a, b = _plane(seg.start, px), _plane(seg.end, px)
        if np.linalg.norm(b - a) < 1e-12 and not isinstance(seg, (se.CubicBezier, se.Arc)):
            continue
        if isinstance(seg, (se.Line, se.Close)) or (isinstance(seg, se.Arc) and _flat(seg)):
            if np.linalg.norm(b - a) >= 1e-12:  # an arc with rx or ry 0 is a line (SVG 1.1 F.6.2)
                pieces.append(Piece.line_from(a, b, None, k))
        elif isinstance(seg, se.Arc) and abs(seg.rx - seg.ry) <= 1e-9 * max(seg.rx, 1e-300):
            pieces.append(_circular(seg, a, b, px, k))
        else:
            pieces.append(SplinePiece(_sampled(seg, px, curved[k]), k, _ends(seg, px)))
    if not pieces:
        raise InvalidParameterError(f"the path {chosen.id!r} of {name} draws nothing")
    pieces = blend_corners(pieces, corner_radius, f"segments of {name}")
    return Segments(pieces)


def _is_curve(seg: Any) -> bool:
    """Whether :func:`read_svg` samples ``seg`` (a Bézier, or an elliptical arc)."""
    import svgelements as se

    if isinstance(seg, se.Arc):
        return not _flat(seg) and abs(seg.rx - seg.ry) > 1e-9 * max(seg.rx, 1e-300)
    return isinstance(seg, (se.QuadraticBezier, se.CubicBezier))


def _flat(arc: Any) -> bool:
    """Whether an svgelements Arc has a zero radius (then it is the line between its ends)."""
    return not (float(arc.rx) > 0.0 and float(arc.ry) > 0.0)


def _check_extent(segments: list[Any], px: float, what: str) -> None:
    """Refuse coordinates that are not finite or lie past :data:`MAX_EXTENT` (an overflowing
    number or transform: ``scale(1e308)``, ``1e309``)."""
    for seg in segments:
        for point in (seg.start, seg.end, getattr(seg, "center", None)):
            if point is None:
                continue
            z = (float(point.x) * px, float(point.y) * px)
            if not all(math.isfinite(c) and abs(c) <= MAX_EXTENT for c in z):
                raise InvalidParameterError(
                    f"{what} reaches ({z[0]:.3g}, {z[1]:.3g}) m, past the {MAX_EXTENT:g} m"
                    " a drawing may span: a number or transform overflows"
                )


def _circular(seg: Any, a: np.ndarray, b: np.ndarray, px: float, line: int) -> Piece:
    """An exact arc Piece for a circular svgelements Arc (y flipped: the sweep's sign turns)."""
    centre = _plane(seg.center, px)
    radius = float(seg.rx) * px
    theta0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
    sweep = -float(seg.sweep)  # y down in SVG: counter-clockwise there is clockwise here
    length = abs(radius * sweep)
    return Piece(
        a, length, None, centre, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), radius,
        theta0, sweep, 0.0, None, line,
    )  # fmt: skip
