"""The path task: the guidance point on the path, the task-space half of eq. (41).

With the guidance point p, its velocity ṗ = J q̇ and the frame at the virtual object's s (its 18
numbers: r, S = [T M1 M2], c1, c2, w and their s-derivatives), :meth:`PathTask.velocity` gives
the task-space velocity v = ṗ_ref the joint level must deliver, and its exact time derivative v̇:

- orthogonal formulations (eqs. 14-28): v = S (L⁻¹ β + ρ e1) with β = ξ̇_d − K_k e_ξ,
  ṡ = (⟨T, ṗ⟩ − ρ)/g (eq. 16), g = 1 − δ off the path and −δ on it (ρ = ṡ_d there);
- the non-orthogonal law: ṡ = σ = ṡ_d − k_e (s − s_d) + k_s d1, ṗ_ref = S (−K_k d + σ (e1 + W d)),
  so that ḋ = −K_k d in all three components, with no division.

Everything is written out on Python floats (the projection's tests check the array form of
:meth:`~pathctl.control.PathState.pdot_for`; the controller's tests check this one against finite
differences).
"""

from __future__ import annotations

from typing import NamedTuple

from numpy.typing import ArrayLike

from pathctl.control.gains import gain_matrix
from pathctl.control.path_state import check_formulation


class PathVelocity(NamedTuple):
    """What the path task gives at one instant (SI units, world axes for v and v̇)."""

    v: list[float]  #: ṗ_ref, the guidance point's velocity reference (m/s)
    v_dot: list[float]  #: its time derivative (m/s²)
    sdot: float  #: the virtual object's ṡ (m/s)
    sdot_ref: float  #: β1 = ṡ_d − (K_k e)_1, the rate the task asks of s (σ non-orthogonally)
    sdot_ref_dot: float  #: its time derivative
    rho: float  #: ρ of eq. (16) (ṡ_d on the path, else 0; m/s)
    d: tuple[float, float, float]  #: d = Sᵀ (p − r) (m, eq. 14)


class PathTask:
    """The path task in ``formulation`` with gain K_k (``Kk``: scalar, diagonal or 3 x 3, 1/s)
    and, non-orthogonally, k_s (``ks``, 1/s) coupling d1 into ṡ."""

    def __init__(self, formulation: str, Kk: ArrayLike, ks: float = 0.0) -> None:
        self.formulation = check_formulation(formulation)
        self.Kk = gain_matrix(Kk, 3, "Kk")  #: K_k as a 3 x 3 matrix (1/s)
        self.ks = float(ks)
        self._K = self.Kk.tolist()
        self._g, self._c, self._Kg = 1.0, 1.0, self._K  # K_k at the last (α, β)

    def velocity(
        self,
        fv: list[float],
        p: list[float],
        pdot: list[float],
        e_s: float,
        sdot_d: float,
        sddot_d: float,
        gain_scale: float = 1.0,
        correction: float = 1.0,
    ) -> PathVelocity:
        """v, v̇ and the path state for the guidance point at p (m) moving at ṗ (m/s), the
        frame's 18 numbers ``fv`` at the virtual object's s, e_s = s − s_d (m) and the desired
        ṡ_d, s̈_d, given at the limits' time scale α (ṡ_d = α ṡ_d,nominal, s̈_d = α² s̈_d,nominal).

        ``gain_scale`` α scales the gains of the tangential row (K_k's first row, and k_s) and
        no other: the pace along the path yields to a binding limit, the correction across it
        does not. The normal rows −K_k e in (d2, d3) (all of −K_k d non-orthogonally) act at full
        gain whatever α, so an arm held at α = 0 by a limit or a collision margin still returns
        to the path, where every gain scaled by α froze it in place (ur10 starting 2 cm off its
        path inside a margin stayed 2 cm off). ``correction`` β scales those normal rows, for
        the rare instant when even the standing pace breaks a limit (the correction toward the
        path would take the arm into a collision margin): 1 otherwise."""
        if gain_scale != self._g or correction != self._c:
            self._g, self._c = float(gain_scale), float(correction)
            K, g, c = self._K, self._g, self._c
            self._Kg = (
                K
                if g == 1.0 and c == 1.0
                else [[g * k for k in K[0]], [c * k for k in K[1]], [c * k for k in K[2]]]
            )
        r0, r1, r2, S00, S01, S02, S10, S11, S12, S20, S21, S22 = fv[:12]
        ex, ey, ez = p[0] - r0, p[1] - r1, p[2] - r2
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
            y, yd, sdot, b0, bd0 = self._non_orthogonal(e_s, sdot_d, sddot_d, fv, d, sp)
            rho = 0.0
        else:
            y, yd, sdot, b0, bd0, rho = self._orthogonal(e_s, sdot_d, sddot_d, fv, d, sp)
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
        return PathVelocity(v, v_dot, sdot, b0, bd0, rho, d)

    def _orthogonal(self, e_s, sdot_d, sddot_d, fv, d, sp):
        """The orthogonal formulations in frame coordinates: (y, ẏ, ṡ, β1, β̇1, ρ) with v = S y,
        v̇ = S ẏ."""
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
        """The non-orthogonal law in frame coordinates: (y, ẏ, ṡ, σ, σ̇) with v = S y,
        v̇ = S ẏ (k_e = K_k[0, 0])."""
        d1, d2, d3 = d
        sp0, sp1, sp2 = sp
        c1, c2, w, dc1, dc2, dw = fv[12:]
        kd = self._K if self._c == 1.0 else [[self._c * k for k in r] for r in self._K]
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = kd  # −K_k d: the correction, at β
        ke, ks = self._g * self._K[0][0], self.ks * self._g  # the tangential rate: at α
        sig = sdot_d - ke * e_s + ks * d1
        wd0, wd1, wd2 = -c1 * d2 - c2 * d3, c1 * d1 - w * d3, c2 * d1 + w * d2  # W d
        dd0 = sp0 - sig * (1.0 + wd0)  # ḋ = Sᵀṗ - σ (e1 + W d)
        dd1 = sp1 - sig * wd1
        dd2 = sp2 - sig * wd2
        sig_dot = sddot_d - ke * (sig - sdot_d) + ks * dd0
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
