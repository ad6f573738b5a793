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
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.control.gains import gain_matrix
from pathctl.control.joint_limits import LimitBarrier
from pathctl.control.pace import Pace
from pathctl.control.path_state import PathState, check_formulation
from pathctl.exceptions import InvalidParameterError
from pathctl.frames import Frame
from pathctl.paths import FloatArray
from pathctl.robot import Robot


def _rotation(value: ArrayLike) -> FloatArray:
    """A rotation matrix from a rotation vector (3,) in rad or a 3 x 3 rotation matrix."""
    R = np.asarray(value, dtype=float)
    if R.shape == (3,):
        return np.array(pin.exp3(R))
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise InvalidParameterError(
            f"tool_rotation must be a rotation vector (3,) or a 3x3 matrix, got shape {R.shape}"
        )
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise InvalidParameterError("tool_rotation is not a rotation matrix (RᵀR = I, det R = 1)")
    return R


def _inverse3(A: FloatArray) -> tuple[float, FloatArray]:
    """(det A, A⁻¹) of a 3 x 3 matrix by cofactors (A⁻¹ = NaN-free garbage if det = 0: check it)."""
    (a, b, c), (d, e, f), (g, h, i) = A.tolist()
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b * co1 + c * co2
    r = 1.0 / det if det != 0.0 else 0.0
    inv = np.array(
        [
            [co0 * r, (c * h - b * i) * r, (b * f - c * e) * r],
            [co1 * r, (a * i - c * g) * r, (c * d - a * f) * r],
            [co2 * r, (b * g - a * h) * r, (a * e - b * d) * r],
        ]
    )
    return det, inv


@dataclass(frozen=True)
class KinematicOutput:
    """What the kinematic level computed at one instant (SI units)."""

    qdot_ref: FloatArray
    qddot_ref: FloatArray
    state: PathState
    p: FloatArray
    pdot: FloatArray
    xi_d: FloatArray
    e_xi: FloatArray
    sdot: float
    manipulability: float
    damping: float
    #: Pose task only: the orientation error e_o = log(R R_dᵀ) (rad, world axes), the tool's rotation
    #: R and angular velocity ω (rad/s, world axes).
    e_o: FloatArray | None = None
    R_tool: FloatArray | None = None
    omega: FloatArray | None = None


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
        formulation: str = "off-path",
        Kk: ArrayLike = 0.5,
        q_rest: ArrayLike | None = None,
        k_null: float = 1.0,
        k_limits: float = 0.0,
        mu0: float = 1e-3,
        lambda_max: float = 0.05,
        tool_rotation: ArrayLike | None = None,
        Ko: float = 1.0,
        ks: float = 1.0,
    ) -> None:
        self.robot = robot
        self.frame = frame
        self.pace = pace
        self.formulation = check_formulation(formulation)
        self.Kk = gain_matrix(Kk, 3, "Kk")
        self._K = self.Kk.tolist()
        self.q_rest = robot.check_q(q_rest) if q_rest is not None else None
        self.k_null = float(k_null)
        if not (math.isfinite(k_limits) and k_limits >= 0):
            raise InvalidParameterError(f"k_limits must be a gain >= 0, got {k_limits!r}")
        self.k_limits = float(k_limits)
        self._barrier = LimitBarrier(*robot.position_bounds()) if self.k_limits > 0 else None
        self._neutral = robot.neutral()
        self.mu0 = float(mu0)
        self.lambda_max = float(lambda_max)
        self.R_rel = None if tool_rotation is None else _rotation(tool_rotation)
        if self.R_rel is not None and robot.nv < 6:
            raise InvalidParameterError(
                f"a pose task (position and orientation, 6-D) needs at least 6 joints; {robot.name}"
                f" has {robot.nv}: follow the path with the position task (no tool_rotation)"
            )
        if not (math.isfinite(Ko) and Ko > 0):
            raise InvalidParameterError(f"Ko must be a positive scalar gain (1/s), got {Ko!r}")
        self.Ko = float(Ko)
        if not (math.isfinite(ks) and ks >= 0):
            raise InvalidParameterError(f"ks must be a gain >= 0 (1/s), got {ks!r}")
        self.ks = float(ks)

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
    ) -> KinematicOutput:
        """q̇_ref (eq. 41), its exact rate q̈_ref, and what was computed on the way, at the joint
        state (q, q̇), the virtual object's arc length s (m) and the desired motion
        ``desired`` = (s_d, ṡ_d, s̈_d) (m, m/s, m/s²).

        The task-space part is :meth:`PathState.pdot_for` written out on floats (the projection's
        tests check that form; the controller's tests check this one against finite differences).
        """
        pose = self.R_rel is not None
        if pose:
            p, R_tool, J6, J6dot = self.robot._kinematics6(q, qdot)
            J, Jdot = J6[:3], J6dot[:3]
        else:
            p, J, Jdot = self.robot._kinematics(q, qdot)
        pdot = J @ qdot
        s_d, sdot_d, sddot_d = desired
        f = self.frame.at(s)
        S = f.S
        d = S.T @ (p - f.r)
        sp = (S.T @ pdot).tolist()
        if self.formulation == "non-orthogonal":
            v, v_dot, sdot, b0, bd0 = self._non_orthogonal(s - s_d, sdot_d, sddot_d, f, d, sp)
            rho = 0.0
        else:
            v, v_dot, sdot, b0, bd0, rho = self._orthogonal(s - s_d, sdot_d, sddot_d, f, d, sp)
        state = PathState(self.formulation, f, d, rho)
        xi_d = np.array([s_d, 0.0, 0.0])
        e_xi = np.array([s - s_d, d[1], d[2]])
        if not pose:
            qdot_ref, qddot_ref, mu, lam2 = self._joint_level(q, qdot, J, Jdot, v, v_dot)
            return KinematicOutput(
                qdot_ref, qddot_ref, state, p, pdot, xi_d, e_xi, sdot, mu, math.sqrt(lam2)
            )
        omega = J6[3:] @ qdot
        w_ref, w_ref_dot, e_o = self._orientation(f, R_tool, omega, sdot, b0, bd0)
        qdot_ref, qddot_ref, mu, lam2 = self._joint_level(
            q, qdot, J6, J6dot, np.concatenate([v, w_ref]), np.concatenate([v_dot, w_ref_dot])
        )
        return KinematicOutput(
            qdot_ref,
            qddot_ref,
            state,
            p,
            pdot,
            xi_d,
            e_xi,
            sdot,
            mu,
            math.sqrt(lam2),
            e_o,
            R_tool,
            omega,
        )

    def _orthogonal(self, e_s, sdot_d, sddot_d, f, d, sp):
        """The task-space part of eq. (41) for the orthogonal formulations: (v, v̇, ṡ, β1, β̇1, ρ)."""
        d1, d2, d3 = d.tolist()
        sp0, sp1, sp2 = sp
        S, c1, c2, w = f.S, f.c1, f.c2, f.w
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
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = self._K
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
        delta_dot = sdot * (f.dc1 * d2 + f.dc2 * d3) + c1 * dd1 + c2 * dd2
        a2_dot = sdot * (f.dw * d3 - f.dc1 * d1) + w * dd2 - c1 * dd0
        a3_dot = -sdot * (f.dw * d2 + f.dc2 * d1) - w * dd1 - c2 * dd0
        gd0 = -delta_dot * b0 + g * bd0
        gd1 = bd1 - a2_dot * b0 - a2 * bd0
        gd2 = bd2 - a3_dot * b0 - a3 * bd0
        v = S @ np.array([g0 + rho, g1, g2])
        v_dot = S @ np.array(
            [
                sdot * (-c1 * g1 - c2 * g2) + gd0 + rho_dot,
                sdot * (c1 * g0 - w * g2) + gd1 + rho * sdot * c1,
                sdot * (c2 * g0 + w * g1) + gd2 + rho * sdot * c2,
            ]
        )
        return v, v_dot, sdot, b0, bd0, rho

    def _non_orthogonal(self, e_s, sdot_d, sddot_d, f, d, sp):
        """The non-orthogonal law: ṡ = σ = ṡ_d - k_e (s - s_d) + k_s d1 (k_e = K_k[0, 0]), and
        ṗ_ref = S (-K_k d + σ (e1 + W d)), so that ḋ = -K_k d with all three components of d;
        no division anywhere. Returns (v, v̇, ṡ, σ, σ̇)."""
        d1, d2, d3 = d.tolist()
        sp0, sp1, sp2 = sp
        S, c1, c2, w = f.S, f.c1, f.c2, f.w
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = self._K
        sig = sdot_d - k00 * e_s + self.ks * d1
        wd0, wd1, wd2 = -c1 * d2 - c2 * d3, c1 * d1 - w * d3, c2 * d1 + w * d2  # W d
        dd0 = sp0 - sig * (1.0 + wd0)  # ḋ = Sᵀṗ - σ (e1 + W d)
        dd1 = sp1 - sig * wd1
        dd2 = sp2 - sig * wd2
        sig_dot = sddot_d - k00 * (sig - sdot_d) + self.ks * dd0
        y0 = -(k00 * d1 + k01 * d2 + k02 * d3) + sig * (1.0 + wd0)
        y1 = -(k10 * d1 + k11 * d2 + k12 * d3) + sig * wd1
        y2 = -(k20 * d1 + k21 * d2 + k22 * d3) + sig * wd2
        dc1, dc2, dw = f.dc1, f.dc2, f.dw
        # d/dt (W d) = σ W' d + W ḋ, W' the s-derivative of W.
        wdd0 = sig * (-dc1 * d2 - dc2 * d3) - c1 * dd1 - c2 * dd2
        wdd1 = sig * (dc1 * d1 - dw * d3) + c1 * dd0 - w * dd2
        wdd2 = sig * (dc2 * d1 + dw * d2) + c2 * dd0 + w * dd1
        yd0 = -(k00 * dd0 + k01 * dd1 + k02 * dd2) + sig_dot * (1.0 + wd0) + sig * wdd0
        yd1 = -(k10 * dd0 + k11 * dd1 + k12 * dd2) + sig_dot * wd1 + sig * wdd1
        yd2 = -(k20 * dd0 + k21 * dd1 + k22 * dd2) + sig_dot * wd2 + sig * wdd2
        # v = S y, v̇ = σ S W y + S ẏ.
        v = S @ np.array([y0, y1, y2])
        v_dot = S @ np.array(
            [
                sig * (-c1 * y1 - c2 * y2) + yd0,
                sig * (c1 * y0 - w * y2) + yd1,
                sig * (c2 * y0 + w * y1) + yd2,
            ]
        )
        return v, v_dot, sig, sig, sig_dot

    def _orientation(self, f, R_tool, omega, sdot, sdot_ref, sdot_ref_dot):
        """ω_ref = E ω_d* - K_o e_o and its exact rate, with E = R R_dᵀ, R_d = S(s) R_rel and
        ω_d* = ṡ_ref S (w, -c2, c1) the frame's angular velocity at the commanded rate ṡ_ref = β1.

        e_o = log(E) obeys ė_o = J_l⁻¹(e_o)(ω - ṡ E S ω_loc); with ω = ω_ref and ṡ = β1 (the
        kinematic level) this is ė_o = -K_o J_l⁻¹(e_o) e_o = -K_o e_o, since e_o is an eigenvector
        of J_l⁻¹ with eigenvalue 1: the orientation error decays exactly like exp(-K_o t).
        """
        S = f.S
        E = R_tool @ (S @ self.R_rel).T
        e_o = pin.log3(E)
        Sw = S @ np.array([f.w, -f.c2, f.c1])  # the frame's angular velocity per metre of s
        omega_E = omega - sdot * (E @ Sw)  # Ė = [ω_E]x E
        e_o_dot = pin.Jlog3(E) @ (E.T @ omega_E)
        wd = E @ (sdot_ref * Sw)
        # d/dt (S ω_loc) = ṡ S ω_loc' (the W ω_loc term is ω_loc x ω_loc = 0).
        Sw_dot = sdot * (S @ np.array([f.dw, -f.dc2, f.dc1]))
        wd_dot = np.cross(omega_E, wd) + E @ (sdot_ref_dot * Sw + sdot_ref * Sw_dot)
        return wd - self.Ko * e_o, wd_dot - self.Ko * e_o_dot, e_o

    def _joint_level(
        self,
        q: FloatArray,
        qdot: FloatArray,
        J: FloatArray,
        Jdot: FloatArray,
        v: FloatArray,
        v_dot: FloatArray,
    ) -> tuple[FloatArray, FloatArray, float, float]:
        """q̇_ref = J⁺ v + (I - J⁺J) z and its time derivative (J⁺ damped near singularities)."""
        m, n = J.shape
        if m == n == 3:
            det, Jinv = _inverse3(J)
            if det * det >= self.mu0**2:  # away from singularities: plain J⁻¹
                qdot_ref = Jinv @ v
                return qdot_ref, Jinv @ (v_dot - Jdot @ qdot_ref), abs(det), 0.0
        A0 = J @ J.T
        mu2 = max(float(np.linalg.det(A0)), 0.0)
        lam2, lam2_dot = 0.0, 0.0
        if mu2 < self.mu0**2:
            x = 1.0 - mu2 / self.mu0**2
            lam2 = self.lambda_max**2 * x**2
            mu2_dot = (
                2.0 * mu2 * float(np.trace(np.linalg.solve(A0, Jdot @ J.T))) if mu2 > 0 else 0.0
            )
            lam2_dot = -2.0 * self.lambda_max**2 * x * mu2_dot / self.mu0**2
        A = A0 + lam2 * np.eye(m)
        A_dot = Jdot @ J.T + J @ Jdot.T + lam2_dot * np.eye(m)
        Jp = np.linalg.solve(A, J).T  # Jᵀ A⁻¹ (A symmetric)
        Jp_dot = np.linalg.solve(A, Jdot).T - Jp @ A_dot @ np.linalg.inv(A)
        qdot_ref = Jp @ v
        qddot_ref = Jp_dot @ v + Jp @ v_dot
        if n > m and (self.q_rest is not None or self._barrier is not None):
            z, z_dot = np.zeros(n), np.zeros(n)
            if self.q_rest is not None:
                z = -self.k_null * self.robot.difference(self.q_rest, q)
                z_dot = -self.k_null * qdot
            if self._barrier is not None:
                grad, curv = self._barrier.gradient(self.robot.difference(self._neutral, q))
                z = z - self.k_limits * grad
                z_dot = z_dot - self.k_limits * curv * qdot
            N = np.eye(n) - Jp @ J
            qdot_ref = qdot_ref + N @ z
            qddot_ref = qddot_ref - (Jp_dot @ J + Jp @ Jdot) @ z + N @ z_dot
        return qdot_ref, qddot_ref, float(np.sqrt(mu2)), lam2
