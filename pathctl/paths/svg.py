"""SVG drawings as tool paths: one path of a document, in its units, placed by a work frame.

The document is read by svgelements. It applies the transforms, the viewBox and the units (mm, in,
cm, pt), gives coordinates in CSS pixels (96 per inch), and turns shapes (rect, circle, polygon…)
into paths. pathctl turns one path of it into :class:`~pathctl.paths.segments.Segments`:

- lines stay exact lines, and circular arcs (rx = ry) exact arcs;
- quadratic and cubic Béziers and elliptical arcs become quintic splines by arc length through
  points that svgelements computes on them, one every ``spacing`` along the curve (at least 16 per
  segment). Such a spline is C4 and has the segment's ends and end tangents;
- "close path" becomes a line back to the start.

The drawing's plane is mapped to the work frame's x-y plane with y up, (x, y)_svg → (x, −y). A
drawing therefore reads the same seen from above the frame's z axis as it does on screen.
Corners are blended with ``corner_radius`` as G-code's are (see :mod:`pathctl.paths.gcode`: an
arc between two lines, a G2 bridge where a curve meets), or refused with where they are. A path
of several subpaths (pen lifts) is refused, or with ``subpaths = "join"`` its strokes are joined
by straight moves in the drawing's plane. ``path`` picks a path by its id when the document holds
several.
"""

from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.config import POSITIVE, REQUIRED, Choice, Text, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.gcode import blend_corners
from pathctl.paths.segments import ImportConfig, Piece, Segments, SplinePiece
from pathctl.paths.source import source_text

#: Metres per CSS pixel as svgelements counts them: 96 per inch, and 0.0393701 inch per mm, so
#: that a document in mm comes out exact (one in inches 5e-7 small: that constant is rounded).
PX = 1e-3 / (96.0 * 0.0393701)


@dataclass(frozen=True)
class SvgConfig(ImportConfig):
    """One path of an SVG document placed by a work frame (:func:`read_svg`)."""

    what = "an SVG path"
    file: str = setting(
        REQUIRED, doc="the document (relative to the scenario's folder)", check=Text()
    )
    path: str | None = setting(
        None, doc="the id of the path to follow (default: the only one)", check=Text()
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


def _plane(z: Any) -> np.ndarray:
    """An svgelements point (px, y down) as metres in the drawing's x-y plane, y up."""
    return np.array([float(z.x) * PX, -float(z.y) * PX, 0.0])


def _sampled(seg: Any, spacing: float) -> np.ndarray:
    """Points on an svgelements segment, about ``spacing`` apart (m), ends included."""
    n = max(16, int(math.ceil(float(seg.length()) * PX / spacing)))
    return np.array([_plane(seg.point(t)) for t in np.linspace(0.0, 1.0, n + 1)])


def read_svg(
    source: str | Path,
    *,
    path: str | None = SvgConfig.path,
    spacing: float = SvgConfig.spacing,
    subpaths: str = SvgConfig.subpaths,
    corner_radius: float = SvgConfig.corner_radius,
    **deprecated: Any,
) -> Segments:
    """The path ``path`` (its id; default: the only one) of an SVG document as exact pieces, in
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
    try:
        svg = se.SVG.parse(io.StringIO(text))
    except Exception as exc:  # svgelements raises what its XML parser raises
        raise InvalidParameterError(f"{name} is not an SVG document: {exc}") from exc
    shapes = [e for e in svg.elements() if isinstance(e, se.Shape) and not isinstance(e, se.Text)]
    paths = [se.Path(e) if not isinstance(e, se.Path) else e for e in shapes]
    paths = [p for p in paths if len(p) > 1]
    ids = [str(p.id) for p in paths]
    if path_id is not None:
        if path_id not in ids:
            raise InvalidParameterError(
                f"{name} has no path with id {path_id!r}; its paths: {', '.join(ids) or 'none'}"
            )
        chosen = paths[ids.index(path_id)]
    elif len(paths) != 1:
        raise InvalidParameterError(
            f"{name} holds {len(paths)} paths: pick one with path = ..., among"
            f" {', '.join(ids) or 'none'}"
        )
    else:
        chosen = paths[0]
    strokes = list(chosen.as_subpaths())
    if len(strokes) > 1 and not join:
        raise InvalidParameterError(
            f"the path {chosen.id!r} of {name} has {len(strokes)} subpaths (pen lifts): a"
            ' tool path is one stroke; split the drawing, or join them (subpaths = "join")'
        )
    pieces: list[Any] = []
    segments = [seg for sub in strokes for seg in se.Path(sub)]
    for k, seg in enumerate(segments):
        if isinstance(seg, se.Move) or seg.start is None:
            if pieces and seg.end is not None:  # a pen lift: a straight move to the next stroke
                b = _plane(seg.end)
                if np.linalg.norm(b - pieces[-1].end()) > 1e-12:
                    pieces.append(Piece.line_from(pieces[-1].end(), b, None, k))
            continue
        a, b = _plane(seg.start), _plane(seg.end)
        if np.linalg.norm(b - a) < 1e-12 and not isinstance(seg, (se.CubicBezier, se.Arc)):
            continue
        if isinstance(seg, (se.Line, se.Close)):
            pieces.append(Piece.line_from(a, b, None, k))
        elif isinstance(seg, se.Arc) and abs(seg.rx - seg.ry) <= 1e-9 * max(seg.rx, 1e-300):
            pieces.append(_circular(seg, a, b, k))
        else:
            pieces.append(SplinePiece(_sampled(seg, spacing), k))
    if not pieces:
        raise InvalidParameterError(f"the path {chosen.id!r} of {name} draws nothing")
    pieces = blend_corners(pieces, corner_radius, f"segments of {name}")
    return Segments(pieces)


def _circular(seg: Any, a: np.ndarray, b: np.ndarray, line: int) -> Piece:
    """An exact arc Piece for a circular svgelements Arc (y flipped: the sweep's sign turns)."""
    centre = _plane(seg.center)
    radius = float(seg.rx) * PX
    theta0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
    sweep = -float(seg.sweep)  # y down in SVG: counter-clockwise there is clockwise here
    length = abs(radius * sweep)
    return Piece(
        a, length, None, centre, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), radius,
        theta0, sweep, 0.0, None, line,
    )  # fmt: skip
