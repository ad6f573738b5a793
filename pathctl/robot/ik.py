"""Inverse kinematics of the guidance point: damped least squares on the position task."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from pathctl.robot.loading import FloatArray, vector_of

if TYPE_CHECKING:
    from pathctl.robot.robot import Robot


def inverse_kinematics(
    robot: Robot,
    target: ArrayLike,
    q0: ArrayLike,
    *,
    tol: float = 1e-10,
    damping: float = 1e-5,
    iterations: int = 200,
    within_limits: bool = False,
) -> tuple[FloatArray, float]:
    """(q, miss): damped least squares from q0 towards the guidance point at ``target`` (m);
    ``miss`` is the remaining distance. ``within_limits`` clips q to the position limits."""
    target = vector_of(target, 3, "target")
    q = robot.check_q(q0).copy()
    lo, hi = robot.lower_limits, robot.upper_limits
    clip = within_limits and robot.nq == robot.nv
    for _ in range(iterations):
        err = target - robot.position(q)
        if np.linalg.norm(err) < tol:
            break
        J = robot.jacobian(q)
        q = robot.integrate(q, J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(3), err))
        if clip:
            q = np.where(np.isfinite(lo) & np.isfinite(hi), np.clip(q, lo, hi), q)
    return q, float(np.linalg.norm(target - robot.position(q)))
