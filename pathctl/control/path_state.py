"""The guidance point relative to the path by orthogonal projection (Sections 3.2-3.3).

With the local frame S = [T M1 M2] at the virtual object's arc length s and the guidance point p,

    d = Sᵀ (p - r(s))                                                    (eq. 14)
    ξ = (s, d2, d3),   ξ̇ = P ṗ + R                                        (eqs. 22, 23, 28, 35, 38)

and the orthogonality d1 = <T, p - r> = 0 (eq. 17) is kept by the law for ṡ. Writing
δ = <dT/ds, p - r> = c1 d2 + c2 d3 (κ d2 for Serret–Frenet, k1 d2 + k2 d3 for Bishop):

- ``"off-path"`` (the paper's new formulation, pathctl's default; eqs. 30-39):
  ṡ = <T, ṗ> / (1 - δ), R = 0; singular where δ = 1, so the margin is 1 - δ.
- ``"on-path"`` (the earlier one; eqs. 18-28): ṡ = -<T, ṗ - ṙ> / δ with the virtual object's
  velocity read as ṙ = T ṡ_d (the pace prescribed for it), so R1 = ṡ_d / δ; singular where δ = 0,
  which is on the path itself: the margin is |δ|. This reading makes ḋ1 = ṡ_d - ṡ, so the
  orthogonality d1 drifts by -(e_ξ1 - e_ξ1(0)): the behaviour of the paper's Figs. 5b and 9.

Both frames share one form: with g = 1 - δ (off-path) or -δ (on-path), ρ = 0 or ṡ_d,
α2 = w d3 - c1 d1 and α3 = -w d2 - c2 d1 (w the frame's twist rate: τ or 0),

    ṡ = (<T, ṗ> - ρ) / g,   ḋ2 = M1ᵀ ṗ + α2 ṡ,   ḋ3 = M2ᵀ ṗ + α3 ṡ,

i.e. P = L Sᵀ with L = [[1/g, 0, 0], [α2/g, 1, 0], [α3/g, 0, 1]] and R = (-ρ/g)(1, α2, α3).
pathctl keeps the d1 terms of eqs. (20) and (26), which the paper drops by eq. (17): they vanish
in the off-path formulation and keep ξ̇ = P ṗ + R exact in the on-path one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.frames import FrameSample
from pathctl.paths import FloatArray

#: Formulations: the orthogonal projection with its singularity moved off the path (default) or on
#: it, and the non-orthogonal one, where s has its own law and d1 is controlled too (no singularity).
FORMULATIONS = ("off-path", "on-path", "non-orthogonal")


def singularity_margin(formulation: str, delta: float) -> float:
    """The distance to the orthogonal singularity for δ = <dT/ds, p - r>: 1 - δ off the path
    (eq. 31), |δ| on it, NaN for the non-orthogonal formulation, which has none."""
    if formulation == "non-orthogonal":
        return math.nan
    return 1.0 - delta if formulation == "off-path" else abs(delta)


def check_formulation(name: str) -> str:
    """``name`` if it is one of :data:`FORMULATIONS`, else an error listing them."""
    if name not in FORMULATIONS:
        raise UnknownNameError("formulation", name, FORMULATIONS)
    return name


@dataclass(frozen=True)
class PathState:
    """The guidance point p relative to the path at one instant.

    ``frame`` is the local frame at the virtual object's s; ``d`` = Sᵀ(p - r) (m, eq. 14); ``rho``
    is <T, ṙ> of the virtual object (ṡ_d in the on-path formulation, 0 otherwise; m/s).
    """

    formulation: str
    frame: FrameSample
    d: FloatArray
    rho: float = 0.0

    def __post_init__(self) -> None:
        if self.formulation != "on-path":
            object.__setattr__(self, "rho", 0.0)

    @classmethod
    def relate(
        cls, frame: FrameSample, p: FloatArray, formulation: str, rho: float = 0.0
    ) -> PathState:
        """The state of p relative to ``frame`` (eq. 14) in ``formulation``; ``rho`` = <T, ṙ>
        is used by the on-path formulation only."""
        d = frame.S.T @ (np.asarray(p, dtype=float) - frame.r)
        return cls(check_formulation(formulation), frame, d, float(rho))

    # -- scalars of Section 3 ----------------------------------------------------------------

    @property
    def s(self) -> float:
        """Arc length of the virtual object (m)."""
        return float(self.frame.s)

    @property
    def xi(self) -> FloatArray:
        """ξ = (s, d2, d3) of eq. (22) (m)."""
        return np.array([self.s, self.d[1], self.d[2]])

    @property
    def d1(self) -> float:
        """The orthogonality residual <T, p - r> of eq. (17) (m)."""
        return float(self.d[0])

    @property
    def delta(self) -> float:
        """<dT/ds, p - r> = c1 d2 + c2 d3 (κ d2, or k1 d2 + k2 d3): the quantity of Figs. 9, 12."""
        f = self.frame
        return float(f.c1 * self.d[1] + f.c2 * self.d[2])

    @property
    def g(self) -> float:
        """The denominator of ṡ: 1 - δ (off-path, eq. 30) or -δ (on-path, eq. 18)."""
        return 1.0 - self.delta if self.formulation == "off-path" else -self.delta

    @property
    def margin(self) -> float:
        """Distance to the orthogonal singularity: 1 - δ (off-path, eq. 31) or |δ| (on-path); NaN
        for the non-orthogonal formulation, which has none."""
        return singularity_margin(self.formulation, self.delta)

    @property
    def alpha(self) -> tuple[float, float]:
        """(α2, α3) = (w d3 - c1 d1, -w d2 - c2 d1): the s-rate terms of ḋ2, ḋ3 (1/m · m)."""
        f, d = self.frame, self.d
        return float(f.w * d[2] - f.c1 * d[0]), float(-f.w * d[1] - f.c2 * d[0])

    # -- the map ξ̇ = P ṗ + R -------------------------------------------------------------------

    @property
    def P(self) -> FloatArray:
        """The 3 x 3 matrix P of eqs. (23), (28), (35), (38)."""
        a2, a3 = self.alpha
        g = self.g
        L = np.array([[1.0 / g, 0.0, 0.0], [a2 / g, 1.0, 0.0], [a3 / g, 0.0, 1.0]])
        return L @ self.frame.S.T

    @property
    def R(self) -> FloatArray:
        """The drift R (m/s): zero off-path, (-ρ/g)(1, α2, α3) on-path."""
        a2, a3 = self.alpha
        return (-self.rho / self.g) * np.array([1.0, a2, a3])

    def rates(self, pdot: FloatArray) -> tuple[float, FloatArray]:
        """(ṡ, ḋ) for the guidance point velocity ṗ (m/s); ξ̇ = (ṡ, ḋ2, ḋ3).

        ṡ from the formulation's law; ḋ = Sᵀ ṗ - ṡ (e1 + W d) is eq. (16) with ṙ = T ṡ.
        """
        if self.formulation == "non-orthogonal":
            raise InvalidParameterError(
                "in the non-orthogonal formulation ṡ has its own law (not a function of ṗ): see"
                " KinematicController; PathState.rates serves the orthogonal formulations"
            )
        f = self.frame
        sdot = (float(f.T @ pdot) - self.rho) / self.g
        ddot = f.S.T @ pdot - sdot * (np.array([1.0, 0.0, 0.0]) + f.W @ self.d)
        return sdot, ddot

    def pdot_for(
        self,
        beta: FloatArray,
        beta_dot: FloatArray,
        pdot: FloatArray,
        rho_dot: float = 0.0,
    ) -> tuple[FloatArray, FloatArray]:
        """The guidance point velocity v = P⁻¹(β - R) with ξ̇ = β, and its exact time derivative.

        v = S L⁻¹ β + ρ T, with L⁻¹ = [[g, 0, 0], [-α2, 1, 0], [-α3, 0, 1]]. Its derivative along
        the motion (actual velocity ``pdot``; β̇ = ``beta_dot``; ρ̇ = ``rho_dot``, m/s²) uses
        Ṡ = ṡ S W, ġ = -δ̇ and the s-derivatives of the frame invariants, so no finite difference.
        """
        f, d = self.frame, self.d
        S, g = f.S, self.g
        a2, a3 = self.alpha
        gamma = np.array([g * beta[0], beta[1] - a2 * beta[0], beta[2] - a3 * beta[0]])
        v = S @ gamma + self.rho * f.T
        sdot, ddot = self.rates(pdot)
        delta_dot = sdot * (f.dc1 * d[1] + f.dc2 * d[2]) + f.c1 * ddot[1] + f.c2 * ddot[2]
        a2_dot = sdot * (f.dw * d[2] - f.dc1 * d[0]) + f.w * ddot[2] - f.c1 * ddot[0]
        a3_dot = -sdot * (f.dw * d[1] + f.dc2 * d[0]) - f.w * ddot[1] - f.c2 * ddot[0]
        gamma_dot = np.array(
            [
                -delta_dot * beta[0] + g * beta_dot[0],
                beta_dot[1] - a2_dot * beta[0] - a2 * beta_dot[0],
                beta_dot[2] - a3_dot * beta[0] - a3 * beta_dot[0],
            ]
        )
        rho_dot = rho_dot if self.formulation == "on-path" else 0.0
        S_dot = sdot * (S @ f.W)
        v_dot = S_dot @ gamma + S @ gamma_dot + rho_dot * f.T + self.rho * S_dot[:, 0]
        return v, v_dot
