"""The kinematic level's tasks, each its own small object.

:class:`~pathctl.control.KinematicController` composes them and solves for q̇_ref:

- :class:`PathTask` (:mod:`~pathctl.control.tasks.path`): the guidance point on the path, eq.
  (41)'s task-space velocity v = P⁻¹(ξ̇_d − K_k e_ξ − R) and its rate, in the three formulations;
- a tool task (:class:`ToolTask`): :class:`OrientationTask` (the tool's rotation held relative to
  the path frame or the world, 6-D) or :class:`AxisTask` (the tool's z axis along a direction,
  5-D), each giving the rows it adds to the task Jacobian and their velocities;
- null-space tasks (:class:`NullTask`) of a redundant arm: :class:`PostureTask` (a rest posture)
  and :class:`BarrierTask` (away from the joint limits), each giving a joint velocity z and its
  rate, added in the null space as (I − J⁺J) z.

A new task is a class with the protocol's method; the scalar arithmetic stays inside each task.
"""

from __future__ import annotations

from typing import Protocol

from pathctl.control.plan import Plan
from pathctl.control.tasks.axis import AxisTask
from pathctl.control.tasks.barrier import BarrierTask, LimitBarrier
from pathctl.control.tasks.orientation import OrientationTask
from pathctl.control.tasks.path import PathTask, PathVelocity
from pathctl.control.tasks.posture import PostureTask
from pathctl.control.tasks.tool import ToolMotion, ToolTask
from pathctl.paths import FloatArray


class NullTask(Protocol):
    """A joint velocity a redundant arm follows in the null space of its task."""

    def motion(
        self, plan: Plan, q: FloatArray, x: FloatArray, qdot: FloatArray, gain_scale: float
    ) -> tuple[FloatArray, FloatArray] | None:
        """(z, ż) (rad/s, rad/s²; nv each) at q (x: q's tangent coordinates from the neutral
        configuration) moving at q̇, or None when the task has nothing to ask."""


__all__ = [
    "AxisTask",
    "BarrierTask",
    "LimitBarrier",
    "NullTask",
    "OrientationTask",
    "PathTask",
    "PathVelocity",
    "PostureTask",
    "ToolMotion",
    "ToolTask",
]
