"""Line-arc paths: straight segments through waypoints, corners rounded by circular arcs.

Each interior waypoint P_i is replaced by the arc of radius ``blend_radius`` tangent to both segments
that meet there, so the path has a continuous tangent (class C1) and is made of C∞ pieces: lines
(κ = 0) and arcs (κ = 1/radius). The curvature jumps at the joins, which are the curve's breakpoints.
Serret–Frenet is undefined on the straight parts; the Bishop frame carries through them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pathctl.config import POSITIVE, REQUIRED, Config, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.base import Curve, FloatArray
from pathctl.paths.splines import POINTS


@dataclass(frozen=True)
class PolylineConfig(Config):
    """Line segments through waypoints, corners rounded by arcs (:class:`BlendedPolyline`)."""

    what = "a polyline path"
    points: Any = POINTS
    blend_radius: float = setting(
        REQUIRED, unit="m", doc="radius of the corner arcs", check=POSITIVE
    )


class BlendedPolyline(Curve):
    """Segments through ``waypoints`` (n, 3) with corners rounded by arcs of ``blend_radius`` (m).

    s runs from 0 at the first waypoint to the length at the last. Class C1 (piecewise C∞).
    """

    smoothness = 1.0

    @property
    def piece_smoothness(self) -> float:
        """How many derivatives of r(s) exist inside a piece (infinitely many for lines and arcs)."""
        return math.inf

    def __init__(self, waypoints: ArrayLike, blend_radius: float) -> None:
        pts = np.asarray(waypoints, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise InvalidParameterError(f"waypoints must have shape (n >= 2, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise InvalidParameterError("waypoints must be finite numbers")
        radius = float(PolylineConfig.check("blend_radius", blend_radius))
        seg = np.diff(pts, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        if np.any(lengths < 1e-12):
            i = int(np.argmin(lengths))
            raise InvalidParameterError(f"waypoints {i} and {i + 1} coincide")
        u = seg / lengths[:, None]
        # Tangent length of each corner's arc: radius * tan(α/2), α the turning angle.
        cut = np.zeros(len(pts))
        arcs = []
        for i in range(1, len(pts) - 1):
            cos_a = float(np.clip(u[i - 1] @ u[i], -1.0, 1.0))
            alpha = math.acos(cos_a)
            if alpha > math.pi - 1e-9:
                raise InvalidParameterError(f"the path turns back on itself at waypoint {i}")
            cut[i] = radius * math.tan(alpha / 2)
            arcs.append(alpha)
        for i in range(len(seg)):
            if cut[i] + cut[i + 1] > lengths[i] + 1e-12:
                raise InvalidParameterError(
                    f"blend_radius {radius:g} m is too large for segment {i} ({lengths[i]:.4g} m"
                    f" long, the arcs need {cut[i] + cut[i + 1]:.4g} m): use a smaller radius"
                )
        # Pieces: (kind, s_start, length, data) with kind "line" (A, u) or "arc" (C, n, t0, radius).
        pieces: list[tuple] = []
        s = 0.0
        for i in range(len(seg)):
            start = pts[i] + cut[i] * u[i]
            line_len = lengths[i] - cut[i] - cut[i + 1]
            if line_len > 1e-12:
                pieces.append(("line", s, line_len, (start, u[i])))
                s += line_len
            if i + 1 < len(pts) - 1 and arcs[i] > 1e-12:
                alpha = arcs[i]
                a = pts[i + 1] - cut[i + 1] * u[i]  # where the arc starts
                n = u[i + 1] - (u[i + 1] @ u[i]) * u[i]
                n /= np.linalg.norm(n)
                pieces.append(("arc", s, radius * alpha, (a + radius * n, n, u[i].copy(), radius)))
                s += radius * alpha
        self.waypoints, self.blend_radius = pts, radius
        self._pieces = pieces
        self._starts = np.array([p[1] for p in pieces])
        self.s_min, self.s_max = 0.0, s

    @property
    def breakpoints(self) -> FloatArray:
        """Arc lengths of the joins between lines and arcs (where the curvature jumps)."""
        return self._starts[1:]

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        out = np.zeros((order + 1, s.size, 3))
        idx = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._pieces) - 1)
        for k, (kind, s0, _, data) in enumerate(self._pieces):
            sel = idx == k
            if not np.any(sel):
                continue
            x = (s[sel] - s0)[:, None]
            if kind == "line":
                a, u = data
                out[0, sel] = a + x * u
                if order >= 1:
                    out[1, sel] = u
            else:
                c, n, t0, R = data
                phi = x / R
                cs, sn = np.cos(phi), np.sin(phi)
                # r = C + R (-n cos φ + t0 sin φ); each s-derivative advances φ by 90° and adds 1/R.
                basis = [(-cs, sn), (sn, cs), (cs, -sn), (-sn, -cs), (-cs, sn)]
                for j in range(order + 1):
                    bn, bt = basis[j]
                    out[j, sel] = R ** (1 - j) * (bn * n + bt * t0)
                out[0, sel] += c
        return out

    def __repr__(self) -> str:
        return f"BlendedPolyline({len(self.waypoints)} waypoints, blend radius {self.blend_radius:g} m)"
