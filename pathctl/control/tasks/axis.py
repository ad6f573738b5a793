"""The 5-D axis task: the tool's z axis held along a world direction a_d, the rotation about it
left free (``tool_axis``). :class:`AxisTask` is the task; :func:`axis_task` its arithmetic.

With B = [x y] of the tool (both normal to its axis a), the task's angular rows are Bᵀ ω = Bᵀ ω_ref
with ω_ref = K_o (a × a_d): then d/dt (a · a_d) = K_o |a × a_d|² >= 0, and a turns onto a_d. The rows
are Bᵀ J_ω, their rate Ḃᵀ J_ω + Bᵀ J̇_ω with Ḃ = [ω]× B, and ω̇_ref = K_o (ω × a) × a_d: q̈_ref stays
exact (the tests check it by finite differences).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from pathctl.control.plan import Plan
from pathctl.control.tasks.path import PathVelocity
from pathctl.control.tasks.tool import ToolMotion
from pathctl.paths import FloatArray


class AxisTask:
    """The tool's z axis turned onto the world direction ``axis`` (normalised here) with gain
    K_o (``Ko``, 1/s), its spin left free."""

    def __init__(self, axis: ArrayLike, Ko: float) -> None:
        a = np.asarray(axis, dtype=float)
        self.axis = a / np.linalg.norm(a)  #: a_d, unit (world axes)
        self.Ko = float(Ko)

    def rows(
        self,
        plan: Plan,
        frame_values: list[float],
        tool: ToolMotion,
        path: PathVelocity,
        correction: float,
    ) -> tuple[FloatArray, FloatArray, list[float], list[float], FloatArray]:
        """(J5, J̇5, w, ẇ, a × a_d) (:class:`~pathctl.control.tasks.ToolTask`)."""
        # K_o scaled by the correction's β, not the limits' α: a correction, not the pace
        return axis_task(tool.R, tool.J6, tool.J6dot, tool.omega, self.axis, self.Ko * correction)


def axis_task(
    R_tool: FloatArray,
    J6: FloatArray,
    J6dot: FloatArray,
    omega: FloatArray,
    a_d: FloatArray,
    ko: float,
) -> tuple[FloatArray, FloatArray, list[float], list[float], FloatArray]:
    """(J5, J̇5, the two angular task velocities, their rates, the axis error a × a_d) for the
    tool at R_tool (world) moving at ω (rad/s), J6 and J̇6 its 6 x nv frame Jacobian and rate
    (linear rows first), ``ko`` the orientation gain (1/s)."""
    B = R_tool[:, :2]
    a = R_tool[:, 2]
    e = np.cross(a, a_d)
    w_ref = ko * e
    w_ref_dot = ko * np.cross(np.cross(omega, a), a_d)
    Bdot = np.cross(omega[None, :], B.T).T  # ω × each column
    Ja, Jadot = J6[3:], J6dot[3:]
    J5 = np.vstack([J6[:3], B.T @ Ja])
    J5dot = np.vstack([J6dot[:3], Bdot.T @ Ja + B.T @ Jadot])
    w = (B.T @ w_ref).tolist()
    w_dot = (Bdot.T @ w_ref + B.T @ w_ref_dot).tolist()
    return J5, J5dot, w, w_dot, e
