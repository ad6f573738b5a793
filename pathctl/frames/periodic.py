"""A frame on a closed path that follows s lap after lap, with no horizon: :class:`Periodic`.

A closed curve (one whose ``period`` P is set: a circle's 2πR) returns to itself after every lap,
r(s + P) = r(s), and so do T and the Serret–Frenet frame. A Bishop frame does not in general: after
one lap its normal N1 has turned about T(s0) by the holonomy angle Δφ (zero for a planar curve; for a
space curve, the area its tangent indicatrix encloses on the unit sphere). A frame built over one lap
would stop at its end; a frame built over many laps would grow without bound and wind the tool of a
pose task by Δφ per lap.

:class:`Periodic` builds the base frame over one lap [s0, s0 + P] and reads any s from that lap. It
spreads the closing twist evenly over the lap: M1, M2 turned about T by ψ(s) = −Δφ (s − s0) / P,
the least uniform twist that closes the frame on itself. The frame is then periodic, and its rate
about T is w + ψ' with ψ' = −Δφ / P (1/m). Its invariants follow from the rotation:

    c1' = cos ψ c1 + sin ψ c2,   c2' = −sin ψ c1 + cos ψ c2,   w' = w + ψ',
    dc1' = ψ' c2' + cos ψ dc1 + sin ψ dc2,   dc2' = −ψ' c1' − sin ψ dc1 + cos ψ dc2,   dw' = dw.

On a planar closed curve Δφ = 0, so the frame is the base frame itself, repeated.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from pathctl.frames.base import Frame, FrameSample
from pathctl.paths.base import Curve, FloatArray


class Periodic(Frame):
    """``base``, a frame on a closed curve built over (at least) one lap from ``s0``, read at any s
    (see the module's docstring)."""

    table_cell = None  # the base frame's own table serves every lap

    def __init__(self, base: Frame, s0: float) -> None:
        curve = base.curve
        period = getattr(curve, "period", None)
        if period is None:
            raise ValueError(f"{curve!r} is not closed: a periodic frame needs its period")
        self.base = base
        self.period = float(period)
        self.s0 = float(s0)
        self.axis_names = base.axis_names
        self.invariant_names = base.invariant_names
        self.min_smoothness = base.min_smoothness
        self.name = base.name
        super().__init__(curve)
        start = FrameSample.from_values(self.s0, base.values_at(self.s0))
        end = FrameSample.from_values(self.s0, base.values_at(self.s0 + self.period))
        #: the base frame's turn about T after one lap (rad): the holonomy angle
        turn = math.atan2(float(end.M1 @ start.M2), float(end.M1 @ start.M1))
        self.holonomy = turn if abs(turn) > 1e-12 else 0.0  # planar: none, but for rounding
        #: ψ' (rad/m): the twist per metre that closes the frame
        self.twist = -self.holonomy / self.period

    @property
    def domain(self) -> tuple[float, float]:
        """Every s: lap after lap."""
        return -math.inf, math.inf

    def check_s(self, s: ArrayLike) -> FloatArray:
        """s as finite floats (any lap)."""
        return self.curve.check_s(s)

    def _lap(self, s: float) -> float:
        """s moved into the first lap [s0, s0 + P)."""
        return self.s0 + (s - self.s0) % self.period

    def values_at(self, s: float) -> list[float]:
        """The 18 floats of the frame at s (see :meth:`Frame.values_at`)."""
        u = self._lap(float(s))
        v = self.base.values_at(u)
        if self.twist == 0.0:
            return v
        psi = self.twist * (u - self.s0)
        cp, sp = math.cos(psi), math.sin(psi)
        out = list(v)
        for row in range(3):  # S = [T M1 M2], row by row: columns 1 and 2 turn about T
            m1, m2 = v[3 + 3 * row + 1], v[3 + 3 * row + 2]
            out[3 + 3 * row + 1] = cp * m1 + sp * m2
            out[3 + 3 * row + 2] = -sp * m1 + cp * m2
        c1, c2, w, dc1, dc2, dw = v[12:18]
        n1, n2 = cp * c1 + sp * c2, -sp * c1 + cp * c2
        out[12:18] = [
            n1,
            n2,
            w + self.twist,
            self.twist * n2 + cp * dc1 + sp * dc2,
            -self.twist * n1 - sp * dc1 + cp * dc2,
            dw,
        ]
        return out

    def at(self, s: float) -> FrameSample:
        """The frame at one float s."""
        return FrameSample.from_values(float(s), self.values_at(s))

    at_exact = at

    def _evaluate(self, s: FloatArray) -> tuple[FloatArray, ...]:
        rows = np.array([self.values_at(float(x)) for x in s])
        S = rows[:, 3:12].reshape(-1, 3, 3)
        return (rows[:, :3], S, *(rows[:, 12 + k] for k in range(6)))


def lap_span(curve: Curve, s0: float) -> tuple[float, float] | None:
    """The span of one lap from s0 on a closed curve (None: the curve is not closed)."""
    period = getattr(curve, "period", None)
    return None if period is None else (float(s0), float(s0) + float(period))
