"""Paths r(s) by arc length s (m): the :class:`Curve` base, analytic curves, splines through
waypoints, B-splines and line-arc paths. Each curve gives r and its s-derivatives up to the fourth,
its domain and smoothness class, and the orthogonal projection of a point (eq. 17).

Add a path kind by subclassing :class:`Curve` (implement ``_jet``); the scenario layer registers
kinds by name (:mod:`pathctl.app.registry`).
"""

from pathctl.paths.analytic import Circle, Helix, Line, Shifted
from pathctl.paths.base import C_INFINITY, MAX_ORDER, Curve, FloatArray, as_vector3
from pathctl.paths.linearc import BlendedPolyline
from pathctl.paths.splines import ArcLengthSpline, BSplinePath, WaypointSpline

__all__ = [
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
