"""The path kinds by name (:data:`PATHS`), each with its config, and :func:`make_path`.

A scenario's ``[path] type`` chooses among them; in Python, ``make_path("circle", radius=0.3)``
builds one with the same defaults and checks. Register a kind of your own with
``@PATHS.register(name, doc, YourConfig)`` on a function ``build(config) -> Curve``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.config import Config, Registry, Vector, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.files import check_input_size
from pathctl.paths.analytic import (
    Circle,
    CircleConfig,
    Helix,
    HelixConfig,
    Line,
    LineConfig,
    Shifted,
)
from pathctl.paths.base import Curve, FloatArray
from pathctl.paths.gcode import GcodeConfig
from pathctl.paths.linearc import BlendedPolyline, PolylineConfig
from pathctl.paths.splines import BSplineConfig, BSplinePath, WaypointsConfig, WaypointSpline
from pathctl.paths.svg import SvgConfig

#: Path kinds by name; builders take the kind's config and return a :class:`Curve`.
PATHS: Registry[Curve] = Registry("path type", "type", "helix")


@dataclass(frozen=True)
class Placement(Config):
    """Where a path of any kind is put: translated by ``offset`` (:class:`Shifted`)."""

    what = "a path"
    offset: list[float] | None = setting(
        None, unit="m", doc="translate the path by this vector", check=Vector(3)
    )

    def place(self, curve: Curve) -> Curve:
        """``curve`` translated by the offset (itself without one)."""
        return curve if self.offset is None else Shifted(curve, self.offset)


def make_path(kind: str = PATHS.default, **settings: Any) -> Curve:
    """The path ``kind`` of :data:`PATHS` from its settings (and ``offset``, :class:`Placement`)."""
    offset = settings.pop("offset", None)
    return Placement(offset).place(PATHS.build(kind, **settings))


#: The most waypoints a point file may hold: the spline through them and its frame table grow
#: with them (1e5 points took 54 s and 2.5 GB).
MAX_POINTS = 20_000


def read_points(source: str | Path | Any) -> FloatArray:
    """Waypoints (k, 3) from a data file (``.npy``, or a text table: see :func:`load_points`), or
    given inline (an array-like of points, returned as a float array)."""
    if isinstance(source, Path):
        source = str(source)
    points = load_points(source)
    return np.asarray(points, dtype=float)


def load_points(value: Any) -> FloatArray | Any:
    """Waypoints given inline (returned as given), or read from a data file: a ``.npy`` array, or
    text (CSV, TXT) with three columns separated by commas, semicolons, tabs or blanks, ``#``
    comments, and an optional header line. A header that names ``x``, ``y`` and ``z`` picks those
    columns among others. A word that is not a number is refused with its line."""
    if not isinstance(value, str):
        return value
    path = Path(value)
    if not path.is_file():
        raise InvalidParameterError(f"points: no data file at {path}")
    check_input_size(path, "the point file")
    try:
        if path.suffix == ".npy":
            pts = _read_npy(path)
        else:  # (a UTF-8 byte-order mark, as spreadsheets write, is not part of the first row)
            pts = _read_table(path, path.read_text(encoding="utf-8-sig"))
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InvalidParameterError(f"points: {path} is not a table of numbers: {exc}") from exc
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InvalidParameterError(
            f"points: {path} must hold one point (x, y, z) per row, got shape {pts.shape}"
        )
    if len(pts) > MAX_POINTS:
        raise InvalidParameterError(
            f"points: {path} holds {len(pts)} points, past the {MAX_POINTS} a waypoint path"
            " takes: thin the table (a spline needs far fewer points than a scan holds)"
        )
    return pts


def _read_npy(path: Path) -> FloatArray:
    """A ``.npy`` array of real numbers, its header checked against the file's size before
    anything is allocated (a header may claim any shape)."""
    with open(path, "rb") as fh:
        fmt = np.lib.format
        version = fmt.read_magic(fh)
        read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _, dtype = read(fh)
        start = fh.tell()
    if dtype.kind not in "fiu":
        raise ValueError(f"it holds {dtype} values; give real numbers (float or int)")
    claimed = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
    held = path.stat().st_size - start
    if claimed != held:
        raise ValueError(f"its header claims shape {shape} ({claimed} bytes) but it holds {held}")
    return np.load(path, allow_pickle=False)


def _split(line: str, delimiter: str | None) -> list[str]:
    return [w.strip() for w in (line.split(delimiter) if delimiter else line.split())]


def _read_table(path: Path, text: str) -> FloatArray:
    """The rows of a text table of numbers as floats (see :func:`load_points`)."""
    rows = [(n, line.split("#", 1)[0].strip()) for n, line in enumerate(text.splitlines(), start=1)]
    rows = [(n, line) for n, line in rows if line]
    if not rows:
        raise ValueError("it holds no rows")
    first = rows[0][1]
    delimiter = next((d for d in (",", ";", "\t") if d in first), None)
    columns = [0, 1, 2]
    head = _split(first, delimiter)
    if not all(_is_number(w) for w in head):  # a header line
        names = [w.strip("\"' ").lower() for w in head]
        if {"x", "y", "z"} <= set(names):
            columns = [names.index(c) for c in ("x", "y", "z")]
        elif len(names) != 3:
            raise ValueError(
                f"line {rows[0][0]}: the header {first!r} names no x, y, z columns among"
                f" {len(names)}"
            )
        rows = rows[1:]
    out = np.empty((len(rows), 3))
    for i, (n, line) in enumerate(rows):
        words = _split(line, delimiter)
        if len(words) <= max(columns) or (columns == [0, 1, 2] and len(words) != 3):
            raise ValueError(f"line {n}: {len(words)} columns where the table has {len(head)}")
        for j, c in enumerate(columns):
            try:
                out[i, j] = float(words[c])
            except ValueError:
                raise ValueError(f"line {n}: {words[c]!r} is not a number") from None
    return out


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


@PATHS.register("helix", "the helix of eq. (57) about the z axis, unbounded", HelixConfig)
def _helix(c: HelixConfig) -> Helix:
    return Helix(c.a, c.b)


@PATHS.register("line", "a straight line, unbounded or of a given length", LineConfig)
def _line(c: LineConfig) -> Line:
    if c.length is None:
        return Line(c.origin, c.direction)
    return Line(c.origin, c.direction, s_min=0.0, s_max=float(c.length))


@PATHS.register("circle", "a circle, s from its start point", CircleConfig)
def _circle(c: CircleConfig) -> Circle:
    return Circle(c.center, c.radius, c.normal, c.start)


@PATHS.register(
    "waypoints",
    "an interpolating spline through waypoints, by arc length (degree 3: C2, 5: C4)",
    WaypointsConfig,
)
def _waypoints(c: WaypointsConfig) -> WaypointSpline:
    return WaypointSpline(load_points(c.points), int(c.degree))


@PATHS.register(
    "polyline",
    "line segments through waypoints, corners rounded by tangent arcs (C1)",
    PolylineConfig,
)
def _polyline(c: PolylineConfig) -> BlendedPolyline:
    return BlendedPolyline(load_points(c.points), c.blend_radius)


@PATHS.register(
    "bspline",
    "a clamped uniform B-spline on control points, by arc length (C^(degree-1))",
    BSplineConfig,
)
def _bspline(c: BSplineConfig) -> BSplinePath:
    return BSplinePath(load_points(c.points), int(c.degree))


@PATHS.register(
    "gcode",
    "a G-code program's lines and (helical) arcs, exact, placed by a work frame",
    GcodeConfig,
)
def _gcode(c: GcodeConfig) -> Curve:
    return c.build()


@PATHS.register(
    "svg",
    "one path of an SVG drawing (lines, arcs, Béziers), in its units, placed by a work frame",
    SvgConfig,
)
def _svg(c: SvgConfig) -> Curve:
    return c.build()


__all__ = ["PATHS", "Placement", "load_points", "make_path", "read_points"]
