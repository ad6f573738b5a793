"""The arm within its limits, not only its references: the last word on the command u.

The :class:`~pathctl.control.time_scaling.Limiter` keeps the references q̇_ref, q̈_ref and the law's
u a margin below the limits; the arm tracks them with an error, and at a fast pace that error once
carried panda's joint 1 to 1.06 times its velocity limit while q̇_ref stayed at 0.98. The guard
acts on what the arm will do. The model's acceleration under u,

    q̈ = M(q)⁻¹ (u − C(q, q̇) q̇ − g(q))          (Pinocchio's ABA),

is clamped joint by joint so that q̇ cannot pass a velocity bound within the horizon h,

    (lo_i − q̇_i) / h  <=  q̈_i  <=  (hi_i − q̇_i) / h,

lo, hi the velocity limits tightened near a position limit by the damper k (q_hi − q) >= q̇ >=
−k (q − q_lo) (:class:`~pathctl.control.constraints.joint_box.VelocityLimit`, at the full limits:
the margin is the references' room, not the arm's), and u kept within the effort limits ū. Where
either would be broken, the guard solves the small QP

    min ½ (q̈ − q̈₀)ᵀ M (q̈ − q̈₀)   s.t.   the bounds on q̈ above,   −ū <= M q̈ + b <= ū

(q̈₀ the law's acceleration, b = C q̇ + g; the objective is ½ ‖u − u₀‖² in M⁻¹'s metric: the
nearest command) with DAQP, and commands u = M q̈ + b. Clipping u joint by joint instead once let
the coupling carry panda's joint 6 to 1.03 times its limit while joint 2 sat at its effort limit.
When no command within the effort limits keeps the velocities (an arm too weak to brake in h),
u is clipped to the effort limits, what the actuators do anyway. A velocity at its bound decays
back toward it as e^(−t/h) rather than passing it: with h at least the control period, a sampled
loop on the model's own plant does not step over the bound.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pathctl.control.constraints.joint_box import VelocityLimit
from pathctl.control.qp import QP, Workspace
from pathctl.paths import FloatArray
from pathctl.robot import Robot
from pathctl.robot.limits import JointLimits
from pathctl.robot.physics import mass_matrix_of


class ArmGuard:
    """Changes u only where the arm would leave its velocity bounds within ``horizon`` seconds
    or u its effort limits (see the module's docstring); ``limits`` are the arm's own (no margin),
    ``position_gain`` the position damper's k (1/s)."""

    def __init__(
        self, robot: Robot, limits: JointLimits, position_gain: float, horizon: float
    ) -> None:
        if not horizon > 0.0:
            raise ValueError(f"the guard's horizon must be positive (s), got {horizon!r}")
        self.robot = robot
        self.velocity = VelocityLimit(limits, position_gain)
        self.effort = np.asarray(limits.effort, dtype=float)
        self.horizon = float(horizon)
        self._model, self._data = robot.model, robot.model.createData()
        self._qp = Workspace()  #: DAQP's model, warm-started from the last command kept

    def __call__(
        self, q: FloatArray, v: FloatArray, u: FloatArray, x: FloatArray
    ) -> tuple[FloatArray, str]:
        """(u kept, what the guard changed: ``arm velocity joint`` / ``arm effort joint``, or "")
        at the configuration q (x its tangent coordinates) and velocity v."""
        m, d = self._model, self._data
        lo, hi = self.velocity.bounds(x)
        qdd = pin.aba(m, d, q, v, u)
        h = self.horizon
        floor, ceiling = (lo - v) / h, (hi - v) / h
        fast = (qdd < floor) | (qdd > ceiling)
        strong = np.abs(u) > self.effort
        if not (fast.any() or strong.any()):
            return u, ""
        i = int(np.flatnonzero(fast | strong)[0])
        changed = (
            f"arm {self.velocity.name(i, lo, hi)}"
            if fast[i]
            else f"arm effort {self.velocity.names[i]}"
        )
        M = mass_matrix_of(m, d, q)
        b = pin.nonLinearEffects(m, d, q, v)
        effort = self.effort
        kept = self._qp.solve(
            QP(M, -M @ qdd, bounds=(floor, ceiling), ranges=(M, -effort - b, effort - b))
        )
        if kept is None:  # too weak to brake in h: the actuators clip
            return np.clip(u, -self.effort, self.effort), changed
        return np.clip(M @ kept + b, -self.effort, self.effort), changed
