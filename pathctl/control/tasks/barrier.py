"""A joint-limit barrier for the null space of redundant arms.

The cost, per joint with position limits [lo, hi] (rad or m), w = hi - lo,

    H_i(q_i) = w² / (4 (hi - q_i)(q_i - lo)),

is 1 at mid-range and grows without bound at either limit. With a = hi - q_i, b = q_i - lo its
gradient and curvature are

    ∂H_i/∂q_i  = w² (b - a) / (4 a² b²),
    ∂²H_i/∂q_i² = w² (a b + (a - b)²) / (2 a³ b³).

:class:`BarrierTask` (a null-space task of the kinematic controller) gives z = -k_limits ∇H as its
null-space velocity (I - J⁺J) z, next to the posture term -k_null (q ⊖ q_rest), so that the arm's
redundancy moves joints away from their limits without disturbing the guidance point; ż needs the
curvature: ż = -k_limits ∇²H q̇. Joints without limits (continuous) contribute nothing.

The gradient grows without bound at a limit, and so would the null-space velocity (a run once
commanded 1e14 N·m that way). It is therefore saturated smoothly at g_max = 10⁴ / w (about the
gradient 0.5 % of the range from a limit):

    g = ∂H_i/∂q_i,   g_s = g / sqrt(1 + (g / g_max)²),   ∂g_s/∂q_i = ∂²H_i/∂q_i² (1 + (g / g_max)²)^(-3/2),

so |z_i| <= 10⁴ k_limits / w. Beyond a limit (which the barrier should prevent) q is held just
inside it, at a distance 10⁻³ w, so the term stays finite and pushes back.
"""

from __future__ import annotations

import numpy as np

from pathctl.paths import FloatArray

#: The barrier's gradient saturates at this over the joint's range w (1/rad or 1/m).
SATURATION = 1e4


class LimitBarrier:
    """The saturated ∇H and its derivative (nv) for the bounds ``lo``, ``hi`` (nv; ±inf: no
    limit)."""

    def __init__(self, lo: FloatArray, hi: FloatArray) -> None:
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.limited = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
        self.lo, self.hi = lo[self.limited], hi[self.limited]
        self.w = self.hi - self.lo
        self.n = lo.size

    def cost(self, x: FloatArray) -> float:
        """H (dimensionless) at the tangent coordinates x (nv)."""
        q = self._inside(x)
        return float(np.sum(self.w**2 / (4 * (self.hi - q) * (q - self.lo))))

    def _inside(self, x: FloatArray) -> FloatArray:
        eps = 1e-3 * self.w
        return np.clip(np.asarray(x, dtype=float)[self.limited], self.lo + eps, self.hi - eps)

    def gradient(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(g_s, ∂g_s/∂q) at x, each nv: the saturated gradient of H and its derivative (zero
        on joints without limits)."""
        grad, curv = np.zeros(self.n), np.zeros(self.n)
        if not self.limited.any():
            return grad, curv
        q = self._inside(x)
        a, b = self.hi - q, q - self.lo
        w2 = self.w**2
        g = w2 * (b - a) / (4 * a**2 * b**2)
        c = w2 * (a * b + (a - b) ** 2) / (2 * a**3 * b**3)
        r = 1.0 + (g * self.w / SATURATION) ** 2
        grad[self.limited] = g / np.sqrt(r)
        curv[self.limited] = c * r**-1.5
        return grad, curv


class BarrierTask:
    """The null-space task z = −k_limits ∇H(x), ż = −k_limits ∇²H q̇ (``k_limits``: rad²/s or
    m²/s) for the position bounds ``lo``, ``hi`` (nv)."""

    def __init__(self, lo: FloatArray, hi: FloatArray, k_limits: float) -> None:
        self.barrier = LimitBarrier(lo, hi)
        self.k_limits = float(k_limits)

    def motion(
        self, plan: object, q: FloatArray, x: FloatArray, qdot: FloatArray, gain_scale: float
    ) -> tuple[FloatArray, FloatArray]:
        """(z, ż) at the tangent coordinates x (:class:`~pathctl.control.tasks.NullTask`)."""
        grad, curv = self.barrier.gradient(x)
        k = self.k_limits * gain_scale
        return -k * grad, -k * curv * qdot
