"""Limits kept by time scaling: the pace yields, the path stays.

Path following is time-free: the law of eq. (41) run on a clock that goes α times slower
(ṡ_d → α ṡ_d, s̈_d → α² s̈_d, every gain → α times itself) moves the arm along the same curves of
state space, only slower, and the path error obeys ė = −α K_k e: it still decreases monotonically,
at a rate scaled by α, in the same task-space direction. The references scale with it (q̇_ref ≈
α q̇_ref(1), q̈_ref ≈ α² q̈_ref(1)) and the torque follows.

:class:`Limiter` chooses, at each evaluation, the largest α in [0, α_max] at which q̇_ref, q̈_ref and
the dynamic law's u are within the arm's limits (:class:`~pathctl.robot.limits.JointLimits`): the
nominal evaluation first (one cascade evaluation when nothing binds), then an estimate from the
scaling laws and a bisection on the true cascade (so that nonlinear parts, the damped inverse or the
orientation task, are accounted for). α_max is the previous step's α plus ``recovery`` · dt, so the
pace grows back smoothly once a limit no longer binds; it is cut at once when one binds (safety
first: a limit is never exceeded to keep the pace smooth). When even α = 0 breaks a limit (gravity
beyond the effort limit, a start moving faster than allowed), the command is saturated joint by
joint at the limit and :attr:`Scaled.binding` says ``"saturated"``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from pathctl.paths import FloatArray
from pathctl.robot.limits import JointLimits

#: Relative slack under which a command counts as within its limits (model and rounding error).
TOL = 1e-9


class Scaled(NamedTuple):
    """The cascade at the chosen time scale: α, the kinematic output, u, â̇, and what bound it
    ("" when nothing did; else ``kind joint``, or ``"saturated"``)."""

    alpha: float
    kinematic: Any
    u: FloatArray
    a_hat_dot: FloatArray
    binding: str


def _outputs(kin: Any, u: FloatArray) -> FloatArray:
    return np.concatenate([kin.qdot_ref, kin.qddot_ref, u])


def _largest_feasible(
    c0: FloatArray, c1: FloatArray, c2: FloatArray, bound: FloatArray, alpha_max: float
) -> tuple[float, bool]:
    """The largest α in [0, α_max] with |c0 + c1 α + c2 α²| <= bound for every component, and
    True; or the α of the smallest worst ratio among the candidates, and False."""
    finite = np.isfinite(bound)
    c0, c1, c2, b = c0[finite], c1[finite], c2[finite], bound[finite]
    candidates = [alpha_max, 0.0]
    for sign in (1.0, -1.0):  # c(α) = ±b
        a, bb, cc = c2, c1, c0 - sign * b
        lin = np.abs(a) <= 1e-14 * (np.abs(bb) + np.abs(cc) + 1e-300)
        with np.errstate(divide="ignore", invalid="ignore"):
            r_lin = np.where(lin & (bb != 0), -cc / bb, np.nan)
            disc = bb * bb - 4 * a * cc
            sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
            r1 = np.where(~lin, (-bb + sq) / (2 * a), np.nan)
            r2 = np.where(~lin, (-bb - sq) / (2 * a), np.nan)
        for r in (r_lin, r1, r2):
            candidates += [float(x) for x in r if 0.0 <= x <= alpha_max]
    cand = np.unique(np.array(candidates))[::-1]  # largest first
    values = c0[None, :] + cand[:, None] * c1[None, :] + cand[:, None] ** 2 * c2[None, :]
    ratio = (np.abs(values) / b[None, :]).max(axis=1) if b.size else np.zeros(len(cand))
    ok = np.flatnonzero(ratio <= 1.0 + 1e-9)
    if ok.size:
        return float(cand[ok[0]]), True
    return float(cand[int(np.argmin(ratio))]), False


class Limiter:
    """Chooses the time scale α of each evaluation (see the module's docstring)."""

    def __init__(self, limits: JointLimits, recovery: float = 2.0) -> None:
        self.limits = limits
        self.recovery = float(recovery)
        self.bound = np.concatenate([limits.velocity, limits.acceleration, limits.effort])

    def _worst(self, kin: Any, u: FloatArray) -> tuple[float, str]:
        ratio = np.abs(_outputs(kin, u)) / self.bound
        i = int(np.argmax(ratio))
        nv = len(self.limits.names)
        kind = ("velocity", "acceleration", "effort")[i // nv]
        return float(ratio[i]), f"{kind} {self.limits.names[i % nv]}"

    def scale(
        self,
        evaluate: Callable[[float], tuple[Any, FloatArray, FloatArray]],
        alpha_max: float = 1.0,
    ) -> Scaled:
        """The largest α in [0, ``alpha_max``] within the limits; ``evaluate(α)`` gives
        (kinematic output, u, â̇) of the cascade at that time scale.

        q̇_ref, q̈_ref and u are (nearly) quadratic in α at a given state: u = M q̈_ref + C q̇_ref +
        g − K_d (q̇ − q̇_ref) with q̇_ref ∝ α and q̈_ref ∝ α² plus a term ∝ α. When the nominal
        command breaks a limit, the cascade is evaluated at 0 and α_max / 2 as well, the
        quadratic through the three is solved for the largest α that keeps every output within
        its limit, and the cascade is evaluated there; what is left over (the damped inverse's
        or the orientation task's departure from the quadratic, rounding) is clipped.
        """
        kin1, u1, a1 = evaluate(alpha_max)
        worst, binding = self._worst(kin1, u1)
        if worst <= 1.0 + TOL:
            return Scaled(alpha_max, kin1, u1, a1, "")
        kin0, u0, _ = evaluate(0.0)
        half = 0.5 * alpha_max
        kinh, uh, _ = evaluate(half)
        y0, yh, y1 = _outputs(kin0, u0), _outputs(kinh, uh), _outputs(kin1, u1)
        # y(α) = c0 + c1 α + c2 α² through (0, y0), (α_max/2, yh), (α_max, y1)
        c0 = y0
        c2 = 2.0 * (y1 - 2.0 * yh + y0) / alpha_max**2
        c1 = (y1 - y0) / alpha_max - c2 * alpha_max
        alpha, feasible = _largest_feasible(c0, c1, c2, self.bound, alpha_max)
        kin, u, a_dot = evaluate(alpha)
        if self._worst(kin, u)[0] <= 1.0 + TOL:
            return Scaled(alpha, kin, u, a_dot, binding)
        return self._clipped(alpha, kin, u, a_dot, binding if feasible else "saturated")

    def _clipped(
        self, alpha: float, kin: Any, u: FloatArray, a_dot: FloatArray, binding: str
    ) -> Scaled:
        lim = self.limits
        kin.qdot_ref = np.clip(kin.qdot_ref, -lim.velocity, lim.velocity)
        kin.qddot_ref = np.clip(kin.qddot_ref, -lim.acceleration, lim.acceleration)
        return Scaled(alpha, kin, np.clip(u, -lim.effort, lim.effort), a_dot, binding)
