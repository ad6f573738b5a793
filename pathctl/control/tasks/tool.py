"""What a tool task is given and gives: :class:`ToolMotion` and the :class:`ToolTask` protocol."""

from __future__ import annotations

from typing import NamedTuple, Protocol

from pathctl.control.plan import Plan
from pathctl.control.tasks.path import PathVelocity
from pathctl.paths import FloatArray


class ToolMotion(NamedTuple):
    """The tool at one instant: its rotation (world), its 6 x nv frame Jacobian J6 and rate J̇6
    (linear rows first, world-aligned), and its angular velocity ω = J6[3:] q̇ (rad/s)."""

    R: FloatArray
    J6: FloatArray
    J6dot: FloatArray
    omega: FloatArray


class ToolTask(Protocol):
    """A task on the tool's orientation, stacked under the path task's position rows."""

    def rows(
        self, plan: Plan, frame_values: list[float], tool: ToolMotion, path: PathVelocity,
        correction: float,
    ) -> tuple[FloatArray, FloatArray, list[float], list[float], FloatArray]:  # fmt: skip
        """(J, J̇, w, ẇ, e_o): the whole task's Jacobian and its rate (the 3 position rows of J6
        first, then this task's), this task's velocities w (rad/s) and their rates, and its
        error (rad, world axes), for the tool's motion ``tool`` and the path task's ``path``.
        The pace's part (the path task's ṡ_ref) carries the limits' α already; the correction
        toward the held orientation is scaled by ``correction`` β alone (1 unless even the
        standing pace breaks a limit)."""
