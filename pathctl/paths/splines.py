"""A curve through user-supplied 3-D waypoints, re-parametrized by arc length.

An interpolating B-spline g(u) of degree 3 or 5 (scipy's ``make_interp_spline``, chord-length
parameter u) is re-parametrized by arc length ``s(u) = ∫ |g'(u)| du``. The map u(s) is inverted by
Newton's method on a composite Gauss–Legendre quadrature of |g'|, and the s-derivatives follow from
g's u-derivatives by the chain rule (Faà di Bruno), so |r'(s)| = 1 holds to rounding error.

A spline of degree k with simple knots is of class C^(k-1): cubic -> C2 (Bishop only), quintic -> C4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from pathctl.config import REQUIRED, Choice, Config, Number, Points, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.base import MAX_EXTENT, Curve, FloatArray

if TYPE_CHECKING:
    from scipy.interpolate import BSpline

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_SUBDIVISIONS = 8  # sub-intervals per knot span for the arc-length table


class ArcLengthSpline(Curve):
    """A scipy B-spline g(u) in R^3 re-parametrized by arc length, s in [0, length].

    Degree k with simple knots gives class C^(k-1), C∞ between the knots (the breakpoints).
    """

    def __init__(self, g: BSpline, what: str = "spline") -> None:
        degree = int(g.k)
        self.degree = degree
        self.smoothness = float(degree - 1)
        self._g = g
        self._dg = [g.derivative(k) for k in range(1, min(degree, 4) + 1)]
        knots = np.unique(g.t[degree : len(g.t) - degree])
        self._u_nodes, self._s_nodes = self._arc_length_table(knots)
        self._du_ds = 1.0 / np.maximum(self._speed(self._u_nodes), 1e-300)  # at the nodes
        self._u_knots = knots
        self.s_min, self.s_max = 0.0, float(self._s_nodes[-1])
        cusp = self._cusp(knots)
        if cusp is not None:
            raise InvalidParameterError(
                f"the {what} has a cusp (it stops and turns back at s ≈ {self._s_of_u(cusp):.4g} m,"
                f" u = {cusp:.4g}); move or remove the points there, or space them more evenly"
            )

    @property
    def piece_smoothness(self) -> float:
        """How many derivatives of r(s) exist inside a piece (infinitely many, a polynomial)."""
        return math.inf  # polynomial between the knots

    # -- arc length --------------------------------------------------------------------------

    def _cusp(self, knots: FloatArray) -> float | None:
        """A parameter u where g stops (|g'| ≈ 0) or turns back (its tangent reverses between two
        close samples), else None. A sampled minimum of |g'| is refined on its neighbourhood, so a
        zero between samples is found."""
        u = np.linspace(knots[0], knots[-1], 20 * len(knots) + 1)
        d = self._dg[0](u)
        speed = np.linalg.norm(d, axis=1)
        top = float(speed.max())
        if top == 0.0:
            return float(u[0])
        tangent = d / np.maximum(speed, 1e-300)[:, None]
        turns = np.einsum("ij,ij->i", tangent[:-1], tangent[1:]) < 0.0
        if turns.any():
            return float(u[int(np.argmax(turns))])
        inner = np.flatnonzero((speed[1:-1] <= speed[:-2]) & (speed[1:-1] <= speed[2:])) + 1
        for i in [0, len(u) - 1, *inner[speed[inner] < 1e-2 * top].tolist()]:
            lo, hi = u[max(i - 1, 0)], u[min(i + 1, len(u) - 1)]
            from scipy.optimize import minimize_scalar  # on first use (0.35 s to load)

            found = minimize_scalar(
                lambda x: float(np.linalg.norm(self._dg[0](x))),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-12 * max(1.0, abs(hi))},
            )
            if found.fun <= 1e-6 * top:
                return float(found.x)
        return None

    def _s_of_u(self, u: float) -> float:
        return float(np.interp(u, self._u_nodes, self._s_nodes))

    def _speed(self, u: FloatArray) -> FloatArray:
        return np.linalg.norm(self._dg[0](u), axis=-1)

    def _quad_speed(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """∫_a^b |g'(u)| du elementwise, by 12-point Gauss–Legendre (a, b in one knot span)."""
        half = 0.5 * (b - a)
        u = 0.5 * (a + b)[:, None] + half[:, None] * _GL_X[None, :]
        return half * (self._speed(u.reshape(-1)).reshape(u.shape) @ _GL_W)

    def _arc_length_table(self, knots: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Nodes u_j (every knot included) and s(u_j), refined until the quadrature converges.

        An interval is split while its 12-point Gauss–Legendre arc length differs from the sum over
        its two halves by more than 1e-15 of the total length.
        """
        u = np.unique(
            np.concatenate(
                [
                    np.linspace(a, b, _SUBDIVISIONS + 1)
                    for a, b in zip(knots[:-1], knots[1:], strict=True)
                ]
            )
        )
        for _ in range(30):
            a, b = u[:-1], u[1:]
            m = 0.5 * (a + b)
            whole = self._quad_speed(a, b)
            halves = self._quad_speed(a, m) + self._quad_speed(m, b)
            bad = np.abs(whole - halves) > 1e-15 * max(halves.sum(), 1.0)
            if not bad.any():
                break
            u = np.sort(np.concatenate([u, m[bad]]))
        lengths = self._quad_speed(u[:-1], u[1:])
        return u, np.concatenate([[0.0], np.cumsum(lengths)])

    def u_of_s(self, s: FloatArray) -> FloatArray:
        """Spline parameter u at arc length s (inverse of s(u)), by Newton's method."""
        shape = np.shape(s)
        s = np.atleast_1d(np.asarray(s, dtype=float)).reshape(-1)
        j = np.clip(np.searchsorted(self._s_nodes, s, side="right") - 1, 0, len(self._u_nodes) - 2)
        s0, s1 = self._s_nodes[j], self._s_nodes[j + 1]
        u0, u1 = self._u_nodes[j], self._u_nodes[j + 1]
        # start from the cubic Hermite interpolant of u(s) on the node's interval (du/ds = 1/|g'|
        # at both ends): within ~1e-12 of the root, so that one Newton step lands within rounding
        # (its error is the square of the start's), where the linear start needed a second step
        # and a third to confirm it (each a 12-point quadrature)
        h = s1 - s0
        x = (s - s0) / h
        du = u1 - u0
        m0, m1 = self._du_ds[j] * h, self._du_ds[j + 1] * h
        u = np.clip(
            u0 + x * (m0 + x * (3.0 * du - 2.0 * m0 - m1 + x * (m0 + m1 - 2.0 * du))), u0, u1
        )
        for _ in range(8):
            step = (s0 + self._quad_speed(u0, u) - s) / self._speed(u)
            u = np.clip(u - step, u0, u1)
            if np.max(np.abs(step), initial=0.0) < 1e-9 * (1.0 + np.abs(u).max()):
                break  # quadratic convergence: the step just taken left < 1e-17 relative
        return u.reshape(shape)

    @property
    def breakpoints(self) -> FloatArray:
        """Arc lengths of the interior knots, where r^(degree) jumps (a closed spline: on its
        first lap, the seam at 0 included)."""
        inner = np.interp(self._u_knots[1:-1], self._u_nodes, self._s_nodes)
        return inner if self.period is None else np.concatenate([[0.0], inner])

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        u = self.u_of_s(s)
        g = [self._g(u)] + [d(u) for d in self._dg[:order]]
        g += [np.zeros_like(g[0])] * (order + 1 - len(g))  # derivatives above the degree vanish
        out = np.empty((order + 1, s.size, 3))
        out[0] = g[0]
        if order == 0:
            return out
        g1 = g[1]
        sigma = np.linalg.norm(g1, axis=-1)[:, None]
        u1 = 1.0 / sigma  # du/ds
        out[1] = g1 * u1
        if order == 1:
            return out
        g2 = g[2]
        sigma_u = np.sum(g1 * g2, axis=-1, keepdims=True) / sigma
        u2 = -sigma_u / sigma**3  # d²u/ds²
        out[2] = g2 * u1**2 + g1 * u2
        if order == 2:
            return out
        g3 = g[3]
        sigma_uu = (np.sum(g2 * g2 + g1 * g3, axis=-1, keepdims=True) - sigma_u**2) / sigma
        u3 = (-sigma_uu / sigma**3 + 3.0 * sigma_u**2 / sigma**4) / sigma  # d³u/ds³
        out[3] = g3 * u1**3 + 3.0 * g2 * u1 * u2 + g1 * u3
        if order == 3:
            return out
        g4 = g[4]
        dot23 = np.sum(g2 * g3, axis=-1, keepdims=True)
        dot14 = np.sum(g1 * g4, axis=-1, keepdims=True)
        sigma_uuu = (3.0 * dot23 + dot14 - 3.0 * sigma_u * sigma_uu) / sigma
        # f(u) = du/ds = 1/sigma and its u-derivatives give d^4u/ds^4 = f (f_u^3 + 4 f f_u f_uu + f^2 f_uuu).
        f, f_u = u1, -sigma_u / sigma**2
        f_uu = -sigma_uu / sigma**2 + 2.0 * sigma_u**2 / sigma**3
        f_uuu = (
            -sigma_uuu / sigma**2
            + 6.0 * sigma_u * sigma_uu / sigma**3
            - 6.0 * sigma_u**3 / sigma**4
        )
        u4 = f * (f_u**3 + 4.0 * f * f_u * f_uu + f**2 * f_uuu)
        out[4] = g4 * u1**4 + 6.0 * g3 * u1**2 * u2 + g2 * (3.0 * u2**2 + 4.0 * u1 * u3) + g1 * u4
        return out

    def __repr__(self) -> str:
        return f"{type(self).__name__}(degree={self.degree}, length={self.length:.4g} m)"


#: The waypoints of a spline or polyline path: inline, or a data file (:func:`load_points`).
POINTS = setting(
    REQUIRED,
    unit="m",
    doc="waypoints [[x, y, z], ...], or a file: .csv / .txt (3 columns), .npy",
    check=Points(),
)


@dataclass(frozen=True)
class WaypointsConfig(Config):
    """An interpolating spline through waypoints (:class:`WaypointSpline`)."""

    what = "a waypoints path"
    points: Any = POINTS
    degree: int = setting(3, doc="3 (class C2) or 5 (C4)", check=Choice((3, 5)))


@dataclass(frozen=True)
class BSplineConfig(Config):
    """A clamped uniform B-spline on control points (:class:`BSplinePath`)."""

    what = "a bspline path"
    points: Any = setting(
        REQUIRED,
        unit="m",
        doc="control points [[x, y, z], ...], or a data file like waypoints",
        check=Points(),
    )
    degree: int = setting(
        3, doc="the B-spline's degree (class C^(degree-1))", check=Number(2, 5, integer=True)
    )


class WaypointSpline(ArcLengthSpline):
    """Interpolating spline through ``waypoints`` (shape (n, 3), metres), with s in [0, length].

    ``degree`` is 3 (class C2) or 5 (class C4); at least degree + 1 waypoints are needed and no two
    consecutive waypoints may coincide.
    """

    def __init__(self, waypoints: ArrayLike, degree: int = WaypointsConfig.degree) -> None:
        WaypointsConfig.check("degree", degree)
        pts = _points(waypoints, degree + 1, "waypoints", f"a degree-{degree} spline")
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        self.waypoints = pts
        from scipy.interpolate import make_interp_spline  # on first use

        scale = max(float(np.ptp(pts, axis=0).max()), 1e-300)
        closed = bool(np.linalg.norm(pts[-1] - pts[0]) <= 1e-9 * scale) and len(pts) > degree + 1
        if closed:  # the last point is the first: a periodic spline, no seam
            pts = pts.copy()
            pts[-1] = pts[0]
            g = make_interp_spline(u, pts, k=degree, bc_type="periodic")
        else:
            g = make_interp_spline(u, pts, k=degree)
        super().__init__(g, "spline through these waypoints")
        if closed:
            self.lap = self.s_max  #: one lap's length (m)
            self.period = self.lap
            self.s_min, self.s_max = -math.inf, math.inf

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        if self.period is not None:  # a closed spline: s read on the first lap
            s = np.mod(s, self.period)
        return super()._jet(s, order)

    def __repr__(self) -> str:
        closed = ", closed" if self.period is not None else ""
        return f"WaypointSpline({len(self.waypoints)} waypoints, degree={self.degree}{closed})"


class BSplinePath(ArcLengthSpline):
    """A clamped B-spline of ``degree`` 2-5 on ``control_points`` (n, 3) (m), by arc length.

    Uniform knots, clamped so that the path starts at the first control point and ends at the last.
    Class C^(degree-1): degree 2 (C1) and 3 (C2) are accepted by Bishop only, 4 and 5 by both frames.
    """

    def __init__(self, control_points: ArrayLike, degree: int = BSplineConfig.degree) -> None:
        BSplineConfig.check("degree", degree)
        degree = int(degree)
        pts = _points(control_points, degree + 1, "control points", f"a degree-{degree} B-spline")
        n = len(pts)
        inner = np.linspace(0.0, 1.0, n - degree + 1)
        knots = np.concatenate([np.zeros(degree), inner, np.ones(degree)])
        self.control_points = pts
        from scipy.interpolate import BSpline  # on first use

        super().__init__(BSpline(knots, pts, degree), "B-spline")

    def __repr__(self) -> str:
        return f"BSplinePath({len(self.control_points)} control points, degree={self.degree})"


def _points(value: ArrayLike, minimum: int, name: str, what: str) -> FloatArray:
    pts = np.asarray(value, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InvalidParameterError(f"{name} must have shape (n, 3), got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        row = int(np.argwhere(~np.isfinite(pts))[0, 0])
        raise InvalidParameterError(f"{name} must be finite numbers; row {row} is {pts[row]}")
    far = np.nonzero(np.abs(pts).max(axis=1) > MAX_EXTENT)[0]
    if far.size:
        raise InvalidParameterError(
            f"row {int(far[0])} of the {name} lies {np.abs(pts[far[0]]).max():.3g} m out, past"
            f" the {MAX_EXTENT:g} m a path may span (an overflowing number?)"
        )
    if len(pts) < minimum:
        raise InvalidParameterError(f"{what} needs at least {minimum} {name}, got {len(pts)}")
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    scale = max(float(np.ptp(pts, axis=0).max()), 1e-300)
    repeated = np.nonzero(chords <= 1e-12 * scale)[0]
    if repeated.size:
        i = int(repeated[0])
        raise InvalidParameterError(
            f"{name} {i} and {i + 1} coincide ({pts[i].tolist()}); consecutive {name} must be distinct"
        )
    return pts
