"""Linear bounds G q̇_ref <= h on the joint velocity: :class:`Rows` (mink's ``Constraint``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from pathctl.paths import FloatArray

#: Slack of a row G q̇ <= h (m/s): the QP's own tolerance, so that its solution counts as within.
ROW_TOL = 1e-7


class Rows(NamedTuple):
    """Linear bounds G q̇_ref <= h on the joint velocity besides the box ones (the collision
    damper's, :meth:`pathctl.robot.collision.Collisions.damper`), with a name for each row and
    the speed (m/s) that their excess is measured against; a
    :class:`~pathctl.control.constraints.Constraint`."""

    G: FloatArray
    h: FloatArray
    names: list[str]
    scale: float
    rate: FloatArray  #: ḣ = rate @ q̇ (the rows' time derivative along the joint velocity)
    #: Ġ along a joint velocity (the rows turning as the arm moves), when they can say: what a
    #: row held with equality needs for its exact rate G q̈ = ḣ − Ġ q̇
    turn: Callable[[FloatArray], FloatArray] | None = None

    def values(self, kin: Any, u: FloatArray) -> FloatArray:
        """G q̇_ref (m/s)."""
        return self.G @ kin.qdot_ref

    def bounds(self, x: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        """(−∞, h + :data:`ROW_TOL`]."""
        return np.full(len(self.h), -np.inf), self.h + ROW_TOL

    def within(self, kin: Any, u: FloatArray, xs: list[float] | None) -> bool:
        """Whether G q̇_ref <= h (within :data:`ROW_TOL`)."""
        return bool(np.all(self.G @ kin.qdot_ref <= self.h + ROW_TOL))

    def unit(self) -> FloatArray:
        """:attr:`scale` for each row (m/s)."""
        return np.full(len(self.h), self.scale)

    def name(self, i: int, lo: FloatArray, hi: FloatArray) -> str:
        """``collision`` and the row's pair."""
        return f"collision {self.names[i]}"
