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

from pathctl.config import Config, Registry, Vector, setting, split_settings
from pathctl.exceptions import InvalidParameterError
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
from pathctl.paths.linearc import BlendedPolyline, PolylineConfig
from pathctl.paths.splines import BSplineConfig, BSplinePath, WaypointsConfig, WaypointSpline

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
    own, placement = split_settings(settings, PATHS[kind].config, Placement)
    return Placement(**placement).place(PATHS.build(kind, **own))


def load_points(value: Any) -> FloatArray | Any:
    """Waypoints given inline (returned as given), or read from a data file: text with three
    columns separated by commas or blanks (``#`` comments), or a ``.npy`` array."""
    if not isinstance(value, str):
        return value
    path = Path(value)
    if not path.is_file():
        raise InvalidParameterError(f"points: no data file at {path}")
    try:
        if path.suffix == ".npy":
            pts = np.load(path, allow_pickle=False)
        else:
            text = path.read_text()
            delimiter = "," if "," in text else None
            pts = np.loadtxt(path, delimiter=delimiter, comments="#", ndmin=2)
    except (OSError, ValueError) as exc:
        raise InvalidParameterError(f"points: {path} is not a table of numbers: {exc}") from exc
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InvalidParameterError(
            f"points: {path} must hold one point (x, y, z) per row, got shape {pts.shape}"
        )
    return pts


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


__all__ = ["PATHS", "Placement", "load_points", "make_path"]
