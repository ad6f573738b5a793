"""Local frames along a curve: Serret–Frenet (eqs. 1-3) and Bishop (eqs. 4-7).

A frame gives, at any s, the rotation matrix ``S(s) = [T M1 M2]`` (eqs. 12-13) and the invariants
that drive its evolution ``dS/ds = S W`` with the skew matrix

    W = [[0, -c1, -c2], [c1, 0, -w], [c2, w, 0]],

where ``dT/ds = c1 M1 + c2 M2`` and w is the frame's rotation rate about T. Serret–Frenet has
(c1, c2, w) = (κ, 0, τ), eq. (2); Bishop has (k1, k2, 0), eq. (4).

The Bishop frame is computed as a *reference frame* F = [T F1 F2] known in closed form, rotated about
T by an angle φ(s) with φ' = -w_F (w_F the twist rate of F), so that the result has no twist. φ is
integrated by Gauss–Legendre quadrature on a table of nodes; between nodes the same quadrature runs
from the nearest node, so any s costs one small quadrature, forwards or backwards alike. Two reference
frames are used:

- ``"serret-frenet"``: F is the Serret–Frenet frame and w_F = τ, which is eqs. (6)-(7) with
  θ = -φ = θ0 + ∫τ ds (needs κ ≠ 0 and a C3 curve);
- ``"transport"``: F1 is a fixed coordinate axis a projected on the normal plane, chosen per
  interval as the axis least aligned with T, with w_F = -(a·T)(dT/ds·F2)/|a - (a·T)T|. It needs only
  T and dT/ds, so it works on C2 curves, lines and inflection points.
"""

from __future__ import annotations

import bisect
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev
from numpy.typing import ArrayLike

from pathctl.curves import Curve, FloatArray, as_vector3
from pathctl.errors import (
    DomainError,
    InvalidParameterError,
    SmoothnessError,
    UnknownNameError,
    ZeroCurvatureError,
)

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_AXES = np.eye(3)
_CHEB_POINTS = 16


@dataclass(frozen=True)
class FrameSample:
    """A frame evaluated at s: scalar s gives r (3,), S (3, 3) and float invariants; arrays add a
    leading axis.

    ``S[..., :, 0]`` is T, ``S[..., :, 1]`` M1 (N or N1), ``S[..., :, 2]`` M2 (B or N2).
    ``c1``, ``c2`` (1/m) are the components of dT/ds along M1, M2; ``w`` (1/m) the rotation rate
    about T; ``dc1``, ``dc2``, ``dw`` (1/m²) their derivatives with respect to s (for the exact time
    derivative of the kinematic controller). Serret–Frenet: (κ, 0, τ, κ', 0, τ'); Bishop:
    (k1, k2, 0, k1', k2', 0).
    """

    s: FloatArray
    r: FloatArray
    S: FloatArray
    c1: FloatArray
    c2: FloatArray
    w: FloatArray
    dc1: FloatArray
    dc2: FloatArray
    dw: FloatArray

    @property
    def T(self) -> FloatArray:
        """Unit tangent (eq. 1a)."""
        return self.S[..., :, 0]

    @property
    def M1(self) -> FloatArray:
        """First normal: N (Serret–Frenet) or N1 (Bishop)."""
        return self.S[..., :, 1]

    @property
    def M2(self) -> FloatArray:
        """Second normal: B (Serret–Frenet) or N2 (Bishop)."""
        return self.S[..., :, 2]

    @property
    def dT(self) -> FloatArray:
        """dT/ds = c1 M1 + c2 M2 (1/m)."""
        c1, c2 = np.asarray(self.c1)[..., None], np.asarray(self.c2)[..., None]
        return c1 * self.M1 + c2 * self.M2

    @property
    def W(self) -> FloatArray:
        """Skew matrix of eq. (2) or (4) with dS/ds = S W (1/m)."""
        c1, c2, w = np.asarray(self.c1), np.asarray(self.c2), np.asarray(self.w)
        z = np.zeros_like(c1)
        rows = [[z, -c1, -c2], [c1, z, -w], [c2, w, z]]
        return np.moveaxis(np.array(rows, dtype=float), (0, 1), (-2, -1))


class Frame(ABC):
    """A local frame along ``curve``. Call it (or :meth:`evaluate`) at s to get a FrameSample."""

    #: Names of the columns of S, and of the invariants (c1, c2).
    axis_names: tuple[str, str, str]
    invariant_names: tuple[str, str]
    #: Smallest smoothness class of the curve that the frame accepts (Table 1).
    min_smoothness: int
    name: str

    def __init__(self, curve: Curve) -> None:
        if not isinstance(curve, Curve):
            raise InvalidParameterError(
                f"a frame needs a pathctl Curve, got {type(curve).__name__}"
            )
        if not self.accepts(curve):
            raise SmoothnessError(
                f"the {self.name} frame needs a curve of class C{self.min_smoothness} or better"
                f" (Table 1); {curve!r} is only C{curve.smoothness:g}."
                + (
                    " Use the Bishop frame (C2), or a quintic spline."
                    if self.min_smoothness > 2
                    else ""
                )
            )
        self.curve = curve

    def accepts(self, curve: Curve) -> bool:
        """Whether the curve is smooth enough for this frame (Table 1)."""
        return curve.smoothness >= self.min_smoothness

    def evaluate(self, s: ArrayLike) -> FrameSample:
        """The frame at s (scalar or 1-D array, metres)."""
        arr = self.check_s(s)
        flat = arr.reshape(-1)
        values = self._evaluate(flat)
        if arr.ndim == 0:
            return FrameSample(arr[()], *(v[0] for v in values))
        return FrameSample(arr, *values)

    __call__ = evaluate

    def at(self, s: float) -> FrameSample:
        """The frame at one float s: the same values as :meth:`evaluate`, computed on Python floats
        for the simulation's inner loop."""
        return self.evaluate(s)

    def check_s(self, s: ArrayLike) -> FloatArray:
        """s as an array, checked to be finite and inside the frame's domain."""
        return self.curve.check_s(s)

    def rotation(self, s: ArrayLike) -> FloatArray:
        """S(s) of eq. (12) or (13): shape (3, 3), or (m, 3, 3) for an array of s."""
        return self.evaluate(s).S

    @abstractmethod
    def _evaluate(self, s: FloatArray) -> tuple[FloatArray, ...]:
        """(r, S, c1, c2, w) at the checked 1-D array s."""


def _dot(a: list[float], b: list[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: list[float], b: list[float]) -> list[float]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _clenshaw(u: float, c: list[float]) -> float:
    """Σ c_k T_k(u) by Clenshaw's recurrence."""
    b1 = b2 = 0.0
    for ck in reversed(c[1:]):
        b1, b2 = 2.0 * u * b1 - b2 + ck, b1
    return u * b1 - b2 + c[0]


def _serret_frenet(
    jet: FloatArray, s: FloatArray, kappa_tol: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """T, N, B, κ, τ of eqs. (1)-(3) from the jet (r, r', r'', r''') of an arc-length curve."""
    t, dt, ddt = jet[1], jet[2], jet[3]
    kappa = np.linalg.norm(dt, axis=-1)
    i = int(np.argmin(kappa)) if kappa.size else 0
    if kappa.size and not kappa[i] > kappa_tol:
        raise ZeroCurvatureError(s[i], kappa[i], kappa_tol)
    n = dt / kappa[:, None]
    b = np.cross(t, n)
    tau = np.einsum("ij,ij->i", np.cross(t, dt), ddt) / kappa**2
    S = np.stack([t, n, b], axis=-1)
    return S, kappa, tau, np.zeros_like(kappa)


class SerretFrenet(Frame):
    """The Serret–Frenet frame [T N B] with curvature κ and torsion τ (eqs. 1-3).

    Undefined where κ = 0: evaluating there (κ <= ``kappa_tol``) raises ZeroCurvatureError naming s
    and κ. Needs a curve of class C3 (τ uses r''').
    """

    axis_names = ("T", "N", "B")
    invariant_names = ("kappa", "tau")
    min_smoothness = 3
    name = "Serret–Frenet"

    def __init__(self, curve: Curve, *, kappa_tol: float = 1e-9) -> None:
        super().__init__(curve)
        self.kappa_tol = float(kappa_tol)

    def at(self, s: float) -> FrameSample:
        (r, t, dt, ddt, dddt) = self.curve.jet_at(s, 4).tolist()
        kappa = math.sqrt(dt[0] ** 2 + dt[1] ** 2 + dt[2] ** 2)
        if not kappa > self.kappa_tol:
            raise ZeroCurvatureError(s, kappa, self.kappa_tol)
        n = [x / kappa for x in dt]
        b = _cross(t, n)
        txdt = _cross(t, dt)
        tau = _dot(txdt, ddt) / kappa**2
        dkappa = _dot(ddt, n)
        dtau = _dot(txdt, dddt) / kappa**2 - 2.0 * tau * dkappa / kappa
        S = np.array([[t[0], n[0], b[0]], [t[1], n[1], b[1]], [t[2], n[2], b[2]]])
        return FrameSample(s, np.array(r), S, kappa, 0.0, tau, dkappa, 0.0, dtau)

    def _evaluate(self, s: FloatArray) -> tuple[FloatArray, ...]:
        jet = self.curve.jet(s, 4)
        S, kappa, tau, zero = _serret_frenet(jet, s, self.kappa_tol)
        # Differentiating eq. (3): κ' = <r''', N> and τ' = <T x r'', r''''>/κ² - 2 τ κ'/κ.
        dkappa = np.einsum("ij,ij->i", jet[3], S[..., 1])
        cross = np.cross(jet[1], jet[2])
        dtau = np.einsum("ij,ij->i", cross, jet[4]) / kappa**2 - 2.0 * tau * dkappa / kappa
        return jet[0], S, kappa, zero, tau, dkappa, zero, dtau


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
        """C2, or C1 made of C2 pieces (a line-arc path): parallel transport needs dT/ds only
        piecewise, and the table's intervals end at the breakpoints. k1, k2 jump there."""
        return curve.smoothness >= 2 or (curve.smoothness >= 1 and curve.piece_smoothness >= 2)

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
        inner = curve.breakpoints
        inner = inner[(inner > lo) & (inner < hi)]
        self._nodes = np.unique(np.concatenate([np.linspace(lo, hi, n), inner, [s0]]))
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
        t = self.curve(s0, 1)
        a = _AXES[int(np.argmin(np.abs(t)))]
        m = a - (a @ t) * t
        return m / np.linalg.norm(m)

    def _check_initial_normal(self, n1_0: ArrayLike, s0: float) -> FloatArray:
        n1 = as_vector3(n1_0, "n1_0")
        t = self.curve(s0, 1)
        if abs(np.linalg.norm(n1) - 1.0) > 1e-9:
            raise InvalidParameterError(
                f"n1_0 must be a unit vector, |n1_0| = {np.linalg.norm(n1):.12g}"
            )
        if abs(n1 @ t) > 1e-9:
            raise InvalidParameterError(
                f"n1_0 must be orthogonal to T(s0) = {t.round(12).tolist()}: <n1_0, T> = {n1 @ t:.3g}"
            )
        n1 = n1 - (n1 @ t) * t
        return n1 / np.linalg.norm(n1)

    def _reference_frame(
        self, s: FloatArray, jet: FloatArray, axis: np.ndarray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference normals F1, F2 and twist rate w_F at s (jet of order 3 or 2)."""
        if self.reference == "serret-frenet":
            S, _, tau, _ = _serret_frenet(jet, s, self.kappa_tol)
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

    def _angle_in(self, n1: FloatArray, s: float, axis: int) -> float:
        jet = self.curve.jet(np.array([s]), self._order)
        f1, f2, _ = self._reference_frame(np.array([s]), jet, np.array([axis]))
        return math.atan2(float(n1 @ f2[0]), float(n1 @ f1[0]))

    def _normal_from(self, phi: float, s: float, axis: int) -> FloatArray:
        jet = self.curve.jet(np.array([s]), self._order)
        f1, f2, _ = self._reference_frame(np.array([s]), jet, np.array([axis]))
        return math.cos(phi) * f1[0] + math.sin(phi) * f2[0]

    def _build_table(self) -> None:
        x = self._nodes
        k = len(x) - 1
        mid = 0.5 * (x[:-1] + x[1:])
        t = self.curve.jet(np.concatenate([x[:-1], mid, x[1:]]), 1)[1].reshape(3, k, 3)
        # Per interval, the coordinate axis least aligned with T over the interval.
        self._axis = np.argmin(np.abs(t).max(axis=0), axis=-1)
        integrals = self._twist_integral(x[:-1], x[1:], self._axis)
        phi = np.empty(k)
        j = int(np.searchsorted(x, self.s0))  # x[j] == s0
        if j < k:
            phi[j] = self._angle_in(self.n1_0, x[j], self._axis[j])
        for i in range(j, k - 1):  # forwards: carry N1 across node x[i+1]
            n1 = self._normal_from(phi[i] - integrals[i], x[i + 1], self._axis[i])
            phi[i + 1] = self._angle_in(n1, x[i + 1], self._axis[i + 1])
        n1 = self.n1_0
        for i in range(j - 1, -1, -1):  # backwards: phi(left) = phi(right) + integral
            phi[i] = self._angle_in(n1, x[i + 1], self._axis[i]) + integrals[i]
            n1 = self._normal_from(phi[i], x[i], self._axis[i])
        self._phi = phi
        # φ on each interval as a Chebyshev series, interpolated at Chebyshev points where φ comes
        # from the quadrature: evaluation then costs one series instead of a quadrature.
        u = np.cos(np.pi * (np.arange(_CHEB_POINTS) + 0.5) / _CHEB_POINTS)
        a, b = x[:-1, None], x[1:, None]
        pts = 0.5 * (a + b) + 0.5 * (b - a) * u[None, :]
        left = np.broadcast_to(a, pts.shape).reshape(-1)
        ints = self._twist_integral(left, pts.reshape(-1), np.repeat(self._axis, _CHEB_POINTS))
        values = phi[:, None] - ints.reshape(pts.shape)
        self._cheb = chebyshev.chebfit(u, values.T, _CHEB_POINTS - 1)  # (points, intervals)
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
        arr = self.curve.check_s(s)
        lo, hi = self.span
        if arr.size and (arr.min() < lo or arr.max() > hi):
            bad = arr.min() if arr.min() < lo else arr.max()
            raise DomainError(
                f"s = {bad:.9g} m lies outside the span [{lo:.9g}, {hi:.9g}] m over which this"
                " Bishop frame was built; build it with a wider span"
            )
        return arr

    def at(self, s: float) -> FrameSample:
        lo, hi = self.span
        if not (lo <= s <= hi):
            self.check_s(s)  # raises the detailed error
        x = self._node_list
        i = min(max(bisect.bisect_right(x, s) - 1, 0), len(x) - 2)
        phi = _clenshaw((2.0 * s - x[i] - x[i + 1]) / (x[i + 1] - x[i]), self._cheb_lists[i])
        (r, t, dt, ddt) = self.curve.jet_at(s, 3).tolist()
        if self.reference == "serret-frenet":
            kappa = math.sqrt(_dot(dt, dt))
            if not kappa > self.kappa_tol:
                raise ZeroCurvatureError(s, kappa, self.kappa_tol)
            f1 = [v / kappa for v in dt]
        else:
            a = int(self._axis[i])
            at = t[a]
            m = [-at * t[0], -at * t[1], -at * t[2]]
            m[a] += 1.0
            norm = math.sqrt(_dot(m, m))
            f1 = [v / norm for v in m]
        f2 = _cross(t, f1)
        cp, sp = math.cos(phi), math.sin(phi)
        n1 = [cp * f1[k] + sp * f2[k] for k in range(3)]
        n2 = [cp * f2[k] - sp * f1[k] for k in range(3)]
        S = np.array([[t[0], n1[0], n2[0]], [t[1], n1[1], n2[1]], [t[2], n1[2], n2[2]]])
        return FrameSample(
            s, np.array(r), S, _dot(dt, n1), _dot(dt, n2), 0.0, _dot(ddt, n1), _dot(ddt, n2), 0.0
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


#: Frame variants by name, as the paper's Section 5 numbers them (curves 1-4).
FRAME_VARIANTS = ("serret-frenet", "bishop-from-sf", "bishop-sf-init", "bishop-arbitrary")

#: How the paper names each variant (legends of Figs. 5-20).
FRAME_LABELS = {
    "serret-frenet": "Serret–Frenet",
    "bishop-from-sf": "Bishop based on Serret–Frenet",
    "bishop-sf-init": "Bishop initialised as Serret–Frenet",
    "bishop-arbitrary": "Bishop initialised arbitrarily",
}


def make_frame(
    variant: str,
    curve: Curve,
    *,
    s0: float | None = None,
    span: tuple[float, float] | None = None,
    angle: float = math.pi / 3,
    n1_0: ArrayLike | None = None,
    theta0: float = 0.0,
) -> Frame:
    """Build one of :data:`FRAME_VARIANTS` on ``curve``.

    "serret-frenet" (1); "bishop-from-sf" (2, eq. 7 with θ(s0) = theta0); "bishop-sf-init" (3,
    N1(s0) = N(s0) and transport); "bishop-arbitrary" (4, N1(s0) = ``n1_0`` if given, else N(s0)
    rotated by ``angle`` rad about T).
    """
    if variant == "serret-frenet":
        return SerretFrenet(curve)
    if variant == "bishop-from-sf":
        return Bishop.from_serret_frenet(curve, theta0, s0=s0, span=span)
    if variant == "bishop-sf-init":
        return Bishop.initialised_as_serret_frenet(curve, s0=s0, span=span)
    if variant == "bishop-arbitrary":
        if n1_0 is not None:
            return Bishop(curve, n1_0, s0=s0, span=span)
        return Bishop.with_angle(curve, angle, s0=s0, span=span)
    raise UnknownNameError("frame", variant, FRAME_VARIANTS)
