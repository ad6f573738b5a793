"""The limits the loop keeps, each its own object giving bounds on what it constrains.

A :class:`Constraint` bounds one output of the cascade at an instant, lo <= y <= hi:

- :class:`~pathctl.control.constraints.joint_box.VelocityLimit`: q̇_ref within the velocity
  limits, tightened near a position limit by the velocity damper k (q_hi − q) >= q̇ >= −k (q − q_lo);
- :class:`~pathctl.control.constraints.joint_box.VelocityAhead`: q̇_ref + τ q̈_ref within the
  velocity limits (the limits τ seconds ahead: the pace yields before one binds);
- :class:`~pathctl.control.constraints.joint_box.AccelerationLimit`: q̈_ref;
- :class:`~pathctl.control.constraints.joint_box.EffortLimit`: the dynamic law's u;
- :class:`~pathctl.control.constraints.rows.Rows`: linear rows G q̇_ref <= h, as the
  :class:`~pathctl.control.constraints.collision_damper.CollisionDamper` gives them for the pairs
  within their influence distance (mink's ``Constraint``: G, h).

The :class:`~pathctl.control.time_scaling.Limiter` chooses the time scale α that keeps them all; the
redundancy's QP (:mod:`pathctl.control.redundancy`) keeps the velocity limit and the rows in the null
space first. The :class:`~pathctl.control.constraints.arm_guard.ArmGuard` has the last word on u: it
keeps the arm itself, not only its references, within the velocity and effort limits.
"""

from __future__ import annotations

from typing import Any, Protocol

from pathctl.control.constraints.arm_guard import ArmGuard
from pathctl.control.constraints.collision_damper import CollisionDamper
from pathctl.control.constraints.joint_box import (
    AccelerationLimit,
    EffortLimit,
    VelocityAhead,
    VelocityLimit,
)
from pathctl.control.constraints.rows import ROW_TOL, Rows
from pathctl.paths import FloatArray


class Constraint(Protocol):
    """Bounds lo <= y <= hi on one output y of the cascade (its :meth:`values`)."""

    def values(self, kin: Any, u: FloatArray) -> FloatArray:
        """y from the kinematic output ``kin`` and the torque u."""

    def bounds(self, x: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        """(lo, hi) at the joints' tangent coordinates x (None: no position dependence)."""

    def within(self, kin: Any, u: FloatArray, xs: list[float] | None) -> bool:
        """Whether y is within the bounds at x (given as floats): the fast check."""

    def unit(self) -> FloatArray:
        """What each row's excess is measured against (its limit, or a speed)."""

    def name(self, i: int, lo: FloatArray, hi: FloatArray) -> str:
        """What binds when row i does (``kind joint`` or ``collision pair``), given the bounds
        of :meth:`bounds`."""


__all__ = [
    "ROW_TOL",
    "AccelerationLimit",
    "ArmGuard",
    "CollisionDamper",
    "Constraint",
    "EffortLimit",
    "Rows",
    "VelocityAhead",
    "VelocityLimit",
]
