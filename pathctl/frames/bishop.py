"""The rotation-minimising Bishop frame [T N1 N2] (eqs. 4-7) and its three initialisations.

See :mod:`pathctl.frames` for how the transport is computed (a closed-form reference frame rotated
about T by a quadrature of its twist rate).
"""

from __future__ import annotations

import bisect
import math
import warnings

import numpy as np
from numpy.polynomial import chebyshev
from numpy.typing import ArrayLike

from pathctl.exceptions import (
    DomainError,
    InvalidParameterError,
    SmoothnessError,
    UnknownNameError,
    ZeroCurvatureError,
)
from pathctl.frames.base import Frame, FrameSample, cross3, dot3
from pathctl.frames.chebyshev import cut
from pathctl.frames.serret_frenet import SerretFrenet, serret_frenet_axes
from pathctl.paths.base import Curve, FloatArray, as_vector3

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_AXES = np.eye(3)
_CHEB_POINTS = 16
_CHEB_U = np.cos(np.pi * (np.arange(_CHEB_POINTS) + 0.5) / _CHEB_POINTS)
#: What φ's series must resolve per interval (rad, relative to the twist over it where larger).
_PHI_TOL = 1e-14
#: The twist rate w_F is sampled at this many Chebyshev points per interval and integrated as its
#: interpolant (Clenshaw–Curtis): ∫_a^x w_F at the 16 points of φ's series and over the interval.
_W_POINTS = 24
_W_U = np.cos(np.pi * (np.arange(_W_POINTS) + 0.5) / _W_POINTS)
_W_FIT = np.linalg.inv(chebyshev.chebvander(_W_U, _W_POINTS - 1))  # values -> coefficients
# the running integral from u = -1 of the interpolant, as matrices on the sampled values
_W_INT = chebyshev.chebint(_W_FIT, lbnd=-1.0)
_W_REL = chebyshev.chebvander(_CHEB_U, _W_POINTS) @ _W_INT  # (16, 24): at φ's points
_W_ALL = chebyshev.chebvander(np.array([1.0]), _W_POINTS)[0] @ _W_INT  # (24,): over [-1, 1]
#: How many times the node table may be refined.
_MAX_REFINE = 8


class FrameWarning(UserWarning):
    """Said when an initial normal is not a unit vector normal to T(s0) and is made one."""


def _clenshaw(u: float, c: list[float]) -> float:
    """Σ c_k T_k(u) by Clenshaw's recurrence."""
    b1 = b2 = 0.0
    for ck in reversed(c[1:]):
        b1, b2 = 2.0 * u * b1 - b2 + ck, b1
    return u * b1 - b2 + c[0]


def _axis_reference(
    t: FloatArray, dt: FloatArray, axis: np.ndarray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Frame [T F1 F2] from the coordinate axis a = e_axis projected on the normal plane.

    Returns F1, F2 and the twist rate w_F = <dF1/ds, F2> (1/m).
    """
    a = _AXES[axis]
    at = np.einsum("ij,ij->i", a, t)
    m = a - at[:, None] * t
    norm = np.linalg.norm(m, axis=-1)
    f1 = m / norm[:, None]
    f2 = np.cross(t, f1)
    w = -at * np.einsum("ij,ij->i", dt, f2) / norm
    return f1, f2, w


def _start(curve: Curve, s0: float | None, span: tuple[float, float] | None) -> float:
    """The initial arc length: s0, else the start of span, else the start of the domain."""
    if s0 is not None:
        return float(s0)
    return float(span[0] if span is not None else curve.s_min)


def _normal_binormal(curve: Curve, s: float, kappa_tol: float = 1e-9) -> tuple[FloatArray, ...]:
    """Serret–Frenet N(s), B(s) from r' and r'' alone (eq. 1), or ZeroCurvatureError."""
    _, t, dt = curve.jet(s, 2)
    kappa = float(np.linalg.norm(dt))
    if not kappa > kappa_tol:
        raise ZeroCurvatureError(s, kappa, kappa_tol)
    n = dt / kappa
    return n, np.cross(t, n)


#: The most nodes a Bishop table may hold: 100 km of path at the default 0.25-m spacing.
MAX_NODES = 400_000


def default_normal(curve: Curve, s: float) -> FloatArray:
    """A unit vector orthogonal to T(s): the world axis least aligned with T, made orthogonal to
    it (the N1(s0) a Bishop frame takes when none is given; defined where κ = 0 too)."""
    t = curve(s, 1)
    a = _AXES[int(np.argmin(np.abs(t)))]
    m = a - (a @ t) * t
    return m / np.linalg.norm(m)


#: How far from unit length and from orthogonal to T(s0) a given ``n1_0`` may be (it is then
#: projected and normalised): four written digits are enough.
NORMAL_TOL = 1e-3


class Bishop(Frame):
    """The rotation-minimising Bishop frame [T N1 N2] with invariants k1, k2 (eqs. 4-5).

    Parallel transport of ``n1_0`` (unit, orthogonal to T(s0)) from ``s0`` over ``span`` =
    (s_lo, s_hi), which defaults to the curve's domain and is required for an unbounded curve.
    The paper's three initialisations are the class methods :meth:`from_serret_frenet` (a),
    :meth:`initialised_as_serret_frenet` (b), and this constructor or :meth:`with_angle` (c).

    ``reference`` selects how the transport is computed (see the module docstring): "transport"
    (any C2 curve) or "serret-frenet" (eqs. 6-7, κ ≠ 0 needed). ``node_spacing`` (m) is the
    spacing of the quadrature table.
    """

    axis_names = ("T", "N1", "N2")
    invariant_names = ("k1", "k2")
    min_smoothness = 2
    name = "Bishop"
    REFERENCES = ("transport", "serret-frenet")

    def accepts(self, curve: Curve) -> bool:
        """C2, or made of C2 pieces (a line-arc path): parallel transport needs dT/ds only
        piecewise, and the table's intervals end at the breakpoints; k1, k2 jump there. At a
        corner (C0, for an exact stop) N1 is carried into the plane normal to the new T."""
        return curve.smoothness >= 2 or (curve.smoothness >= 0 and curve.piece_smoothness >= 2)

    def __init__(
        self,
        curve: Curve,
        n1_0: ArrayLike | None = None,
        *,
        s0: float | None = None,
        span: tuple[float, float] | None = None,
        reference: str = "transport",
        node_spacing: float = 0.25,
        kappa_tol: float = 1e-9,
    ) -> None:
        if reference not in self.REFERENCES:
            raise UnknownNameError("Bishop reference", reference, self.REFERENCES)
        if reference == "serret-frenet" and curve.smoothness < 3:
            raise SmoothnessError(
                f"a Bishop frame derived from Serret–Frenet (eqs. 6-7) needs a C3 curve; {curve!r}"
                f" is C{curve.smoothness:g}. Use reference='transport'."
            )
        super().__init__(curve)
        self.reference = reference
        self.kappa_tol = float(kappa_tol)
        lo, hi = span if span is not None else (curve.s_min, curve.s_max)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InvalidParameterError(
                f"{curve!r} is unbounded: give the Bishop frame a finite span=(s_lo, s_hi) in metres"
            )
        if not hi > lo:
            raise InvalidParameterError(f"Bishop span needs s_lo < s_hi, got ({lo}, {hi})")
        curve.check_s([lo, hi])
        s0 = lo if s0 is None else float(s0)
        if not lo <= s0 <= hi:
            raise DomainError(f"s0 = {s0} m lies outside the Bishop span [{lo}, {hi}] m")
        if not (math.isfinite(node_spacing) and node_spacing > 0):
            raise InvalidParameterError(f"node_spacing must be > 0 m, got {node_spacing!r}")
        self.span = (float(lo), float(hi))
        self.s0 = s0
        if n1_0 is None:
            n1_0 = self._default_normal(s0)
        self.n1_0 = self._check_initial_normal(n1_0, s0)
        n = max(2, int(math.ceil((hi - lo) / node_spacing)) + 1)
        if n > MAX_NODES:
            raise InvalidParameterError(
                f"the Bishop frame's table would need {n:.3g} nodes to span {hi - lo:.4g} m of the"
                f" path (one per {node_spacing:g} m, at most {MAX_NODES:.0e}): is the pace (ṡ_d x"
                " duration) meant to cover that much? Shorten the run or slow the pace"
            )
        # the curve's breakpoints and s0 are nodes, the stretches between them cut evenly
        self._nodes = np.unique(
            np.concatenate([cut(lo, hi, curve.breakpoints, node_spacing), [s0]])
        )
        self._build_table()

    # -- the paper's three initialisations ---------------------------------------------------

    @classmethod
    def from_serret_frenet(
        cls, curve: Curve, theta0: float = 0.0, *, s0: float | None = None, **kwargs
    ) -> Bishop:
        """(a) Bishop from Serret–Frenet: N1 = cos θ N - sin θ B, θ = θ0 + ∫_{s0}^s τ (eqs. 6-7)."""
        n, b = _normal_binormal(curve, _start(curve, s0, kwargs.get("span")))
        n1 = math.cos(theta0) * n - math.sin(theta0) * b
        return cls(curve, n1, s0=s0, reference="serret-frenet", **kwargs)

    @classmethod
    def initialised_as_serret_frenet(
        cls, curve: Curve, *, s0: float | None = None, **kwargs
    ) -> Bishop:
        """(b) N1(s0) = N(s0), then parallel transport along the curve (eq. 4)."""
        return cls.with_angle(curve, 0.0, s0=s0, **kwargs)

    @classmethod
    def with_angle(cls, curve: Curve, angle: float, *, s0: float | None = None, **kwargs) -> Bishop:
        """(c) N1(s0) = cos(angle) N(s0) + sin(angle) B(s0) (rad), then parallel transport.

        Needs κ(s0) ≠ 0; elsewhere give N1(s0) as a vector to the constructor.
        """
        n, b = _normal_binormal(curve, _start(curve, s0, kwargs.get("span")))
        return cls(curve, math.cos(angle) * n + math.sin(angle) * b, s0=s0, **kwargs)

    # -- construction --------------------------------------------------------------------------

    def _default_normal(self, s0: float) -> FloatArray:
        return default_normal(self.curve, s0)

    def _check_initial_normal(self, n1_0: ArrayLike, s0: float) -> FloatArray:
        """N1(s0) from ``n1_0``: its part normal to T(s0), made unit. A vector written to a few
        digits is made exact silently; one further off (the work's "up" on a path that starts
        down a slope) is projected with a :class:`FrameWarning` saying what N1(s0) is; one along
        T is refused."""
        n1 = as_vector3(n1_0, "n1_0")
        t = self.curve(s0, 1)
        size = float(np.linalg.norm(n1))
        normal = n1 - (n1 @ t) * t
        if size == 0.0 or np.linalg.norm(normal) < 1e-6 * size:
            raise InvalidParameterError(
                f"n1_0 = {n1.round(12).tolist()} lies along T(s0) = {t.round(12).tolist()}: give"
                " a direction across the path (its normal plane)"
            )
        out = normal / np.linalg.norm(normal)
        if abs(size - 1.0) > NORMAL_TOL or abs(n1 @ t) > NORMAL_TOL * size:
            turn = math.degrees(math.acos(min(1.0, float(out @ n1) / size)))
            warnings.warn(
                f"n1_0 = {n1.round(6).tolist()} is not a unit vector normal to T(s0) ="
                f" {t.round(6).tolist()}: N1(s0) is its part normal to T, made unit,"
                f" {out.round(6).tolist()} ({turn:.3g}° from it)",
                FrameWarning,
                stacklevel=4,
            )
        return out

    def _reference_frame(
        self, s: FloatArray, jet: FloatArray, axis: np.ndarray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference normals F1, F2 and twist rate w_F at s (jet of order 3 or 2)."""
        if self.reference == "serret-frenet":
            S, _, tau, _ = serret_frenet_axes(jet, s, self.kappa_tol)
            return S[..., 1], S[..., 2], tau
        return _axis_reference(jet[1], jet[2], axis)

    @property
    def _order(self) -> int:
        return 3 if self.reference == "serret-frenet" else 2

    def _twist_integral(self, a: FloatArray, b: FloatArray, axis: np.ndarray) -> FloatArray:
        """∫_a^b w_F ds elementwise (12-point Gauss–Legendre; a, b in one table interval)."""
        half = 0.5 * (b - a)
        x = (0.5 * (a + b))[:, None] + half[:, None] * _GL_X[None, :]
        flat = x.reshape(-1)
        jet = self.curve.jet(flat, self._order)
        _, _, w = self._reference_frame(flat, jet, np.repeat(axis, _GL_X.size))
        return half * (w.reshape(x.shape) @ _GL_W)

    def _normals_at(self, s: FloatArray, axis: np.ndarray) -> tuple[FloatArray, FloatArray]:
        """The reference normals F1, F2 at each s (reference axis ``axis``), in one evaluation."""
        f1, f2, _ = self._reference_frame(s, self.curve.jet(s, self._order), axis)
        return f1, f2

    def _axes(self, a: FloatArray, b: FloatArray) -> np.ndarray:
        """Per interval [a, b], the coordinate axis least aligned with T over it (T at a, the
        middle and b)."""
        k = len(a)
        t = self.curve.jet(np.concatenate([a, 0.5 * (a + b), b]), 1)[1].reshape(3, k, 3)
        return np.argmin(np.abs(t).max(axis=0), axis=-1)

    def _intervals(self, a: FloatArray, b: FloatArray):
        """(axis, ∫_a^b w_F, ∫_a^x w_F at the Chebyshev points x of [a, b], the size of w_F's
        last two Chebyshev coefficients x the half-width) per interval: w_F sampled at
        :data:`_W_POINTS` Chebyshev points and its interpolant integrated exactly (24 curve
        evaluations per interval where a 12-point Gauss–Legendre rule per point took 204; the
        series' convergence is checked by :meth:`_build_table`, and :meth:`phi_by_quadrature`
        keeps the Gauss–Legendre route as the reference)."""
        axis = self._axes(a, b)
        half = 0.5 * (b - a)
        pts = (0.5 * (a + b))[:, None] + half[:, None] * _W_U[None, :]
        flat = pts.reshape(-1)
        jet = self.curve.jet(flat, self._order)
        w = self._reference_frame(flat, jet, np.repeat(axis, _W_POINTS))[2].reshape(pts.shape)
        rel = half[:, None] * (w @ _W_REL.T)
        tail = np.abs(w @ _W_FIT[-2:].T).max(axis=1) * half
        return axis, half * (w @ _W_ALL), rel, tail

    def _build_table(self) -> None:
        """φ at the nodes and as a Chebyshev series on each interval between them.

        An interval whose series does not converge (its last two coefficients above 1e-14 rad: a
        tight arc, a spline's sharp turn) is halved, up to :data:`_MAX_REFINE` times within
        :data:`MAX_NODES`; only the new halves are integrated again.
        """
        x = self._nodes
        axis, integrals, rel, w_tail = self._intervals(x[:-1], x[1:])
        for _ in range(_MAX_REFINE):
            tail = np.abs(chebyshev.chebfit(_CHEB_U, rel.T, _CHEB_POINTS - 1)[-2:]).max(axis=0)
            bad = np.maximum(tail, w_tail) > _PHI_TOL * np.maximum(1.0, np.abs(rel).max(axis=1))
            if not bad.any() or len(x) + int(bad.sum()) > MAX_NODES:
                break
            a, b = x[:-1][bad], x[1:][bad]
            m = 0.5 * (a + b)
            halves = self._intervals(np.concatenate([a, m]), np.concatenate([m, b]))
            split = np.nonzero(bad)[0]  # interval i becomes its halves at i + 0.25 and i + 0.5
            order = np.argsort(np.concatenate([np.nonzero(~bad)[0], split + 0.25, split + 0.5]))
            axis, integrals, rel, w_tail = (
                np.concatenate([old[~bad], new])[order]
                for old, new in zip((axis, integrals, rel, w_tail), halves, strict=True)
            )
            x = np.sort(np.concatenate([x, m]))
        self._nodes, self._axis = x, axis
        k = len(x) - 1
        phi = np.empty(k)
        # the reference normals at each interval's ends (its own axis), all in two evaluations
        left1, left2 = self._normals_at(x[:-1], axis)
        right1, right2 = self._normals_at(x[1:], axis)

        def angle(n1: FloatArray, i: int, f1: FloatArray, f2: FloatArray) -> float:
            return math.atan2(float(n1 @ f2[i]), float(n1 @ f1[i]))

        j = int(np.searchsorted(x, self.s0))  # x[j] == s0
        if j < k:
            phi[j] = angle(self.n1_0, j, left1, left2)
        for i in range(j, k - 1):  # forwards: carry N1 across node x[i+1]
            a = phi[i] - integrals[i]
            n1 = math.cos(a) * right1[i] + math.sin(a) * right2[i]
            phi[i + 1] = angle(n1, i + 1, left1, left2)
        n1 = self.n1_0
        for i in range(j - 1, -1, -1):  # backwards: phi(left) = phi(right) + integral
            phi[i] = angle(n1, i, right1, right2) + integrals[i]
            n1 = math.cos(phi[i]) * left1[i] + math.sin(phi[i]) * left2[i]
        self._phi = phi
        # φ on each interval as a Chebyshev series, interpolated at Chebyshev points where φ comes
        # from the quadrature: evaluation then costs one series instead of a quadrature.
        values = phi[:, None] - rel
        self._cheb = chebyshev.chebfit(_CHEB_U, values.T, _CHEB_POINTS - 1)  # (points, intervals)
        self._cheb_lists = self._cheb.T.tolist()
        self._node_list = x.tolist()

    def phi_by_quadrature(self, s: ArrayLike) -> FloatArray:
        """φ(s) straight from the quadrature (the reference for the Chebyshev series)."""
        s = np.atleast_1d(self.check_s(s)).astype(float)
        x = self._nodes
        i = np.clip(np.searchsorted(x, s, side="right") - 1, 0, len(x) - 2)
        return self._phi[i] - self._twist_integral(x[i], s, self._axis[i])

    def _phi_at(self, s: FloatArray, i: np.ndarray) -> FloatArray:
        x = self._nodes
        u = (2.0 * s - x[i] - x[i + 1]) / (x[i + 1] - x[i])
        return chebyshev.chebval(u, self._cheb[:, i], tensor=False)

    # -- evaluation ------------------------------------------------------------------------------

    def check_s(self, s: ArrayLike) -> FloatArray:
        """``s`` as floats inside the frame's domain, or a :class:`DomainError` naming the span."""
        arr = self.curve.check_s(s)
        lo, hi = self.span
        if arr.size and (arr.min() < lo or arr.max() > hi):
            bad = arr.min() if arr.min() < lo else arr.max()
            raise DomainError(
                f"s = {bad:.9g} m lies outside the span [{lo:.9g}, {hi:.9g}] m over which this"
                " Bishop frame was built; build it with a wider span"
            )
        return arr

    @property
    def domain(self) -> tuple[float, float]:
        """The arc-length span (m) the frame was integrated over."""
        return self.span

    @property
    def table_breaks(self) -> FloatArray:
        """The quadrature nodes: φ is one Chebyshev series per interval between them."""
        return self._nodes

    def _at(self, s: float) -> FrameSample:
        x = self._node_list
        i = min(max(bisect.bisect_right(x, s) - 1, 0), len(x) - 2)
        phi = _clenshaw((2.0 * s - x[i] - x[i + 1]) / (x[i + 1] - x[i]), self._cheb_lists[i])
        (r, t, dt, ddt) = self.curve.jet_at(s, 3).tolist()
        if self.reference == "serret-frenet":
            kappa = math.sqrt(dot3(dt, dt))
            if not kappa > self.kappa_tol:
                raise ZeroCurvatureError(s, kappa, self.kappa_tol)
            f1 = [v / kappa for v in dt]
        else:
            a = int(self._axis[i])
            at = t[a]
            m = [-at * t[0], -at * t[1], -at * t[2]]
            m[a] += 1.0
            norm = math.sqrt(dot3(m, m))
            f1 = [v / norm for v in m]
        f2 = cross3(t, f1)
        cp, sp = math.cos(phi), math.sin(phi)
        n1 = [cp * f1[k] + sp * f2[k] for k in range(3)]
        n2 = [cp * f2[k] - sp * f1[k] for k in range(3)]
        S = np.array([[t[0], n1[0], n2[0]], [t[1], n1[1], n2[1]], [t[2], n1[2], n2[2]]])
        return FrameSample(
            s, np.array(r), S, dot3(dt, n1), dot3(dt, n2), 0.0, dot3(ddt, n1), dot3(ddt, n2), 0.0
        )

    def _evaluate(self, s: FloatArray) -> tuple[FloatArray, ...]:
        x = self._nodes
        i = np.clip(np.searchsorted(x, s, side="right") - 1, 0, len(x) - 2)
        axis = self._axis[i]
        phi = self._phi_at(s, i)
        jet = self.curve.jet(s, 3)
        f1, f2, _ = self._reference_frame(s, jet, axis)
        cp, sp = np.cos(phi)[:, None], np.sin(phi)[:, None]
        n1 = cp * f1 + sp * f2
        n2 = cp * f2 - sp * f1
        t, dt = jet[1], jet[2]
        k1 = np.einsum("ij,ij->i", dt, n1)
        k2 = np.einsum("ij,ij->i", dt, n2)
        # k1' = <r''', N1> + <r'', N1'> = <r''', N1>, since N1' = -k1 T is normal to r''.
        dk1 = np.einsum("ij,ij->i", jet[3], n1)
        dk2 = np.einsum("ij,ij->i", jet[3], n2)
        S = np.stack([t, n1, n2], axis=-1)
        zero = np.zeros_like(k1)
        return jet[0], S, k1, k2, zero, dk1, dk2, zero

    def theta(self, s: ArrayLike) -> FloatArray:
        """Angle θ(s) of eqs. (6)-(7) from the Bishop normals to the Serret–Frenet ones (rad).

        N = cos θ N1 + sin θ N2; defined where κ ≠ 0. Returned wrapped to (-π, π].
        """
        bishop = self.evaluate(s)
        sf = SerretFrenet(self.curve, kappa_tol=self.kappa_tol).evaluate(s)
        n = sf.M1
        return np.arctan2(
            np.einsum("...i,...i->...", n, bishop.M2), np.einsum("...i,...i->...", n, bishop.M1)
        )
