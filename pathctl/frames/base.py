"""The frame interface: :class:`FrameSample` (S = [T M1 M2] and invariants at s) and the
:class:`Frame` base that Serret–Frenet and Bishop implement (``_evaluate``, and ``at`` for one float s).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from pathctl.exceptions import (
    InvalidParameterError,
    SmoothnessError,
)
from pathctl.frames.chebyshev import FrameTable
from pathctl.paths.base import Curve, FloatArray


class FrameSample(NamedTuple):
    """A frame evaluated at s: scalar s gives r (3,), S (3, 3) and float invariants; arrays add a
    leading axis.

    ``S[..., :, 0]`` is T, ``S[..., :, 1]`` M1 (N or N1), ``S[..., :, 2]`` M2 (B or N2).
    ``c1``, ``c2`` (1/m) are the components of dT/ds along M1, M2; ``w`` (1/m) the rotation rate
    about T; ``dc1``, ``dc2``, ``dw`` (1/m²) their derivatives with respect to s (for the exact time
    derivative of the kinematic controller). Serret–Frenet: (κ, 0, τ, κ', 0, τ'); Bishop:
    (k1, k2, 0, k1', k2', 0).
    """

    s: FloatArray | float
    r: FloatArray
    S: FloatArray
    c1: FloatArray | float
    c2: FloatArray | float
    w: FloatArray | float
    dc1: FloatArray | float
    dc2: FloatArray | float
    dw: FloatArray | float

    @classmethod
    def from_values(cls, s: float, v: list[float]) -> FrameSample:
        """The sample at one s from its 18 numbers (r, S row by row, c1, c2, w, dc1, dc2, dw)."""
        S = np.array(v[3:12]).reshape(3, 3)
        return cls(s, np.array(v[:3]), S, v[12], v[13], v[14], v[15], v[16], v[17])

    def values(self) -> list[float]:
        """The 18 numbers of a sample at one s, the inverse of :meth:`from_values`."""
        return [
            *np.asarray(self.r, dtype=float).tolist(),
            *np.asarray(self.S, dtype=float).reshape(9).tolist(),
            *(float(x) for x in (self.c1, self.c2, self.w, self.dc1, self.dc2, self.dw)),
        ]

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

    #: Cell length (m) of the table behind :meth:`at`; ``None`` evaluates exactly at every call.
    table_cell: float | None = 0.25
    #: Where the table's c1 falls to this or below, :meth:`at` evaluates exactly (a frame that is
    #: undefined somewhere raises there, as :meth:`at_exact` does); -inf: never.
    table_c1_floor: float = -math.inf
    _table = None

    @property
    def table_breaks(self) -> FloatArray:
        """Arc lengths (m) where the frame's own construction has seams that its table must not
        straddle (a Bishop frame's quadrature nodes); none by default."""
        return np.empty(0)

    @property
    def domain(self) -> tuple[float, float]:
        """The s-range (m) where the frame is defined: the curve's domain (a Bishop frame: its
        span)."""
        return self.curve.s_min, self.curve.s_max

    def at(self, s: float) -> FrameSample:
        """The frame at one float s, for the simulation's inner loop: the values of
        :meth:`evaluate` to within 2e-14 of each component's size (at least 1; up to 1e-12 where
        the exact route's own rounding noise is larger), read from Chebyshev tables built on first
        use (:class:`~pathctl.frames.chebyshev.FrameTable`), so that a step costs the same on any
        path."""
        if self.table_cell is None:
            return self.at_exact(s)
        return FrameSample.from_values(float(s), self.values_at(s))

    def values_at(self, s: float) -> list[float]:
        """:meth:`at` as 18 Python floats: r (m), S row by row, c1, c2, w (1/m), dc1, dc2, dw
        (1/m²): what the controller's float arithmetic reads."""
        if self.table_cell is None:
            return self.at_exact(s).values()
        s = self._inside(s)
        if self._table is None:
            self._table = FrameTable(self, self.table_cell)
        return self._table.values(s)

    def at_exact(self, s: float) -> FrameSample:
        """The frame at one float s computed from the curve's derivatives (no table)."""
        return self._at(self._inside(s))

    def _inside(self, s: float) -> float:
        """s as a float, or the detailed error if it is outside the domain (or NaN)."""
        lo, hi = self.domain
        if not (lo <= s <= hi):  # also True for NaN
            self.check_s(s)
        return float(s)

    def _at(self, s: float) -> FrameSample:
        """The exact frame at one float s already inside the domain (subclasses override this
        with a float-only version)."""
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


def dot3(a: list[float], b: list[float]) -> float:
    """<a, b> of two 3-vectors given as lists of floats (cheaper than numpy on three numbers)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a: list[float], b: list[float]) -> list[float]:
    """a × b of two 3-vectors given as lists of floats."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
