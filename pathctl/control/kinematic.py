"""The kinematic level of the cascade (Section 4): the joint velocity reference of eq. (41).

The kinematic controller gives the joint velocity reference

    q̇_ref = J⁻¹ P⁻¹ (ξ̇_d - K_k e_ξ - R),   e_ξ = ξ - ξ_d                     (eq. 41)

and its exact time derivative q̈_ref along the closed loop (analytic: the frame invariants'
s-derivatives, J̇ from Pinocchio). For arms with more than 3 joints J⁻¹ becomes the (damped)
pseudo-inverse J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ plus the null-space term (I - J⁺ J) z, z = -k_n (q ⊖ q_rest),
which keeps a rest posture. λ is zero unless the manipulability μ = sqrt(det(J Jᵀ)) drops under a
threshold μ0: then λ² = λ_max² (1 - μ²/μ0²)², whose time derivative is part of q̈_ref too.

With λ = 0 the task-space closed loop is ė_ξ = -K_k e_ξ + P J ė_q (eq. 43 when q̇ = q̇_ref).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dpotrs as _potrs

from pathctl.control.kinematic_config import (
    HOLD_INITIAL,
    TANGENT,
    KinematicConfig,
    tangent_rotation,
)
from pathctl.control.linalg import inverse3, rotation_of
from pathctl.control.output import KinematicOutput
from pathctl.control.pace import Pace
from pathctl.control.plan import Plan
from pathctl.control.redundancy import Projection
from pathctl.control.tasks import (
    AxisTask,
    BarrierTask,
    NullTask,
    OrientationTask,
    PathTask,
    PostureTask,
    ToolMotion,
    ToolTask,
)
from pathctl.exceptions import InvalidParameterError
from pathctl.frames import Frame
from pathctl.paths import FloatArray
from pathctl.robot import Robot


class KinematicController:
    """Eq. (41) for ``robot`` following ``frame`` (its curve), its settings in ``config``
    (:class:`KinematicConfig`), composed of tasks (:mod:`pathctl.control.tasks`): the path
    task, a tool task when the config asks for the tool's rotation or axis, and a redundant
    arm's null-space tasks (rest posture; joint-limit barrier when ``k_limits`` > 0). The joint
    level is here: J⁻¹, or the pseudo-inverse damped when μ < ``mu0``.

    ``pace`` (optional) gives (s_d, ṡ_d, s̈_d) at t for :meth:`__call__`; :meth:`evaluate` takes
    those values directly (the :class:`~pathctl.control.PathFollower` owns the pace's clock).
    """

    def __init__(
        self,
        robot: Robot,
        frame: Frame,
        pace: Pace | None = None,
        *,
        config: KinematicConfig | None = None,
        **deprecated: Any,
    ) -> None:
        if deprecated:
            warnings.warn(
                "KinematicController(**settings) is deprecated: give config=KinematicConfig(...)"
                " (read until the next release)",
                DeprecationWarning,
                stacklevel=2,
            )
            config = (config or KinematicConfig()).replace(**deprecated)
        config = KinematicConfig() if config is None else config
        self.config = config
        self.robot = robot
        self.pace = pace
        tool = config.tool_rotation
        if tool is not None and robot.nv < 6:
            raise InvalidParameterError(
                f"a pose task (position and orientation, 6-D) needs at least 6 joints; {robot.name}"
                f" has {robot.nv}: follow the path with the position task (no tool_rotation)"
            )
        axis = config.tool_axis
        if axis is not None and robot.nv < 5:
            raise InvalidParameterError(
                f"an axis task (position and the tool's axis, 5-D) needs at least 5 joints;"
                f" {robot.name} has {robot.nv}"
            )
        #: the guidance point on the path (eq. 41's task-space velocity)
        self.path_task = PathTask(config.formulation, config.Kk, config.ks)
        #: the frame R_d is held in: the path's (its 18 numbers at s), or the world's (fixed)
        self._world = config.tool_frame == "world"
        #: the tool's orientation (pose or axis law), or None: a position task
        self.tool_task: ToolTask | None = None
        if tool is not None:
            self.tool_task = OrientationTask(config.Ko, self._world)
        elif axis is not None:
            self.tool_task = AxisTask(axis, config.Ko)
        #: a redundant arm's null-space tasks: the rest posture, the joint-limit barrier
        self.null_tasks: list[NullTask] = [PostureTask(robot.model, config.k_null)]
        if config.k_limits > 0:
            lo, hi = robot.position_bounds()
            self.null_tasks.append(BarrierTask(lo, hi, config.k_limits))
        self._neutral = robot.neutral()
        self._hold_initial = tool == HOLD_INITIAL  # R_rel comes from the start (planned)
        R_rel = None
        if tool == TANGENT:
            R_rel = tangent_rotation(config.tool_lead, config.tool_tilt)
        elif tool is not None and tool != HOLD_INITIAL:
            R_rel = rotation_of(tool)
        q_rest = robot.check_q(config.q_rest) if config.q_rest is not None else None
        #: what the last reset fixed (:class:`Plan`): the frame, the stops, q_rest, R_rel
        self.plan = Plan(frame, (), q_rest, R_rel)
        # the last joint state's kinematics and J⁺: a step evaluates the law at several time
        # scales α on one state, and neither depends on α (read-only arrays, reused as they are)
        self._kinematics_of: tuple[bytes, tuple[FloatArray, ...]] | None = None
        self._inverse_of: tuple[FloatArray, FloatArray, tuple[Any, ...]] | None = None
        self._frame_of: tuple[Any, float, list[float]] | None = None  # (frame, s, its values)

    def _frame_values(self, frame: Frame, s: float) -> list[float]:
        """``frame``'s values at s, kept for the next call at the same s (a step's several α,
        and the projection before them, read the frame at one s)."""
        kept = self._frame_of
        if kept is not None and kept[0] is frame and kept[1] == s:
            return kept[2]
        values = frame.values_at(s)
        self._frame_of = (frame, s, values)
        return values

    def _kinematics(self, q: FloatArray, qdot: FloatArray, pose: bool) -> tuple[FloatArray, ...]:
        """The guidance frame's (p, J, J̇) or, with ``pose``, (p, R, J6, J̇6) at (q, q̇): the
        robot's own, kept for the next call at the same state."""
        key = q.tobytes() + qdot.tobytes() + (b"p" if pose else b"t")
        if self._kinematics_of is not None and self._kinematics_of[0] == key:
            return self._kinematics_of[1]
        robot = self.robot
        value = robot.pose_kinematics(q, qdot) if pose else robot.point_kinematics(q, qdot)
        for array in value:
            array.flags.writeable = False
        self._kinematics_of = (key, value)
        return value

    def planned(self, frame: Frame, stops: tuple[float, ...], q: FloatArray, s: float) -> Plan:
        """The plan of a start at (q, s) on ``frame`` with the pace's ``stops``: the config's
        rest posture or, for a redundant arm without one, the start's; the tool rotation the
        config fixes or, with ``tool_rotation = "initial"``, the one at the start (R_rel = S(s)ᵀ
        R(q), or R(q) in the world)."""
        q_rest = self.plan.q_rest
        if self.config.q_rest is None and self.robot.nv > 3:
            q_rest = q.copy()  # a redundant arm keeps the posture it starts in
        R_rel = self.plan.R_rel
        if self.config.tool_rotation == HOLD_INITIAL:
            R = self.robot.placement(q).rotation
            R_rel = R if self._world else frame.at(s).S.T @ R
        return Plan(frame, tuple(stops), q_rest, R_rel)

    @property
    def frame(self) -> Frame:
        """The local frame along the path (the plan's)."""
        return self.plan.frame

    @property
    def stops(self) -> tuple[float, ...]:
        """The pace's exact stops (m; the plan's)."""
        return self.plan.stops

    @property
    def q_rest(self) -> FloatArray | None:
        """The rest posture of the null space (the plan's)."""
        return self.plan.q_rest

    @property
    def R_rel(self) -> FloatArray | None:
        """The tool's held rotation (the plan's), or None."""
        return self.plan.R_rel

    @property
    def Kk(self) -> FloatArray:
        """K_k as a 3 x 3 matrix (1/s; the path task's)."""
        return self.path_task.Kk

    @property
    def formulation(self) -> str:
        """How the guidance point relates to the path (:attr:`KinematicConfig.formulation`)."""
        return self.config.formulation

    @property
    def pose(self) -> bool:
        """Whether this is a pose task (position and the tool's orientation)."""
        return self.config.tool_rotation is not None

    def set_tool_rotation(self, value: ArrayLike) -> None:
        """The tool's rotation relative to the path frame: R_d = S(s) R_rel (a rotation vector in
        rad, or a 3 x 3 rotation matrix): a new :attr:`plan` with that R_rel."""
        self.plan = replace(self.plan, R_rel=rotation_of(value))

    def tool_targets(self, s: ArrayLike) -> FloatArray | None:
        """R_d at the arc lengths s (k,), (k, 3, 3): S(s) R_rel, or R_rel with ``tool_frame =
        "world"``; None for a position task."""
        if self.R_rel is None:
            return None
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if self._world:
            return np.broadcast_to(self.R_rel, (len(s), 3, 3)).copy()
        return self.frame(s).S @ self.R_rel

    def hold_tool(self, q: FloatArray, s: float) -> None:
        """Keep the tool's orientation at (q, s) relative to the path frame (``tool_rotation =
        "initial"``): R_rel = S(s)ᵀ R(q); in the world (``tool_frame = "world"``): R_rel = R(q)."""
        R = self.robot.placement(q).rotation
        self.set_tool_rotation(R if self._world else self.frame.at(s).S.T @ R)

    def __call__(self, t: float, q: FloatArray, qdot: FloatArray, s: float) -> KinematicOutput:
        """:meth:`evaluate` with the desired motion read from ``pace`` at t (s)."""
        if self.pace is None:
            raise InvalidParameterError(
                "this KinematicController has no pace: call evaluate(q, qdot, s, (s_d, sdot_d,"
                " sddot_d)) or give it a pace"
            )
        return self.evaluate(q, qdot, s, self.pace(t))

    def projected(self, q: FloatArray, s: float, s_d: float) -> float:
        """The virtual object's s re-read at the measured q, for a digital loop: in the off-path
        formulation s is the orthogonal projection of the guidance point p (d1 = ⟨T, p − r(s)⟩ = 0,
        eq. 17), which ṡ = ⟨T, ṗ⟩ / (1 − δ) keeps only in continuous time; held over a sample
        period, ṡ lets d1 drift by ½ s̈ T² a sample, which nothing in the law corrects (d1 has no
        gain), a lag of about ṡ T / 2. One Newton step from the predicted s, Δs = d1 / (1 − δ)
        (d d1/ds = −(1 − δ)), removes it to second order. The on-path and non-orthogonal
        formulations integrate s by their own law and get s back unchanged; so does a point
        near the off-path singularity (1 − δ < 1/4), where the step is not to be trusted."""
        if self.path_task.formulation != "off-path":
            return s
        plan = self.plan
        lo, hi = plan.stretch(s_d)
        s = min(max(s, lo), hi)
        fv = self._frame_values(plan.frame, s)
        robot = self.robot
        pin.forwardKinematics(robot.model, robot.data, q)  # q is checked by the caller
        p = pin.updateFramePlacement(robot.model, robot.data, robot.frame_id).translation
        ex, ey, ez = float(p[0]) - fv[0], float(p[1]) - fv[1], float(p[2]) - fv[2]
        d1 = fv[3] * ex + fv[6] * ey + fv[9] * ez
        d2 = fv[4] * ex + fv[7] * ey + fv[10] * ez
        d3 = fv[5] * ex + fv[8] * ey + fv[11] * ez
        g = 1.0 - (fv[12] * d2 + fv[13] * d3)
        if g < 0.25:
            return s
        return min(max(s + d1 / g, lo), hi)

    def evaluate(
        self,
        q: FloatArray,
        qdot: FloatArray,
        s: float,
        desired: tuple[float, float, float],
        gain_scale: float = 1.0,
        redundancy: Projection | None = None,
        correction: float = 1.0,
    ) -> KinematicOutput:
        """q̇_ref (eq. 41), its exact rate q̈_ref, and what was computed on the way, at the joint
        state (q, q̇), the virtual object's arc length s (m) and the desired motion
        ``desired`` = (s_d, ṡ_d, s̈_d) (m, m/s, m/s²).

        The tasks give their parts: the path task (:attr:`path_task`) the guidance point's
        velocity, the tool task (:attr:`tool_task`, a pose or axis law) its rows, the null-space
        tasks (:attr:`null_tasks`) a joint velocity z; the joint level solves J q̇_ref = v with
        (I − J⁺J) z in the null space.

        ``gain_scale`` α is the limits' time scale (:mod:`pathctl.control.time_scaling`), with
        ``desired`` given at that pace (ṡ_d → α ṡ_d, s̈_d → α² s̈_d): it scales what moves the
        virtual object along the path (K_k's tangential row, k_s) and the null-space tasks'
        gains (k_null, k_limits), never the correction across the path or toward the held
        orientation (K_k's normal rows, K_o): the pace yields, the path is kept, so q̇_ref is
        affine in α (a + α b) and the normal error decays at the nominal rate at any α.
        ``correction`` β scales that correction (K_k's normal rows, K_o) for the instants when
        even α = 0 breaks a limit (:class:`~pathctl.control.cascade.Cascade`); 1 otherwise.
        ``redundancy`` (a redundant arm under limits): the
        joint velocity bounds the null-space motion is kept within
        (:mod:`pathctl.control.redundancy`; ``BoundedRedundancy.with_rows(rows)`` adds the collision
        damper's rows). The frame, stops, rest posture and tool rotation are the :attr:`plan`'s.
        """
        plan = self.plan
        tool = self.tool_task
        if tool is not None and self._hold_initial and plan.R_rel is None:
            raise InvalidParameterError(
                'tool_rotation = "initial" is resolved at the start: call hold_tool(q, s) first'
                " (a PathFollower does it at reset)"
            )
        R_tool: FloatArray | None = None
        omega: FloatArray | None = None
        if tool is not None:
            p, R_tool, J6, J6dot = self._kinematics(q, qdot, True)
            J, Jdot = J6[:3], J6dot[:3]
        else:
            p, J, Jdot = self._kinematics(q, qdot, False)
        pdot = (J @ qdot).tolist()
        s_d, sdot_d, sddot_d = desired
        lo, hi = plan.stretch(s_d)  # an integrator's s may overshoot an end by rounding
        s = min(max(s, lo), hi)
        fv = self._frame_values(plan.frame, s)
        path = self.path_task.velocity(
            fv, p.tolist(), pdot, s - s_d, sdot_d, sddot_d, gain_scale, correction
        )
        if (s <= lo and path.sdot < 0.0) or (s >= hi and path.sdot > 0.0):
            path = path._replace(sdot=0.0)  # the virtual object waits at the end (moved past it)
        v, v_dot = path.v, path.v_dot
        e_o = None
        if tool is not None and R_tool is not None:
            omega = J6[3:] @ qdot
            motion = ToolMotion(R_tool, J6, J6dot, omega)
            J, Jdot, w, w_dot, e_o = tool.rows(plan, fv, motion, path, correction)
            v, v_dot = v + w, v_dot + w_dot
        qdot_ref, qddot_ref, mu, lam2, shortfall = self._joint_level(
            q, qdot, J, Jdot, v, v_dot, gain_scale, redundancy
        )
        return KinematicOutput(
            qdot_ref=qdot_ref,
            qddot_ref=qddot_ref,
            p=p,
            pdot=pdot,
            sdot=path.sdot,
            manipulability=mu,
            damping=math.sqrt(lam2),
            s=s,
            s_d=s_d,
            d=path.d,
            frame=fv,
            rho=path.rho,
            formulation=self.path_task.formulation,
            e_o=e_o,
            R_tool=R_tool,
            omega=omega,
            shortfall=shortfall,
        )

    def _joint_level(
        self,
        q: FloatArray,
        qdot: FloatArray,
        J: FloatArray,
        Jdot: FloatArray,
        v: list[float],
        v_dot: list[float],
        gain_scale: float,
        redundancy: Projection | None = None,
    ) -> tuple[FloatArray, FloatArray, float, float, float]:
        """q̇_ref = J⁺ v + (I - J⁺J) z and its time derivative (J⁺ damped near singularities),
        μ, λ² and the redundancy's shortfall."""
        m, n = J.shape
        mu0 = self.config.mu0
        if m == n == 3:
            det, Jinv = inverse3(J)
            if det * det >= mu0**2:  # away from singularities: plain J⁻¹, on floats
                (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = Jinv
                v0, v1, v2 = v
                x0 = i00 * v0 + i01 * v1 + i02 * v2
                x1 = i10 * v0 + i11 * v1 + i12 * v2
                x2 = i20 * v0 + i21 * v1 + i22 * v2
                (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = Jdot.tolist()
                a0 = v_dot[0] - (j00 * x0 + j01 * x1 + j02 * x2)  # v̇ - J̇ q̇_ref
                a1 = v_dot[1] - (j10 * x0 + j11 * x1 + j12 * x2)
                a2 = v_dot[2] - (j20 * x0 + j21 * x1 + j22 * x2)
                qddot_ref = [
                    i00 * a0 + i01 * a1 + i02 * a2,
                    i10 * a0 + i11 * a1 + i12 * a2,
                    i20 * a0 + i21 * a1 + i22 * a2,
                ]
                return np.array([x0, x1, x2]), np.array(qddot_ref), abs(det), 0.0, 0.0
        v_arr, v_dot_arr = np.array(v), np.array(v_dot)
        kept = self._inverse_of
        if kept is not None and kept[0] is J and kept[1] is Jdot:  # this state's, once more
            inverse = kept[2]
        else:
            inverse = self._inverse(J, Jdot)
            if not J.flags.writeable and not Jdot.flags.writeable:  # the kept kinematics' own
                self._inverse_of = (J, Jdot, inverse)
        Jp, Jp_dot, mu2, lam2 = inverse
        return self._null_space(
            q, qdot, J, Jdot, Jp, Jp_dot, v_arr, v_dot_arr, mu2, lam2, gain_scale, redundancy
        )

    def _inverse(
        self, J: FloatArray, Jdot: FloatArray
    ) -> tuple[FloatArray, FloatArray, float, float]:
        """(J⁺, d/dt J⁺, μ², λ²): J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹, damped near singularities (λ² > 0
        where μ² = det J Jᵀ < μ0²)."""
        m = J.shape[0]
        mu0, lambda_max = self.config.mu0, self.config.lambda_max
        A0 = J @ J.T
        chol, info = _potrf(A0)
        if info == 0:
            mu2 = float(chol.diagonal().prod()) ** 2  # det A0 from its Cholesky factor
            if mu2 >= mu0**2:  # undamped: J⁺ = Jᵀ A0⁻¹ by two Cholesky solves
                X = _potrs(chol, J)[0]  # A0⁻¹ J = (J⁺)ᵀ
                JdJt = Jdot @ J.T
                Y = _potrs(chol, Jdot - (JdJt + JdJt.T) @ X)[0]  # (d/dt J⁺)ᵀ
                return X.T, Y.T, mu2, 0.0
        mu2 = max(float(np.linalg.det(A0)), 0.0)
        lam2, lam2_dot = 0.0, 0.0
        JdJt = Jdot @ J.T
        if mu2 < mu0**2:
            x = 1.0 - mu2 / mu0**2
            lam2 = lambda_max**2 * x**2
            mu2_dot = 2.0 * mu2 * float(np.trace(np.linalg.solve(A0, JdJt))) if mu2 > 0 else 0.0
            lam2_dot = -2.0 * lambda_max**2 * x * mu2_dot / mu0**2
        A = A0 + lam2 * np.eye(m)
        A_dot = JdJt + JdJt.T + lam2_dot * np.eye(m)
        Ainv = np.linalg.inv(A)
        Jp = J.T @ Ainv  # A symmetric
        Jp_dot = (Jdot.T - Jp @ A_dot) @ Ainv
        return Jp, Jp_dot, mu2, lam2

    def _null_space(
        self, q, qdot, J, Jdot, Jp, Jp_dot, v, v_dot, mu2, lam2, gain_scale, redundancy
    ):
        """q̇_ref = J⁺ v + (I - J⁺J) z and its rate, given J⁺ and its time derivative.

        With the null-space tasks' motion z (the sum of :attr:`null_tasks`'): q̇_ref = J⁺ (v − J z)
        + z and q̈_ref = d/dt(J⁺) (v − J z) + J⁺ (v̇ − J̇ z − J ż) + ż; then, with ``redundancy``,
        kept within the joint velocity bounds (:mod:`pathctl.control.redundancy`).
        """
        n = J.shape[1]
        shortfall = 0.0
        z = z_dot = None
        if n > J.shape[0] and self.null_tasks:
            x = pin.difference(self.robot.model, self._neutral, q)
            for task in self.null_tasks:
                motion = task.motion(self.plan, q, x, qdot, gain_scale)
                if motion is None:
                    continue
                z, z_dot = motion if z is None else (z + motion[0], z_dot + motion[1])
        if z is not None and z_dot is not None:
            w = v - J @ z
            w_dot = v_dot - Jdot @ z - J @ z_dot
            qd, qdd = Jp @ w + z, Jp_dot @ w + Jp @ w_dot + z_dot
        else:
            qd, qdd = Jp @ v, Jp_dot @ v + Jp @ v_dot
        if redundancy is not None and n > J.shape[0]:
            x = pin.difference(self.robot.model, self._neutral, q)
            qd, qdd, shortfall = redundancy.project(x, qdot, J, Jdot, qd, qdd)
        return qd, qdd, math.sqrt(mu2), lam2, shortfall
