"""A time-optimal pace under the arm's joint velocity and effort limits, computed with toppra.

The joint path q(s) comes from inverse kinematics at grid points along the curve (warm-started from
the start configuration), interpolated by toppra's spline; toppra's reachability analysis then gives
the fastest rest-to-rest ṡ(s) with |q̇| ≤ factor · velocity limits and |τ| ≤ factor · effort limits,
where τ = M q̈ + C q̇ + D along the path (Pinocchio's RNEA). The result is a
:class:`pathctl.control.pace.TabulatedPace` that the closed loop follows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pathctl.config import Config, Number, setting
from pathctl.control.pace import LENGTH, TabulatedPace
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import Curve, FloatArray
from pathctl.robot import Robot


@dataclass(frozen=True)
class ToppraConfig(Config):
    """Time-optimal under the URDF's velocity and effort limits (:func:`time_optimal_pace`)."""

    what = "a toppra pace"
    length: float | None = LENGTH
    factor: float = setting(
        0.9, doc="fraction of the limits used", check=Number(0, 1, open_lo=True)
    )


def path_ik(
    robot: Robot, curve: Curve, s: FloatArray, q_start: FloatArray, tol: float = 1e-10
) -> FloatArray:
    """Configurations (len(s), nq) putting the guidance point on r(s), by damped least squares
    from q_start, each warm-started from the previous one (the branch the arm is on)."""
    q = np.array(q_start, dtype=float)
    out = []
    for si in s:
        q, miss = robot.inverse_kinematics(curve(si), q, tol=tol)
        if miss > 1e-6:
            raise InvalidParameterError(
                f"the path point at s = {si:.4g} m is out of reach for the"
                " time-optimal pace's inverse kinematics"
            )
        out.append(q.copy())
    return np.array(out)


def time_optimal_pace(
    robot: Robot,
    curve: Curve,
    s_start: float,
    s_end: float,
    q_start: FloatArray,
    *,
    factor: float = 0.9,  # the default of a scenario's is ToppraConfig's
    grid: int = 200,
    waypoints: int = 60,
) -> tuple[TabulatedPace, dict]:
    """The fastest rest-to-rest pace from s_start to s_end within ``factor`` of the URDF limits.

    Returns the pace and a report: maneuver time (s) and the peak feed-forward |τ| / limit.
    """
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    if robot.nq != robot.nv:
        raise InvalidParameterError("the toppra pace needs nq = nv (no continuous joints)")
    ToppraConfig.check("factor", factor)
    if not s_end > s_start:
        raise InvalidParameterError(f"need s_end > s_start, got {s_start} and {s_end}")
    vlim, tlim = factor * robot.velocity_limits, factor * robot.effort_limits
    if not (np.all(vlim > 0) and np.all(tlim > 0)):
        raise InvalidParameterError("the URDF must give positive velocity and effort limits")
    ss = np.linspace(s_start, s_end, waypoints)
    path = ta.SplineInterpolator(ss, path_ik(robot, curve, ss, q_start))
    model, data = robot.model, robot.model.createData()

    def inverse_dynamics(q, qd, qdd):
        return np.array(pin.rnea(model, data, q, qd, qdd))

    constraints = [
        constraint.JointVelocityConstraint(np.column_stack([-vlim, vlim])),
        constraint.JointTorqueConstraint(
            inverse_dynamics, np.column_stack([-tlim, tlim]), np.zeros(robot.nv)
        ),
    ]
    gridpoints = np.linspace(s_start, s_end, grid)
    instance = algo.TOPPRA(constraints, path, gridpoints=gridpoints)
    _, sd, _ = instance.compute_parameterization(0, 0)[:3]
    if sd is None:
        raise InvalidParameterError("toppra found no feasible pace within the limits")
    pace = TabulatedPace(tuple(gridpoints.tolist()), tuple(np.maximum(sd, 0.0).tolist()))
    # The feed-forward torque along the profile, at the grid points and midpoints.
    tt = np.linspace(0.0, pace.duration, 4 * grid)
    ratio = 0.0
    for t in tt:
        s, sdot, sddot = pace(t)
        q, dq, ddq = path(s), path(s, 1), path(s, 2)
        tau = inverse_dynamics(q, dq * sdot, ddq * sdot**2 + dq * sddot)
        ratio = max(ratio, float(np.max(np.abs(tau) / robot.effort_limits)))
    return pace, {"maneuver_time": pace.duration, "peak_feedforward_ratio": ratio, "factor": factor}
