"""Analytic curves by arc length: the helix of eq. (57), a line, a circle, and a shifted copy."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pathctl.config import FINITE, POSITIVE, REQUIRED, Config, Vector, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.base import Curve, FloatArray, as_vector3


@dataclass(frozen=True)
class HelixConfig(Config):
    """The helix of eq. (57) (:class:`Helix`)."""

    what = "a helix"
    a: float = setting(1.0, unit="m", doc="radius", check=POSITIVE)
    b: float = setting(0.1, unit="m", doc="rise per radian (2π b per turn)", check=FINITE)


@dataclass(frozen=True)
class LineConfig(Config):
    """A straight line (:class:`Line`), unbounded or from its origin over ``length``."""

    what = "a line path"
    origin: list[float] = setting(REQUIRED, unit="m", doc="the point at s = 0", check=Vector(3))
    direction: list[float] = setting(REQUIRED, doc="its direction (normalised)", check=Vector(3))
    length: float | None = setting(
        None, unit="m", doc="length from the origin (unbounded if not given)", check=POSITIVE
    )


@dataclass(frozen=True)
class CircleConfig(Config):
    """A circle (:class:`Circle`), s from its start point."""

    what = "a circle"
    center: tuple[float, ...] = setting(
        (0.0, 0.0, 0.0), unit="m", doc="its centre", check=Vector(3)
    )
    radius: float = setting(1.0, unit="m", doc="its radius", check=POSITIVE)
    normal: tuple[float, ...] = setting((0.0, 0.0, 1.0), doc="the plane's normal", check=Vector(3))
    start: tuple[float, ...] = setting(
        (1.0, 0.0, 0.0), doc="direction from the centre to r(0)", check=Vector(3)
    )


class Helix(Curve):
    """Cylindrical helix of eq. (57): ``r(s) = (a cos(s/c), a sin(s/c), b s/c)``, c = sqrt(a² + b²).

    ``a`` is the radius (m, > 0) and ``2 pi b`` the rise per turn (m). Curvature κ = a/c² and torsion
    τ = b/c² are constant. The domain is unbounded unless ``s_min``/``s_max`` are given.
    """

    def __init__(
        self,
        a: float = HelixConfig.a,
        b: float = HelixConfig.b,
        *,
        s_min: float = -math.inf,
        s_max: float = math.inf,
    ) -> None:
        HelixConfig(a=a, b=b)  # the checks of a and b
        a, b = float(a), float(b)
        if not (s_min < s_max) or math.isnan(s_min) or math.isnan(s_max):
            raise InvalidParameterError(f"need s_min < s_max, got [{s_min}, {s_max}]")
        self.a, self.b = a, b
        self.c = math.hypot(a, b)
        self.s_min, self.s_max = float(s_min), float(s_max)

    @property
    def kappa(self) -> float:
        """Curvature a/c² (1/m)."""
        return self.a / self.c**2

    @property
    def tau(self) -> float:
        """Torsion b/c² (1/m)."""
        return self.b / self.c**2

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        a, b, c = self.a, self.b, self.c
        phi = s / c
        cs, sn = np.cos(phi), np.sin(phi)
        zero = np.zeros_like(s)
        out = np.empty((order + 1, s.size, 3))
        # d^k/ds^k of (a cos phi, a sin phi) rotates by 90 degrees and scales by 1/c per order.
        planar = [(cs, sn), (-sn, cs), (-cs, -sn), (sn, -cs), (cs, sn)]
        for k in range(order + 1):
            x, y = planar[k]
            scale = a / c**k
            z = b * s / c if k == 0 else (np.full_like(s, b / c) if k == 1 else zero)
            out[k, :, 0] = scale * x
            out[k, :, 1] = scale * y
            out[k, :, 2] = z
        return out

    def _jet_at(self, s: float, order: int) -> FloatArray:
        a, b, c = self.a, self.b, self.c
        cs, sn = math.cos(s / c), math.sin(s / c)
        planar = ((cs, sn), (-sn, cs), (-cs, -sn), (sn, -cs), (cs, sn))
        rows = []
        for k in range(order + 1):
            x, y = planar[k]
            scale = a / c**k
            rows.append((scale * x, scale * y, b * s / c if k == 0 else (b / c if k == 1 else 0.0)))
        return np.array(rows)

    def __repr__(self) -> str:
        return f"Helix(a={self.a:g}, b={self.b:g})"


class Line(Curve):
    """Straight line ``r(s) = origin + s u`` with unit direction u; curvature zero everywhere."""

    def __init__(
        self,
        origin: ArrayLike,
        direction: ArrayLike,
        *,
        s_min: float = -math.inf,
        s_max: float = math.inf,
    ) -> None:
        self.origin = as_vector3(origin, "origin")
        d = as_vector3(direction, "direction")
        norm = float(np.linalg.norm(d))
        if norm < 1e-12:
            raise InvalidParameterError("line direction must be a non-zero vector")
        if not (s_min < s_max):
            raise InvalidParameterError(f"need s_min < s_max, got [{s_min}, {s_max}]")
        self.direction = d / norm
        self.s_min, self.s_max = float(s_min), float(s_max)

    @classmethod
    def through(cls, start: ArrayLike, end: ArrayLike) -> Line:
        """The segment from ``start`` (s = 0) to ``end`` (s = its length)."""
        a, b = as_vector3(start, "start"), as_vector3(end, "end")
        length = float(np.linalg.norm(b - a))
        if length < 1e-12:
            raise InvalidParameterError("a line segment needs two distinct points")
        return cls(a, b - a, s_min=0.0, s_max=length)

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        out = np.zeros((order + 1, s.size, 3))
        out[0] = self.origin + s[:, None] * self.direction
        if order >= 1:
            out[1] = self.direction
        return out

    def __repr__(self) -> str:
        return f"Line(origin={self.origin.tolist()}, direction={self.direction.tolist()})"


class Circle(Curve):
    """Circle of radius R (m) about ``center`` in the plane normal to ``normal``.

    ``r(s) = center + R (cos(s/R) e1 + sin(s/R) e2)`` with e1 the unit ``start`` direction projected
    on the plane and e2 = normal x e1, so the circle runs counter-clockwise about ``normal``.
    """

    def __init__(
        self,
        center: ArrayLike = CircleConfig.center,
        radius: float = CircleConfig.radius,
        normal: ArrayLike = CircleConfig.normal,
        start: ArrayLike = CircleConfig.start,
        *,
        s_min: float = -math.inf,
        s_max: float = math.inf,
    ) -> None:
        self.center = as_vector3(center, "center")
        radius = float(CircleConfig.check("radius", radius))
        n = as_vector3(normal, "normal")
        if np.linalg.norm(n) < 1e-12:
            raise InvalidParameterError("circle normal must be a non-zero vector")
        n = n / np.linalg.norm(n)
        e1 = as_vector3(start, "start")
        e1 = e1 - (e1 @ n) * n
        if np.linalg.norm(e1) < 1e-9:
            raise InvalidParameterError("circle start direction must not be parallel to its normal")
        if not (s_min < s_max):
            raise InvalidParameterError(f"need s_min < s_max, got [{s_min}, {s_max}]")
        self.radius = radius
        self.normal = n
        self.e1 = e1 / np.linalg.norm(e1)
        self.e2 = np.cross(n, self.e1)
        self.s_min, self.s_max = float(s_min), float(s_max)
        unbounded = math.isinf(self.s_min) and math.isinf(self.s_max)
        self.period = 2.0 * math.pi * radius if unbounded else None

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        R = self.radius
        phi = s / R
        cs, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
        planar = [(cs, sn), (-sn, cs), (-cs, -sn), (sn, -cs), (cs, sn)]
        out = np.empty((order + 1, s.size, 3))
        for k in range(order + 1):
            x, y = planar[k]
            out[k] = R ** (1 - k) * (x * self.e1 + y * self.e2)
        out[0] += self.center
        return out

    def __repr__(self) -> str:
        return f"Circle(center={self.center.tolist()}, radius={self.radius:g})"


class Shifted(Curve):
    """``curve`` translated by ``offset`` (m): r(s) = r0(s) + offset; same domain and class."""

    def __init__(self, curve: Curve, offset: ArrayLike) -> None:
        self.base = curve
        self.offset = as_vector3(offset, "offset")
        self.s_min, self.s_max, self.smoothness = curve.s_min, curve.s_max, curve.smoothness
        self.period = curve.period

    @property
    def breakpoints(self) -> FloatArray:
        """The arc lengths (m) where the path's pieces join."""
        return self.base.breakpoints

    @property
    def piece_smoothness(self) -> float:
        """How many derivatives of r(s) exist inside a piece (infinitely many for an analytic path)."""
        return self.base.piece_smoothness

    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        out = self.base._jet(s, order)
        out[0] += self.offset
        return out

    def continuity(self) -> list[tuple[float, int, float, float]]:
        """The base curve's: a translation changes no join."""
        return self.base.continuity()

    def join_smoothness(self) -> FloatArray:
        """The base curve's."""
        return self.base.join_smoothness()

    def feeds(self) -> list[tuple[float, float, float | None, bool, int, bool]] | None:
        """The base curve's: a translation changes no feed."""
        return self.base.feeds()

    def __repr__(self) -> str:
        return f"{self.base!r} shifted by {self.offset.tolist()}"
