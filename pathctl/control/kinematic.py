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

import bisect
import math
import warnings
from dataclasses import replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dpotrs as _potrs

from pathctl.control.axis_task import axis_task
from pathctl.control.gains import gain_matrix
from pathctl.control.joint_limits import LimitBarrier
from pathctl.control.kinematic_config import (
    HOLD_INITIAL,
    TANGENT,
    KinematicConfig,
    tangent_rotation,
)
from pathctl.control.linalg import inverse3, rotation_of
from pathctl.control.orientation_task import orientation_task
from pathctl.control.output import KinematicOutput
from pathctl.control.pace import Pace
from pathctl.control.plan import Plan
from pathctl.control.redundancy import BoundedRedundancy
from pathctl.exceptions import InvalidParameterError
from pathctl.frames import Frame
from pathctl.paths import FloatArray
from pathctl.robot import Robot

#: The world as a "frame" for the tool rotation: S = I, no invariants (18 numbers, as a frame's).
_WORLD_FRAME = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] + [0.0] * 6


class KinematicController:
    """Eq. (41) for ``robot`` following ``frame`` (its curve) in ``formulation``.

    ``pace`` (optional) gives (s_d, ṡ_d, s̈_d) at t for :meth:`__call__`; :meth:`evaluate` takes
    those values directly (the :class:`~pathctl.control.PathFollower` owns the pace's clock).
    ``Kk``: scalar, diagonal or 3x3 gain (1/s). ``q_rest``/``k_null`` (1/s): the rest posture kept
    in the null space of redundant arms; ``k_limits`` (rad²/s or m²/s) weighs the joint-limit
    barrier of :mod:`pathctl.control.joint_limits` there (0: off). ``mu0``/``lambda_max``: the
    damped least squares switch.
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
        #: K_k as a 3 x 3 matrix (1/s)
        self.Kk = gain_matrix(config.Kk, 3, "Kk")
        self._K = self.Kk.tolist()
        self._g, self._Kg = 1.0, self._K  # the gain scale of the current evaluation (limits)
        self._barrier = LimitBarrier(*robot.position_bounds()) if config.k_limits > 0 else None
        self._neutral = robot.neutral()
        self._shortfall = 0.0
        tool = config.tool_rotation
        if tool is not None and robot.nv < 6:
            raise InvalidParameterError(
                f"a pose task (position and orientation, 6-D) needs at least 6 joints; {robot.name}"
                f" has {robot.nv}: follow the path with the position task (no tool_rotation)"
            )
        axis = config.tool_axis
        #: the axis task's world direction for the tool's z axis (unit), or None
        self._axis = None if axis is None else np.asarray(axis, float) / np.linalg.norm(axis)
        if axis is not None and robot.nv < 5:
            raise InvalidParameterError(
                f"an axis task (position and the tool's axis, 5-D) needs at least 5 joints;"
                f" {robot.name} has {robot.nv}"
            )
        #: the frame R_d is held in: the path's (its 18 numbers at s), or the world's (fixed)
        self._world = config.tool_frame == "world"
        self._hold_initial = tool == HOLD_INITIAL  # R_rel comes from the start (planned)
        R_rel = None
        if tool == TANGENT:
            R_rel = tangent_rotation(config.tool_lead, config.tool_tilt)
        elif tool is not None and tool != HOLD_INITIAL:
            R_rel = rotation_of(tool)
        q_rest = robot.check_q(config.q_rest) if config.q_rest is not None else None
        #: what the last reset fixed (:class:`Plan`): the frame, the stops, q_rest, R_rel
        self.plan = Plan(frame, (), q_rest, R_rel)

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

    def evaluate(
        self,
        q: FloatArray,
        qdot: FloatArray,
        s: float,
        desired: tuple[float, float, float],
        gain_scale: float = 1.0,
        redundancy: BoundedRedundancy | None = None,
    ) -> KinematicOutput:
        """q̇_ref (eq. 41), its exact rate q̈_ref, and what was computed on the way, at the joint
        state (q, q̇), the virtual object's arc length s (m) and the desired motion
        ``desired`` = (s_d, ṡ_d, s̈_d) (m, m/s, m/s²).

        ``gain_scale`` α multiplies every gain of the law (K_k, k_s, K_o, k_null, k_limits): with
        the pace slowed by the same α (ṡ_d → α ṡ_d, s̈_d → α² s̈_d) this is the nominal law on a
        clock running α times slower, so ė = −α K_k e and q̇_ref ≈ α q̇_ref(1)
        (:mod:`pathctl.control.limiting`). ``redundancy`` (a redundant arm under limits): the
        joint velocity bounds the null-space motion is kept within
        (:mod:`pathctl.control.redundancy`). The frame, stops, rest posture and tool rotation
        are the :attr:`plan`'s.

        The task-space part is :meth:`PathState.pdot_for` written out on Python floats, the frame
        read as 18 floats (:meth:`~pathctl.frames.Frame.values_at`): the projection's tests check
        that form; the controller's tests check this one against finite differences.
        """
        if gain_scale != self._g:
            self._g = float(gain_scale)
            self._Kg = self._K if self._g == 1.0 else [[self._g * k for k in r] for r in self._K]
        plan = self.plan
        pose = plan.R_rel is not None
        self._shortfall = 0.0
        if not pose and self._hold_initial:
            raise InvalidParameterError(
                'tool_rotation = "initial" is resolved at the start: call hold_tool(q, s) first'
                " (a PathFollower does it at reset)"
            )
        R_tool: FloatArray | None
        axis = self._axis is not None
        if pose or axis:
            p, R_tool, J6, J6dot = self.robot.pose_kinematics(q, qdot)
            J, Jdot = J6[:3], J6dot[:3]
        else:
            p, J, Jdot = self.robot.point_kinematics(q, qdot)
        pdot = (J @ qdot).tolist()
        s_d, sdot_d, sddot_d = desired
        lo, hi = self._stretch(s_d, plan)  # an integrator's s may overshoot an end by rounding
        s = min(max(s, lo), hi)
        fv = plan.frame.values_at(s)
        r0, r1, r2, S00, S01, S02, S10, S11, S12, S20, S21, S22 = fv[:12]
        px, py, pz = p.tolist()
        ex, ey, ez = px - r0, py - r1, pz - r2
        d = (
            S00 * ex + S10 * ey + S20 * ez,  # d = Sᵀ (p - r), eq. (14)
            S01 * ex + S11 * ey + S21 * ez,
            S02 * ex + S12 * ey + S22 * ez,
        )
        vx, vy, vz = pdot
        sp = (
            S00 * vx + S10 * vy + S20 * vz,
            S01 * vx + S11 * vy + S21 * vz,
            S02 * vx + S12 * vy + S22 * vz,
        )
        if self.formulation == "non-orthogonal":
            y, yd, sdot, b0, bd0 = self._non_orthogonal(s - s_d, sdot_d, sddot_d, fv, d, sp)
            rho = 0.0
        else:
            y, yd, sdot, b0, bd0, rho = self._orthogonal(s - s_d, sdot_d, sddot_d, fv, d, sp)
        if (s <= lo and sdot < 0.0) or (s >= hi and sdot > 0.0):
            sdot = 0.0  # the virtual object waits at the end (the arm moved past it)
        y0, y1, y2 = y
        z0, z1, z2 = yd
        v = [  # S y and S ẏ: world axes
            S00 * y0 + S01 * y1 + S02 * y2,
            S10 * y0 + S11 * y1 + S12 * y2,
            S20 * y0 + S21 * y1 + S22 * y2,
        ]
        v_dot = [
            S00 * z0 + S01 * z1 + S02 * z2,
            S10 * z0 + S11 * z1 + S12 * z2,
            S20 * z0 + S21 * z1 + S22 * z2,
        ]
        e_o = omega = None
        if pose and R_tool is not None and plan.R_rel_T is not None:
            omega = J6[3:] @ qdot
            held = _WORLD_FRAME if self._world else fv  # R_d = S R_rel, or S = I, ω_loc = 0
            ko = self.config.Ko * self._g
            w_ref, w_ref_dot, e_o = orientation_task(
                held, R_tool, plan.R_rel_T, omega, sdot, b0, bd0, ko
            )
            v += w_ref
            v_dot += w_ref_dot
            qdot_ref, qddot_ref, mu, lam2 = self._joint_level(
                q, qdot, J6, J6dot, v, v_dot, redundancy
            )
        elif axis and R_tool is not None and self._axis is not None:
            omega = J6[3:] @ qdot
            J5, J5dot, w, w_dot, e_o = axis_task(
                R_tool, J6, J6dot, omega, self._axis, self.config.Ko * self._g
            )
            v += w
            v_dot += w_dot
            qdot_ref, qddot_ref, mu, lam2 = self._joint_level(
                q, qdot, J5, J5dot, v, v_dot, redundancy
            )
        else:
            R_tool = None
            qdot_ref, qddot_ref, mu, lam2 = self._joint_level(
                q, qdot, J, Jdot, v, v_dot, redundancy
            )
        out = KinematicOutput(
            qdot_ref, qddot_ref, p, pdot, sdot, mu, math.sqrt(lam2), s, s_d, d, fv, rho,
            self.formulation, e_o, R_tool, omega,
        )  # fmt: skip
        out.shortfall = self._shortfall
        return out

    def _stretch(self, s_d: float, plan: Plan) -> tuple[float, float]:
        """Where the virtual object may be: the path's domain, or, with :attr:`stops` (a pace's
        exact stops at corners), the stretch between the stops that holds s_d (a stop belongs to
        the stretch that ends there until the pace leaves it): the frame on either side of a
        corner is then read from the side the pace is on."""
        curve, stops = plan.frame.curve, plan.stops
        if not stops:
            return curve.s_min, curve.s_max
        k = bisect.bisect_left(stops, s_d)
        lo = stops[k - 1] if k > 0 else curve.s_min
        # just short of the stop ahead: the frame of the piece that ends there, not the next one's
        hi = stops[k] - 1e-12 if k < len(stops) else curve.s_max
        return lo, hi

    def _orthogonal(self, e_s, sdot_d, sddot_d, fv, d, sp):
        """The task-space part of eq. (41) for the orthogonal formulations, in frame coordinates:
        (y, ẏ, ṡ, β1, β̇1, ρ) with v = S y, v̇ = S ẏ."""
        d1, d2, d3 = d
        sp0, sp1, sp2 = sp
        c1, c2, w, dc1, dc2, dw = fv[12:]
        on = self.formulation == "on-path"
        # On the path (eqs. 18-28) the virtual object's velocity is read as ṙ = T ṡ_d.
        rho, rho_dot = (sdot_d, sddot_d) if on else (0.0, 0.0)
        delta = c1 * d2 + c2 * d3
        g = -delta if on else 1.0 - delta
        a2, a3 = w * d3 - c1 * d1, -w * d2 - c2 * d1
        # ξ̇ = P ṗ + R, i.e. ṡ = (<T, ṗ> - ρ)/g and ḋ = Sᵀṗ - ṡ (e1 + W d) (eq. 16).
        sdot = (sp0 - rho) / g
        dd0 = sp0 - sdot * (1.0 - delta)
        dd1 = sp1 - sdot * (c1 * d1 - w * d3)
        dd2 = sp2 - sdot * (c2 * d1 + w * d2)
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = self._Kg
        e0, e1, e2 = e_s, d2, d3
        f0, f1, f2 = sdot - sdot_d, dd1, dd2  # ė
        b0 = sdot_d - (k00 * e0 + k01 * e1 + k02 * e2)  # β = ξ̇_d - K e
        b1 = -(k10 * e0 + k11 * e1 + k12 * e2)
        b2 = -(k20 * e0 + k21 * e1 + k22 * e2)
        bd0 = sddot_d - (k00 * f0 + k01 * f1 + k02 * f2)  # β̇ = ξ̈_d - K ė
        bd1 = -(k10 * f0 + k11 * f1 + k12 * f2)
        bd2 = -(k20 * f0 + k21 * f1 + k22 * f2)
        # v = S γ + ρ T with γ = L⁻¹ β; v̇ = S (ṡ W γ + γ̇ + ρ ṡ (0, c1, c2)) + ρ̇ T.
        g0, g1, g2 = g * b0, b1 - a2 * b0, b2 - a3 * b0
        delta_dot = sdot * (dc1 * d2 + dc2 * d3) + c1 * dd1 + c2 * dd2
        a2_dot = sdot * (dw * d3 - dc1 * d1) + w * dd2 - c1 * dd0
        a3_dot = -sdot * (dw * d2 + dc2 * d1) - w * dd1 - c2 * dd0
        gd0 = -delta_dot * b0 + g * bd0
        gd1 = bd1 - a2_dot * b0 - a2 * bd0
        gd2 = bd2 - a3_dot * b0 - a3 * bd0
        y = (g0 + rho, g1, g2)
        yd = (
            sdot * (-c1 * g1 - c2 * g2) + gd0 + rho_dot,
            sdot * (c1 * g0 - w * g2) + gd1 + rho * sdot * c1,
            sdot * (c2 * g0 + w * g1) + gd2 + rho * sdot * c2,
        )
        return y, yd, sdot, b0, bd0, rho

    def _non_orthogonal(self, e_s, sdot_d, sddot_d, fv, d, sp):
        """The non-orthogonal law: ṡ = σ = ṡ_d - k_e (s - s_d) + k_s d1 (k_e = K_k[0, 0]), and
        ṗ_ref = S (-K_k d + σ (e1 + W d)), so that ḋ = -K_k d with all three components of d;
        no division anywhere. Returns (y, ẏ, ṡ, σ, σ̇) with v = S y, v̇ = S ẏ."""
        d1, d2, d3 = d
        sp0, sp1, sp2 = sp
        c1, c2, w, dc1, dc2, dw = fv[12:]
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = self._Kg
        ks = self.config.ks * self._g
        sig = sdot_d - k00 * e_s + ks * d1
        wd0, wd1, wd2 = -c1 * d2 - c2 * d3, c1 * d1 - w * d3, c2 * d1 + w * d2  # W d
        dd0 = sp0 - sig * (1.0 + wd0)  # ḋ = Sᵀṗ - σ (e1 + W d)
        dd1 = sp1 - sig * wd1
        dd2 = sp2 - sig * wd2
        sig_dot = sddot_d - k00 * (sig - sdot_d) + ks * dd0
        y0 = -(k00 * d1 + k01 * d2 + k02 * d3) + sig * (1.0 + wd0)
        y1 = -(k10 * d1 + k11 * d2 + k12 * d3) + sig * wd1
        y2 = -(k20 * d1 + k21 * d2 + k22 * d3) + sig * wd2
        # d/dt (W d) = σ W' d + W ḋ, W' the s-derivative of W.
        wdd0 = sig * (-dc1 * d2 - dc2 * d3) - c1 * dd1 - c2 * dd2
        wdd1 = sig * (dc1 * d1 - dw * d3) + c1 * dd0 - w * dd2
        wdd2 = sig * (dc2 * d1 + dw * d2) + c2 * dd0 + w * dd1
        yd0 = -(k00 * dd0 + k01 * dd1 + k02 * dd2) + sig_dot * (1.0 + wd0) + sig * wdd0
        yd1 = -(k10 * dd0 + k11 * dd1 + k12 * dd2) + sig_dot * wd1 + sig * wdd1
        yd2 = -(k20 * dd0 + k21 * dd1 + k22 * dd2) + sig_dot * wd2 + sig * wdd2
        # v = S y, v̇ = σ S W y + S ẏ.
        yd = (
            sig * (-c1 * y1 - c2 * y2) + yd0,
            sig * (c1 * y0 - w * y2) + yd1,
            sig * (c2 * y0 + w * y1) + yd2,
        )
        return (y0, y1, y2), yd, sig, sig, sig_dot

    def _joint_level(
        self,
        q: FloatArray,
        qdot: FloatArray,
        J: FloatArray,
        Jdot: FloatArray,
        v: list[float],
        v_dot: list[float],
        redundancy: BoundedRedundancy | None = None,
    ) -> tuple[FloatArray, FloatArray, float, float]:
        """q̇_ref = J⁺ v + (I - J⁺J) z and its time derivative (J⁺ damped near singularities)."""
        m, n = J.shape
        mu0, lambda_max = self.config.mu0, self.config.lambda_max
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
                return np.array([x0, x1, x2]), np.array(qddot_ref), abs(det), 0.0
        v_arr, v_dot_arr = np.array(v), np.array(v_dot)
        A0 = J @ J.T
        chol, info = _potrf(A0)
        if info == 0:
            mu2 = float(chol.diagonal().prod()) ** 2  # det A0 from its Cholesky factor
            if mu2 >= mu0**2:  # undamped: J⁺ = Jᵀ A0⁻¹ by two Cholesky solves
                X = _potrs(chol, J)[0]  # A0⁻¹ J = (J⁺)ᵀ
                JdJt = Jdot @ J.T
                Y = _potrs(chol, Jdot - (JdJt + JdJt.T) @ X)[0]  # (d/dt J⁺)ᵀ
                return self._null_space(
                    q, qdot, J, Jdot, X.T, Y.T, v_arr, v_dot_arr, mu2, 0.0, redundancy
                )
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
        return self._null_space(
            q, qdot, J, Jdot, Jp, Jp_dot, v_arr, v_dot_arr, mu2, lam2, redundancy
        )

    def _null_space(self, q, qdot, J, Jdot, Jp, Jp_dot, v, v_dot, mu2, lam2, redundancy=None):
        """q̇_ref = J⁺ v + (I - J⁺J) z and its rate, given J⁺ and its time derivative.

        With the null-space motion z (rest posture, limit barrier): q̇_ref = J⁺ (v - J z) + z and
        q̈_ref = d/dt(J⁺) (v - J z) + J⁺ (v̇ - J̇ z - J ż) + ż; then, with :attr:`redundancy`, kept
        within the joint velocity bounds (:mod:`pathctl.control.redundancy`).
        """
        n = J.shape[1]
        q_rest = self.plan.q_rest
        if n > J.shape[0] and (q_rest is not None or self._barrier is not None):
            z, z_dot = np.zeros(n), np.zeros(n)
            if q_rest is not None:
                k_null = self.config.k_null * self._g
                z = -k_null * pin.difference(self.robot.model, q_rest, q)
                z_dot = -k_null * qdot
            if self._barrier is not None:
                x = pin.difference(self.robot.model, self._neutral, q)
                grad, curv = self._barrier.gradient(x)
                k_limits = self.config.k_limits * self._g
                z = z - k_limits * grad
                z_dot = z_dot - k_limits * curv * qdot
            w = v - J @ z
            w_dot = v_dot - Jdot @ z - J @ z_dot
            qd, qdd = Jp @ w + z, Jp_dot @ w + Jp @ w_dot + z_dot
        else:
            qd, qdd = Jp @ v, Jp_dot @ v + Jp @ v_dot
        if redundancy is not None and n > J.shape[0]:
            x = pin.difference(self.robot.model, self._neutral, q)
            qd, qdd, self._shortfall = redundancy.project(x, qdot, J, Jdot, qd, qdd)
        return qd, qdd, math.sqrt(mu2), lam2
