"""Paths r(s) by arc length s (m): the :class:`Curve` base, analytic curves, splines through
waypoints, B-splines and line-arc paths. Each curve gives r and its s-derivatives up to the fourth,
its domain and smoothness class, and the orthogonal projection of a point (eq. 17).

Add a path kind by subclassing :class:`Curve` (implement ``_jet``) and, to choose it by name in a
scenario, registering it in :data:`PATHS` with its config (:mod:`pathctl.paths.registry`).
"""

from pathctl.paths.analytic import (
    Circle,
    CircleConfig,
    Helix,
    HelixConfig,
    Line,
    LineConfig,
    Shifted,
)
from pathctl.paths.base import C_INFINITY, MAX_ORDER, Curve, FloatArray, as_vector3
from pathctl.paths.linearc import BlendedPolyline, PolylineConfig
from pathctl.paths.registry import PATHS, Placement, load_points, make_path, read_points
from pathctl.paths.splines import (
    ArcLengthSpline,
    BSplineConfig,
    BSplinePath,
    WaypointsConfig,
    WaypointSpline,
)

#: One word for one concept: a path is a :class:`Curve` by arc length.
Path = Curve

__all__ = [
    "PATHS",
    "BSplineConfig",
    "CircleConfig",
    "HelixConfig",
    "LineConfig",
    "Path",
    "Placement",
    "PolylineConfig",
    "WaypointsConfig",
    "load_points",
    "read_points",
    "make_path",
    "C_INFINITY",
    "MAX_ORDER",
    "ArcLengthSpline",
    "BSplinePath",
    "BlendedPolyline",
    "Circle",
    "Curve",
    "FloatArray",
    "Helix",
    "Line",
    "Shifted",
    "WaypointSpline",
    "as_vector3",
]
