"""The joint box: each joint's velocity, acceleration and effort within its limits.

Three :class:`~pathctl.control.constraints.Constraint` objects, one per output of the cascade,
from the arm's :class:`~pathctl.robot.limits.JointLimits` (already shrunk by the limits'
``margin``):

- :class:`VelocityLimit` bounds q̇_ref by |q̇_i| <= v_i, tightened near a position limit to the
  velocity damper k (q_hi − x) >= q̇ >= −k (x − q_lo) (k: ``position_gain``, 1/s), which brings a
  joint to rest at its limit (so the position limit is kept through the velocity);
- :class:`VelocityAhead` bounds q̇_ref + τ q̈_ref by the velocity limits, the velocity the
  reference reaches τ seconds on (τ: ``lookahead``, s): a joint speeding toward its limit makes
  the pace yield before the limit binds, gradually, instead of at once when it does;
- :class:`AccelerationLimit` bounds q̈_ref by |q̈_i| <= a_i;
- :class:`EffortLimit` bounds the dynamic law's u by |u_i| <= τ_i.

Their fast checks run on Python floats (a few µs less than numpy on arrays this small: nothing
binds at most evaluations).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from pathctl.paths import FloatArray
from pathctl.robot.limits import JointLimits


def _unit(limit: FloatArray) -> FloatArray:
    return np.where(np.isfinite(limit), np.maximum(limit, 1e-12), 1.0)


class _Box:
    """|y_i| <= limit_i for one output y of the cascade (rad/s, rad/s², N·m or their linear
    units), the joints named ``names``."""

    kind = ""

    def __init__(self, limit: FloatArray, names: Sequence[str]) -> None:
        self.limit = np.asarray(limit, dtype=float)
        self._units = _unit(self.limit)
        self.names = list(names)
        self._floats = self.limit.tolist()
        self._lo, self._hi = -self.limit, self.limit

    def bounds(self, x: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        """(−limit, limit)."""
        return self._lo, self._hi

    def unit(self) -> FloatArray:
        """The limits (1 where a joint has none)."""
        return self._units

    def name(self, i: int, lo: FloatArray, hi: FloatArray) -> str:
        """The kind and the joint."""
        return f"{self.kind} {self.names[i]}"

    def _floats_within(self, y: list[float]) -> bool:
        return all(abs(v) <= lim for v, lim in zip(y, self._floats, strict=True))


class AccelerationLimit(_Box):
    """|q̈_ref,i| <= a_i (rad/s² or m/s²)."""

    kind = "acceleration"

    def values(self, kin: Any, u: FloatArray) -> FloatArray:
        """q̈_ref."""
        return np.asarray(kin.qddot_ref)

    def within(self, kin: Any, u: FloatArray, xs: list[float] | None) -> bool:
        """Whether q̈_ref is within the box."""
        return self._floats_within(kin.qddot_ref.tolist())


class EffortLimit(_Box):
    """|u_i| <= τ_i (N·m or N)."""

    kind = "effort"

    def values(self, kin: Any, u: FloatArray) -> FloatArray:
        """u."""
        return np.asarray(u)

    def within(self, kin: Any, u: FloatArray, xs: list[float] | None) -> bool:
        """Whether u is within the box."""
        return self._floats_within(u.tolist())


class VelocityLimit(_Box):
    """|q̇_ref,i| <= v_i (rad/s or m/s), and the position limits kept by the velocity damper of
    gain ``position_gain`` (1/s; 0: off). Also the joint velocity bounds the redundancy's QP
    keeps (:class:`~pathctl.control.redundancy.VelocityBounds`)."""

    kind = "velocity"

    def __init__(self, limits: JointLimits, position_gain: float) -> None:
        super().__init__(limits.velocity, limits.names)
        self.lower, self.upper = limits.lower, limits.upper
        self.position_gain = float(position_gain)
        self._up, self._down = limits.upper.tolist(), limits.lower.tolist()
        # the damper's bounds without inf arithmetic: where a joint has no position limit its
        # bound is the velocity limit itself
        self._has_up, self._has_down = np.isfinite(limits.upper), np.isfinite(limits.lower)
        self._upper0 = np.where(self._has_up, limits.upper, 0.0)
        self._lower0 = np.where(self._has_down, limits.lower, 0.0)

    def values(self, kin: Any, u: FloatArray) -> FloatArray:
        """q̇_ref."""
        return np.asarray(kin.qdot_ref)

    def within(self, kin: Any, u: FloatArray, xs: list[float] | None) -> bool:
        """Whether q̇_ref is within the velocity limits and, at x, the position damper."""
        k = self.position_gain if xs is not None else 0.0
        up, down, lim = self._up, self._down, self._floats
        for i, qd in enumerate(kin.qdot_ref.tolist()):
            if abs(qd) > lim[i]:
                return False
            if k and xs is not None and (qd > k * (up[i] - xs[i]) or qd < -k * (xs[i] - down[i])):
                return False
        return True

    def bounds(self, x: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        """The velocity limits, tightened at x near a position limit by the damper."""
        lo, hi = self._lo, self._hi
        if x is None or self.position_gain <= 0:
            return lo, hi
        k = self.position_gain
        hi = np.where(self._has_up, np.minimum(hi, k * (self._upper0 - x)), hi)
        lo = np.where(self._has_down, np.maximum(lo, -k * (x - self._lower0)), lo)
        return lo, hi

    def name(self, i: int, lo: FloatArray, hi: FloatArray) -> str:
        """``position joint`` where the damper is the tighter bound, else ``velocity joint``."""
        damped = hi[i] < self._hi[i] or lo[i] > self._lo[i]
        return f"{'position' if damped else 'velocity'} {self.names[i]}"

    def velocity_within(self, x: FloatArray, qd: FloatArray) -> bool:
        """Whether q̇_ref = ``qd`` is within the bounds at x (the redundancy's fast path)."""
        k = self.position_gain
        up, down, lim = self._up, self._down, self._floats
        for i, (v, xi) in enumerate(zip(qd.tolist(), x.tolist(), strict=True)):
            if abs(v) > lim[i] or (k and (v > k * (up[i] - xi) or v < -k * (xi - down[i]))):
                return False
        return True

    def velocity_bounds(
        self, x: FloatArray, qdot: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(lo, hi) at x and their time derivatives as the joints move at q̇ (the damper's −k q̇
        where it is the tighter bound, 0 where the velocity limit is)."""
        lo, hi = self.bounds(x)
        k = self.position_gain
        damped_hi = hi < self._hi
        damped_lo = lo > self._lo
        return lo, hi, np.where(damped_lo, -k * qdot, 0.0), np.where(damped_hi, -k * qdot, 0.0)


class VelocityAhead(_Box):
    """|q̇_ref,i + τ q̈_ref,i| <= v_i: the velocity limits τ s ahead (``lookahead``, s).

    Held at its bound, the row makes q̈_ref = (v − q̇_ref)/τ: q̇_ref comes to its limit as
    1 − e^(−t/τ), and α, which the row then sets, changes continuously with the state. Without
    it the velocity row binds only when q̇_ref reaches the limit, and α is cut there within one
    step while q̈_ref still carries the joint on (panda at 20x its pace: α 1 → 0.76 in a few
    steps, the arm 42 mm off its path). τ = 0.05 s is the velocity loop's time constant at the
    default K_d = 20 M: the time the arm takes to follow a change of q̇_ref. A joint already
    decelerating (q̈_ref against q̇_ref) is only tighter bound by the velocity row itself."""

    kind = "velocity"

    def __init__(self, limits: JointLimits, lookahead: float) -> None:
        super().__init__(limits.velocity, limits.names)
        self.lookahead = float(lookahead)
        self._limited = np.isfinite(self.limit)
        self._finite = np.where(self._limited, self.limit, 0.0)  # (no inf arithmetic below)

    def values(self, kin: Any, u: FloatArray) -> FloatArray:
        """q̇_ref + τ q̈_ref."""
        return np.asarray(kin.qdot_ref) + self.lookahead * np.asarray(kin.qddot_ref)

    def within(self, kin: Any, u: FloatArray, xs: list[float] | None) -> bool:
        """Whether q̇_ref + τ q̈_ref is within the velocity limits."""
        tau = self.lookahead
        ahead = [
            v + tau * a for v, a in zip(kin.qdot_ref.tolist(), kin.qddot_ref.tolist(), strict=True)
        ]
        return self._floats_within(ahead)

    def name(self, i: int, lo: FloatArray, hi: FloatArray) -> str:
        """``velocity joint (ahead)``."""
        return f"velocity {self.names[i]} (ahead)"

    def approach_within(self, qd: FloatArray, previous: FloatArray, period: float) -> bool:
        """Whether ``qd`` keeps :meth:`tighten`'s bounds on speeding up (a fast check on floats:
        nothing speeds up toward a limit at most steps)."""
        share = period / (period + self.lookahead)
        for v, p, lim in zip(qd.tolist(), previous.tolist(), self._floats, strict=True):
            if p >= 0.0 and v > p + (lim - p) * share:
                return False
            if p <= 0.0 and v < p - (lim + p) * share:
                return False
        return True

    def tighten(
        self,
        bounds: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
        previous: FloatArray,
        period: float,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The redundancy QP's bounds (lo, hi and their rates) with this row kept through the
        joint velocity: with q̈ the backward difference (q̇ − q̇_prev)/h over the ``period`` h
        since the ``previous`` step's q̇_ref, q̇ + τ q̈ <= v is q̇ <= q̇_prev + (v − q̇_prev)
        h/(h + τ). A joint speeding up toward its limit is held on that approach (its rate
        (v − b)/(h + τ), the next step's bound), and the null space keeps the task. Only speeding
        up is bounded: a joint may always slow down, so the bounds hold at any α."""
        lo, hi, lo_dot, hi_dot = bounds
        v, span = self._finite, period + self.lookahead
        share = period / span
        up = previous + (v - previous) * share
        down = previous - (v + previous) * share
        use_up = self._limited & (previous >= 0.0) & (up < hi)
        use_down = self._limited & (previous <= 0.0) & (down > lo)
        return (
            np.where(use_down, down, lo),
            np.where(use_up, up, hi),
            np.where(use_down, (-v - down) / span, lo_dot),
            np.where(use_up, (v - up) / span, hi_dot),
        )
