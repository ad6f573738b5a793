"""Curves r(s) parametrized by arc length s (metres), vectorized over arrays of s.

A :class:`Curve` gives the position and its derivatives with respect to s up to the fourth,
``curve.jet(s, n)`` (the fourth serves the time derivative of the torsion in the controller).
Since s is arc length, ``r'(s) = T(s)`` is a unit vector (eq. 1a). Each curve declares its domain
[s_min, s_max] (possibly unbounded) and its smoothness class C^k, which the frames check
against Table 1 of the paper (Serret–Frenet needs C3, Bishop C2).

Shapes: a scalar s gives arrays of shape (3,) per derivative; an array of shape (m,) gives (m, 3).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pathctl.arrays import FloatArray
from pathctl.exceptions import DomainError, InvalidParameterError, ProjectionError

#: Smoothness class of an analytic curve (C-infinity).
C_INFINITY = math.inf

#: How far from its origin a path's coordinates may lie, m: no arm's path spans 10 km, and a
#: number past it is an overflow (a G-code word of 400 digits, a point table's 1e308).
MAX_EXTENT = 1e4

#: Highest derivative order a curve provides (r, r', r'', r''', r'''').
MAX_ORDER = 4


def as_vector3(value: ArrayLike, name: str) -> FloatArray:
    """Return ``value`` as a finite float64 vector of shape (3,), or raise a clear error."""
    v = np.asarray(value, dtype=float)
    if v.shape != (3,):
        raise InvalidParameterError(f"{name} must be a 3-D vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidParameterError(f"{name} must be finite, got {v}")
    return v


class Curve(ABC):
    """A regular curve r(s) in R^3 parametrized by arc length s.

    Subclasses implement :meth:`_jet` on a 1-D float array already checked to lie in the domain.
    """

    #: Lower and upper end of the domain of s in metres (``-inf``/``inf`` when unbounded).
    s_min: float = -math.inf
    s_max: float = math.inf
    #: Smoothness class k of C^k (``C_INFINITY`` for analytic curves).
    smoothness: float = C_INFINITY
    #: A closed curve's length (m): r(s + period) = r(s) on its unbounded domain; None when open.
    period: float | None = None

    @property
    def piece_smoothness(self) -> float:
        """Smoothness class between breakpoints (the same as :attr:`smoothness` unless the curve
        is made of pieces, like a line-arc path: C1 overall, C∞ piecewise)."""
        return self.smoothness

    @property
    def bounded(self) -> bool:
        """True when both ends of the domain are finite."""
        return math.isfinite(self.s_min) and math.isfinite(self.s_max)

    @property
    def length(self) -> float:
        """Arc length of the domain in metres (``inf`` when unbounded; one lap of a closed curve)."""
        return self.period if self.period is not None else self.s_max - self.s_min

    @property
    def breakpoints(self) -> FloatArray:
        """Values of s inside the domain where derivatives above the smoothness class jump."""
        return np.empty(0)

    def join_smoothness(self) -> FloatArray:
        """The smoothness class k (C^k, by arc length) at each of :attr:`breakpoints`: the curve's
        class by default (a spline of degree d: d − 1 at every knot)."""
        return np.full(len(self.breakpoints), float(self.smoothness))

    def feeds(self) -> list[tuple[float, float, float | None, bool, int, bool]] | None:
        """The tool path's own feeds per piece, where it has them (an imported G-code program:
        :meth:`~pathctl.paths.segments.Segments.feeds`); None for a curve without."""
        return None

    def continuity(self) -> list[tuple[float, int, float, float]]:
        """Per join (breakpoint): (s in m, geometric continuity 0, 1 or 2, the tangent's turn in
        rad, the curvature vector's jump in 1/m), from the pieces on either side (the left one
        read 1e-9 m before the join, whose effect on the jump is 1e-9 times the curvature's
        rate)."""
        breaks = self.breakpoints
        if not breaks.size:
            return []
        left = self.jet(np.maximum(breaks - 1e-9, self.s_min), 2)  # all joins in one evaluation
        right = self.jet(breaks, 2)
        out = []
        for i, b in enumerate(breaks.tolist()):
            t0, t1 = left[1, i], right[1, i]
            turn = math.atan2(float(np.linalg.norm(np.cross(t0, t1))), float(t0 @ t1))
            jump = float(np.linalg.norm(left[2, i] - right[2, i]))
            curvature = float(np.linalg.norm(right[2, i]))
            level = 0 if turn > 1e-6 else (1 if jump > 1e-6 * (1 + curvature) else 2)
            out.append((b, level, turn, jump))
        return out

    def continuity_summary(self) -> dict[str, Any]:
        """:meth:`continuity` counted: joins by level (G0, G1, G2) and the largest curvature
        jump (1/m) and tangent turn (rad)."""
        joins = self.continuity()
        return {
            "joins": len(joins),
            **{f"G{k}": sum(1 for j in joins if j[1] == k) for k in (0, 1, 2)},
            "largest_curvature_jump": max((j[3] for j in joins), default=0.0),
            "largest_turn": max((j[2] for j in joins), default=0.0),
        }

    # -- evaluation -------------------------------------------------------------------------

    def check_s(self, s: ArrayLike) -> FloatArray:
        """Return s as a float array after checking it is finite and inside the domain."""
        arr = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise DomainError(f"curve parameter s must be finite, got {s!r}")
        if arr.size and (arr.min() < self.s_min or arr.max() > self.s_max):
            bad = arr.min() if arr.min() < self.s_min else arr.max()
            raise DomainError(
                f"s = {bad:.9g} m lies outside the domain [{self.s_min:.9g}, {self.s_max:.9g}] m"
                f" of {self!r}"
            )
        return arr

    def jet(self, s: ArrayLike, order: int = MAX_ORDER) -> FloatArray:
        """Return ``[r, r', ..., r^(order)]`` at s, shape ``(order + 1, *np.shape(s), 3)``.

        Derivatives are with respect to arc length: r' = T (unit), r'' = dT/ds, r''' = d²T/ds².
        """
        if order not in range(MAX_ORDER + 1):
            raise InvalidParameterError(f"order must be 0..{MAX_ORDER}, got {order!r}")
        arr = self.check_s(s)
        out = self._jet(arr.reshape(-1), order)
        return out.reshape((order + 1, *arr.shape, 3))

    def jet_at(self, s: float, order: int = MAX_ORDER) -> FloatArray:
        """``[r, r', ..., r^(order)]`` at one float s, shape (order + 1, 3): the inner loop's path."""
        if not (self.s_min <= s <= self.s_max):  # also False for NaN
            self.check_s(s)  # raises the detailed error
        return self._jet_at(float(s), order)

    def _jet_at(self, s: float, order: int) -> FloatArray:
        return self._jet(np.array([s]), order)[:, 0, :]

    def __call__(self, s: ArrayLike, order: int = 0) -> FloatArray:
        """Return the ``order``-th derivative of r at s (``order = 0``: the position, m)."""
        return self.jet(s, order)[order]

    @abstractmethod
    def _jet(self, s: FloatArray, order: int) -> FloatArray:
        """Derivatives 0..order at the 1-D array s, shape (order + 1, len(s), 3)."""

    # -- orthogonal projection ------------------------------------------------------------------

    def orthogonality(self, p: ArrayLike, s: ArrayLike) -> FloatArray:
        """Residual of eq. (17), ``<T(s), p - r(s)>`` in metres (zero at an orthogonal projection)."""
        r, t = self.jet(s, 1)
        return np.einsum("...i,...i->...", t, np.asarray(p, dtype=float) - r)

    def project(
        self,
        p: ArrayLike,
        s_guess: float | None = None,
        *,
        window: tuple[float, float] | None = None,
        tol: float = 1e-12,
    ) -> float:
        """Arc length s* of the orthogonal projection of the point p (m) on the curve.

        s* solves ``<T(s*), p - r(s*)> = 0`` (eq. 17) to ``tol`` (scaled by max(1, |p - r|)).
        With ``s_guess``, the local solution nearest the guess is returned (Newton's method, the
        derivative of the residual being ``<dT/ds, p - r> - 1``). Without it, the globally nearest
        orthogonal projection over ``window`` (default: the whole domain, which must then be
        bounded) is returned.
        """
        point = as_vector3(p, "p")
        if s_guess is not None:
            return self._newton_projection(point, float(self.check_s(s_guess)), tol)
        lo, hi = window if window is not None else (self.s_min, self.s_max)
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            raise ProjectionError(
                f"a global projection needs a finite search window; the domain of {self!r} is"
                f" [{self.s_min}, {self.s_max}]: pass window=(s_lo, s_hi) or s_guess"
            )
        self.check_s([lo, hi])
        return self._global_projection(point, lo, hi, tol)

    def project_many(
        self,
        points: ArrayLike,
        window: tuple[float, float],
        *,
        samples: int = 2001,
        tol: float = 1e-12,
        chunk: int = 4096,
    ) -> FloatArray:
        """Orthogonal projections of many points (n, 3) at once, vectorized: shape (n,).

        Each point starts from its nearest of ``samples`` points of the window and takes Newton
        steps on eq. (17). Where no orthogonal projection is found inside the window (the nearest
        point is an end), the entry is NaN.
        """
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InvalidParameterError(f"points must have shape (n, 3), got {pts.shape}")
        lo, hi = (float(x) for x in window)
        self.check_s([lo, hi])
        grid = np.linspace(lo, hi, samples)
        rg = self(grid)
        rg2 = (rg**2).sum(axis=1)
        out = np.empty(len(pts))
        for start in range(0, len(pts), chunk):
            p = pts[start : start + chunk]
            # argmin over the grid of |p - r|² = |p|² - 2 p·r + |r|² (|p|² is the same per row).
            s = grid[np.argmin(rg2[None, :] - 2.0 * (p @ rg.T), axis=1)]
            for _ in range(50):
                r, t, dt = self.jet(s, 2)
                e = p - r
                f = np.einsum("ij,ij->i", t, e)
                df = np.einsum("ij,ij->i", dt, e) - 1.0
                step = np.where(df < 0.0, f / np.where(df < 0.0, df, -1.0), 0.0)
                s = np.clip(s - step, lo, hi)
                if np.all(np.abs(f) <= tol * np.maximum(1.0, np.linalg.norm(e, axis=1))):
                    break
            r, t = self.jet(s, 1)
            e = p - r
            f = np.einsum("ij,ij->i", t, e)
            ok = np.abs(f) <= 1e-9 * np.maximum(1.0, np.linalg.norm(e, axis=1))
            out[start : start + chunk] = np.where(ok, s, np.nan)
        return out

    def _residual_and_slope(self, p: FloatArray, s: float) -> tuple[float, float, float]:
        r, t, dt = self.jet(s, 2)
        e = p - r
        return float(t @ e), float(dt @ e) - 1.0, float(np.linalg.norm(e))

    def _newton_projection(self, p: FloatArray, s: float, tol: float) -> float:
        for _ in range(100):
            f, df, dist = self._residual_and_slope(p, s)
            if abs(f) <= tol * max(1.0, dist):
                return s
            if df >= 0.0:
                raise ProjectionError(
                    f"orthogonal projection near s = {s:.9g} m is singular or not a nearest point"
                    f" (<dT/ds, p - r> - 1 = {df:.3g} >= 0); give a better s_guess or use the"
                    " global projection"
                )
            s_new = min(max(s - f / df, self.s_min), self.s_max)
            if s_new == s:
                break
            s = s_new
        f, _, dist = self._residual_and_slope(p, s)
        if abs(f) <= tol * max(1.0, dist):
            return s
        raise ProjectionError(
            f"no orthogonal projection of p = {p} near s = {s:.9g} m (residual {f:.3g} m): the"
            " nearest point may be an end of the curve"
        )

    def _global_projection(self, p: FloatArray, lo: float, hi: float, tol: float) -> float:
        n = max(2001, int(math.ceil((hi - lo) / 0.01)) + 1)
        grid = np.linspace(lo, hi, min(n, 200_001))
        f = self.orthogonality(p, grid)
        # Minima of |p - r|^2 are where f = -0.5 d|p - r|^2/ds changes sign from + to -.
        idx = np.nonzero((f[:-1] >= 0.0) & (f[1:] <= 0.0) & ((f[:-1] != 0.0) | (f[1:] != 0.0)))[0]
        candidates = []
        for i in idx:
            a, b = grid[i], grid[i + 1]
            if f[i] == 0.0 or f[i + 1] == 0.0:
                candidates.append(a if f[i] == 0.0 else b)
                continue
            from scipy.optimize import brentq  # on first use: scipy.optimize costs 0.35 s to load

            s = brentq(lambda x: float(self.orthogonality(p, x)), a, b, xtol=1e-15)
            candidates.append(self._newton_polish(p, s, a, b))
        if not candidates:
            raise ProjectionError(
                f"p = {p} has no orthogonal projection on {self!r} within [{lo:.6g}, {hi:.6g}] m:"
                " the nearest point is an end of the search window"
            )
        dists = [float(np.linalg.norm(p - self(s))) for s in candidates]
        best = candidates[int(np.argmin(dists))]
        f_best, _, dist = self._residual_and_slope(p, best)
        if abs(f_best) > tol * max(1.0, dist):
            raise ProjectionError(
                f"projection of p = {p} did not converge (residual {f_best:.3g} m at s = {best:.9g})"
            )
        return best

    def _newton_polish(self, p: FloatArray, s: float, a: float, b: float) -> float:
        for _ in range(3):
            f, df, _ = self._residual_and_slope(p, s)
            if df >= 0.0 or f == 0.0:
                break
            s_new = s - f / df
            if not (a <= s_new <= b):
                break
            s = s_new
        return s
