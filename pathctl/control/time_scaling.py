"""Limits kept by time scaling: the pace yields, the path stays.

(The limits themselves, each an object giving its bounds, are :mod:`pathctl.control.constraints`;
this module chooses the time scale that keeps them.)

Path following is time-free: the law of eq. (41) run on a clock that goes α times slower
(ṡ_d → α ṡ_d, s̈_d → α² s̈_d, the tangential gains → α times themselves) moves the virtual object
along the same path, only slower. The correction across the path is not slowed: K_k's normal rows
and the orientation gain K_o act at full gain at any α (:meth:`~pathctl.control.KinematicController
.evaluate`), so the normal error still decays as exp(−K_k t) while a limit holds the pace, and an
arm held at α = 0 returns to its path instead of freezing where it is. The references then are
affine and quadratic in α (q̇_ref = a + α b, q̈_ref and u quadratic) and the torque follows.

:class:`Limiter` chooses, at each evaluation, the largest α in [0, α_max] at which q̇_ref, q̈_ref and
the dynamic law's u are within the arm's limits (:class:`~pathctl.robot.limits.JointLimits`, as
the joint box of :mod:`~pathctl.control.constraints.joint_box`) and the collision damper's rows: the
nominal evaluation first (one cascade evaluation when nothing binds), then evaluations at 0 and
α_max/2, the quadratic in α through the three solved for the largest admissible α, and the cascade
evaluated there; where the redundancy's QP still cannot keep the task, its LP gives the largest α
at which it can (:class:`Search`), and only what neither route sees is bisected (within
:data:`MAX_EVALUATIONS` evaluations in all) or clipped. In
:meth:`~pathctl.control.PathFollower.step`, α_max is where :class:`Recovery` takes α after the
step's dt: back toward 1 on a jerk-limited profile (ruckig, with |α̇| <= ``recovery``,
|α̈| <= ``recovery_acceleration``, |d³α/dt³| <= ``recovery_jerk``), so the pace grows back
smoothly once a limit no longer binds; it is cut at once when one binds (safety first: a limit is
never exceeded to keep the pace smooth; a smooth slowdown ahead of a limit is what the "toppra"
pace plans along the path). When even
α = 0 breaks a limit (gravity beyond the effort limit, a start moving faster than allowed), the
command is saturated joint by joint at the limit and :attr:`Scaled.binding` says "saturated".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from pathctl.control.constraints import (
    AccelerationLimit,
    Constraint,
    EffortLimit,
    Rows,
    VelocityAhead,
    VelocityLimit,
)
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray
from pathctl.robot.limits import JointLimits, LimitsConfig

#: Relative slack under which a command counts as within its limits (model and rounding error).
TOL = 1e-9

#: The relative shortfall of a redundant arm's task velocity that counts as the task kept.
SHORTFALL_TOL = 1e-6

#: How far inside the largest α at which the redundancy's QP can keep the task (its LP's) the
#: pace is set, relative, tried in turn: on the edge itself the feasible joint velocities are a
#: vertex, where the free joints barely span the task (the redundancy counts as exhausted) and
#: whose rate the active set gives badly; a step back frees a held joint. The first is the
#: bisection's own resolution, 2⁻¹².
BACK_OFF = (2.5e-4, 2e-3, 1.6e-2)

#: The most evaluations of the cascade :meth:`Limiter.scale` makes in one choice of α: where the
#: closed forms still leave a limit broken (the redundancy's QP and the damped inverse are not
#: quadratic in α), α is halved until this many are spent: 12 halvings after the quadratic, at
#: least 9 after the LP's three steps back (was 12 always, 19 evaluations at most). Fewer cost
#: accuracy: at 14, panda at 20x its pace came 0.255 mm from its path (0.246 mm at 16) and
#: bravo7's circle 15 mm (7.4 mm at 16).
MAX_EVALUATIONS = 16


class Search(NamedTuple):
    """How :meth:`Limiter.scale` looks for α where the quadratic's choice still breaks a limit:
    ``largest(α_max)``, when given, is the largest α at which the redundancy's QP keeps the task
    (:meth:`~pathctl.control.redundancy.BoundedRedundancy.largest_scale`: one LP for what
    bisection took twelve evaluations to find); ``bisect`` allows the bisection after it (a
    continuous integrator's smooth right-hand side does not)."""

    bisect: bool = True
    largest: Callable[[float], float | None] | None = None


class Scaled(NamedTuple):
    """The cascade at the chosen time scale: α, the kinematic output, u, â̇, and what bound it
    ("" when nothing did; else ``kind joint``, ``collision pair``, or ``"saturated"``)."""

    alpha: float
    kinematic: Any
    u: FloatArray
    a_hat_dot: FloatArray
    binding: str
    #: whether the command is within every limit as evaluated (False: even α = 0 broke one, and
    #: the command was clipped or held)
    kept: bool = True
    #: the cascade's evaluations this choice took (1 when nothing binds, 4 with the quadratic, up
    #: to 7 with the QP's LP, at most :data:`MAX_EVALUATIONS` with the bisection)
    evaluations: int = 1


def _largest_feasible(
    c0: FloatArray,
    c1: FloatArray,
    c2: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    alpha_max: float,
) -> tuple[float, bool]:
    """The largest α in [0, α_max] with lo <= c0 + c1 α + c2 α² <= hi for every component, and
    True; or the α of the smallest worst excess among the candidates, and False.

    The candidates are α_max, 0 and every root of a component meeting a bound inside [0, α_max];
    they are tried from the largest down. On Python floats: a step's few dozen components cost
    less so than as numpy arrays (about 30 array operations, some 140 µs here)."""
    rows = []  # (c0, c1, c2, lo, hi, the excess's scale) per component
    roots = {alpha_max, 0.0}
    for base, b, a, low, high in zip(
        c0.tolist(), c1.tolist(), c2.tolist(), lo.tolist(), hi.tolist(), strict=True
    ):
        scale = max(
            abs(high) if math.isfinite(high) else 0.0,
            abs(low) if math.isfinite(low) else 0.0,
            1e-12,
        )
        rows.append((base, b, a, low, high, scale))
        for bound in (low, high):
            if not math.isfinite(bound):
                continue
            c = base - bound  # roots of c(α) = bound
            if abs(a) <= 1e-14 * (abs(b) + abs(c) + 1e-300):
                candidates: tuple[float, ...] = (-c / b,) if b != 0 else ()
            else:
                disc = b * b - 4.0 * a * c
                if disc < 0.0:
                    continue
                sq = math.sqrt(disc)
                candidates = ((-b + sq) / (2.0 * a), (-b - sq) / (2.0 * a))
            roots.update(r for r in candidates if 0.0 <= r <= alpha_max)
    best, best_worst = alpha_max, math.inf
    for alpha in sorted(roots, reverse=True):
        worst = -math.inf
        for base, lin, quad, low, high, scale in rows:
            y = base + alpha * lin + alpha * alpha * quad
            worst = max(worst, (y - high) / scale, (low - y) / scale)
        if worst <= 1e-9:
            return alpha, True
        if worst < best_worst:
            best, best_worst = alpha, worst
    return best, False


class Limiter:
    """Chooses the time scale α of each evaluation (see the module's docstring) that keeps the
    joint box (with the look-ahead row unless ``redundant``: an arm whose null space the
    redundancy's QP bounds) (:attr:`velocity`, :attr:`acceleration`, :attr:`effort`: the
    :mod:`~pathctl.control.constraints.joint_box` of ``limits``) and an evaluation's extra rows
    (the collision damper's :class:`~pathctl.control.constraints.Rows`)."""

    def __init__(
        self, limits: JointLimits, config: LimitsConfig | None = None, redundant: bool = False
    ) -> None:
        config = LimitsConfig() if config is None else config
        self.limits = limits
        self.config = config
        self.redundancy = config.redundancy  #: whether a redundant arm's null space is bounded
        self.settle = config.settle  #: α's time constant where α is a state (s)
        #: q̇_ref within the velocity limits and the position limits' damper
        self.velocity = VelocityLimit(limits, config.position_gain)
        self.acceleration = AccelerationLimit(limits.acceleration, limits.names)  #: q̈_ref
        self.effort = EffortLimit(limits.effort, limits.names)  #: u
        self.box: tuple[Constraint, ...] = (self.velocity, self.acceleration, self.effort)
        if config.lookahead > 0.0 and not (redundant and config.redundancy):
            # q̇_ref + τ q̈_ref: the velocity limits τ s ahead. Not where the redundancy's QP
            # bounds the null space (``redundant``): there a joint reaching its bound is held at
            # it with the bound's own rate, the task kept, and the row would slow the pace where
            # the null space absorbs the bound (panda with joint 6 at half its peak: α 0.51)
            self.box = (*self.box, VelocityAhead(limits, config.lookahead))
        self._nv = len(limits.names)

    def constraints(self, rows: Rows | None = None) -> tuple[Constraint, ...]:
        """The joint box, and ``rows`` when given."""
        return self.box if rows is None else (*self.box, rows)

    def recovery_profile(self) -> Recovery:
        """A fresh :class:`Recovery` with this limiter's bounds on α's rates."""
        c = self.config
        return Recovery(c.recovery, c.recovery_acceleration, c.recovery_jerk)

    def within(
        self, kin: Any, u: FloatArray, x: FloatArray | None, rows: Rows | None = None
    ) -> bool:
        """Whether the command is within every constraint (the fast path of :meth:`scale`:
        nothing binds, most of the time) and a redundant arm's task is kept."""
        if kin.shortfall > SHORTFALL_TOL:
            return False
        xs = x.tolist() if x is not None else None
        return all(c.within(kin, u, xs) for c in self.constraints(rows))

    def bounds(
        self, x: FloatArray | None, rows: Rows | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Lower and upper bounds of (q̇_ref, q̈_ref, u[, G q̇_ref]) at the joint positions x
        (nv; None: no position limit), one constraint after the other."""
        pairs = [c.bounds(x) for c in self.constraints(rows)]
        return np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs])

    @staticmethod
    def _outputs(kin: Any, u: FloatArray, constraints: tuple[Constraint, ...]) -> FloatArray:
        """What :meth:`bounds` applies to, in the same order."""
        return np.concatenate([c.values(kin, u) for c in constraints])

    def _worst(
        self,
        kin: Any,
        u: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
        constraints: tuple[Constraint, ...],
    ) -> tuple[float, str]:
        """The largest excess over a bound, relative to the limit (<= 0: within), and which."""
        y = self._outputs(kin, u, constraints)
        unit = np.concatenate([c.unit() for c in constraints])
        excess = np.maximum(y - hi, lo - y) / unit
        i = int(np.argmax(excess))
        start = 0
        for c in constraints:
            n = len(unit) if c is constraints[-1] else len(c.unit())
            if i < start + n:
                break
            start += n
        in_box = i < len(self.box) * self._nv
        if in_box and kin.shortfall > SHORTFALL_TOL and kin.shortfall > excess[i]:
            return float(
                kin.shortfall
            ), "velocity (no joint velocity within the bounds keeps the task)"
        return float(excess[i]), c.name(i - start, lo[start:], hi[start:])

    def scale(
        self,
        evaluate: Callable[[float], tuple[Any, FloatArray, FloatArray]],
        alpha_max: float = 1.0,
        x: FloatArray | None = None,
        search: Search = Search(),  # noqa: B008 (immutable)
        rows: Rows | None = None,
    ) -> Scaled:
        """The largest α in [0, ``alpha_max``] within the limits; ``evaluate(α)`` gives
        (kinematic output, u, â̇) of the cascade at that time scale.

        q̇_ref, q̈_ref and u are (nearly) quadratic in α at a given state: u = M q̈_ref + C q̇_ref +
        g − K_d (q̇ − q̇_ref) with q̇_ref ∝ α and q̈_ref ∝ α² plus a term ∝ α. When the nominal
        command breaks a limit, the cascade is evaluated at 0 and α_max / 2 as well, the
        quadratic through the three is solved for the largest α that keeps every output within
        its limit, and the cascade is evaluated there. Where the redundancy's QP cannot keep the
        task there, ``search.largest`` gives the largest α at which it can, and the cascade is
        evaluated once more. Only what is still left over (the damped inverse's or the
        orientation task's departure from the quadratic, an exhausted redundancy) is bisected,
        or clipped. ``rows``: this evaluation's linear rows (the collision damper's), kept with
        the joint box.
        """
        cons = self.constraints(rows)
        kin1, u1, a1 = evaluate(alpha_max)
        if self.within(kin1, u1, x, rows):
            return Scaled(alpha_max, kin1, u1, a1, "")
        lo, hi = self.bounds(x, rows)
        worst, binding = self._worst(kin1, u1, lo, hi, cons)
        if worst <= TOL:
            return Scaled(alpha_max, kin1, u1, a1, "")
        if alpha_max <= 0.0:
            return self._clipped(0.0, kin1, u1, a1, lo, hi, "saturated")._replace(kept=False)
        kin0, u0, a0 = evaluate(0.0)
        half = 0.5 * alpha_max
        kinh, uh, _ = evaluate(half)
        y0, yh, y1 = (
            self._outputs(kin0, u0, cons),
            self._outputs(kinh, uh, cons),
            self._outputs(kin1, u1, cons),
        )
        # y(α) = c0 + c1 α + c2 α² through (0, y0), (α_max/2, yh), (α_max, y1)
        c0 = y0
        c2 = 2.0 * (y1 - 2.0 * yh + y0) / alpha_max**2
        c1 = (y1 - y0) / alpha_max - c2 * alpha_max
        alpha, feasible = _largest_feasible(c0, c1, c2, lo, hi, alpha_max)
        kin, u, a_dot = evaluate(alpha)
        count = 4
        if self._worst(kin, u, lo, hi, cons)[0] <= TOL:
            return Scaled(alpha, kin, u, a_dot, binding, True, count)
        if kin.shortfall > SHORTFALL_TOL and search.largest is not None:
            reach = search.largest(alpha_max)
            if reach is not None and 0.0 <= reach < alpha:
                # inside the edge the LP found, by BACK_OFF, then further where the redundancy is
                # exhausted there (the free joints barely span the task: a held joint must go)
                for back in BACK_OFF:
                    alpha = reach * (1.0 - back)
                    kin, u, a_dot = evaluate(alpha)
                    count += 1
                    if self._worst(kin, u, lo, hi, cons)[0] <= TOL:
                        return Scaled(alpha, kin, u, a_dot, binding, True, count)
                    if kin.shortfall < 1.0:  # not the exhaustion: backing off will not help
                        break
        if search.bisect and self._worst(kin0, u0, lo, hi, cons)[0] <= TOL:  # α = 0 is within
            good, bad, best = 0.0, alpha, (kin0, u0, a0)
            for _ in range(max(MAX_EVALUATIONS - count, 0)):
                mid = 0.5 * (good + bad)
                kin, u, a_dot = evaluate(mid)
                count += 1
                if self._worst(kin, u, lo, hi, cons)[0] <= TOL:
                    good, best = mid, (kin, u, a_dot)
                else:
                    bad = mid
            return Scaled(good, *best, binding, True, count)
        worst0, binding0 = self._worst(kin0, u0, lo, hi, cons)
        if binding0.startswith("collision"):  # the margin cannot be kept on the path: stop
            return Scaled(0.0, kin0, self._clip(kin0, u0, lo, hi), a0, binding0, False, count)
        clipped = self._clipped(alpha, kin, u, a_dot, lo, hi, binding if feasible else "saturated")
        return clipped._replace(kept=False, evaluations=count)

    def share_within(
        self, qddot: FloatArray, dqddot: FloatArray, u: FloatArray, du: FloatArray
    ) -> float:
        """The largest c in [0, 1] at which q̈_ref + c Δq̈ and u + c Δu (u is affine in q̈_ref)
        are within the acceleration and effort limits: how much of a feedforward term the
        limits admit (0 where the command without it is already at a bound)."""
        share = 1.0
        for y, dy, limit in ((qddot, dqddot, self.acceleration.limit), (u, du, self.effort.limit)):
            with np.errstate(divide="ignore", invalid="ignore"):
                room = np.where(
                    dy > 0.0, (limit - y) / dy, np.where(dy < 0.0, (-limit - y) / dy, np.inf)
                )
            share = min(share, float(np.min(room, initial=np.inf)))
        return max(share, 0.0)

    def clip(self, kin: Any, x: FloatArray, qdot: FloatArray) -> None:
        """The references at a given α clipped to the bounds at x, in place, consistently: a
        joint whose q̇_ref is held at a bound gets the bound's rate as q̈_ref (else the arm,
        tracking q̈_ref, would run past the bound). Continuous in the state, for an integrator
        whose α lags the target; the torque is clipped by :meth:`clip_effort`."""
        lo, hi, lo_dot, hi_dot = self.velocity.velocity_bounds(x, qdot)
        qd, qdd = kin.qdot_ref, kin.qddot_ref
        above, below = qd > hi, qd < lo
        qdd = np.where(
            above, np.minimum(qdd, hi_dot), np.where(below, np.maximum(qdd, lo_dot), qdd)
        )
        kin.qdot_ref = np.clip(qd, lo, hi)
        kin.qddot_ref = np.clip(qdd, -self.acceleration.limit, self.acceleration.limit)

    def clip_effort(self, u: FloatArray) -> FloatArray:
        """u clipped to the effort limits."""
        return np.clip(u, -self.effort.limit, self.effort.limit)

    def _clip(self, kin: Any, u: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
        """The box part of (lo, hi) applied to q̇_ref, q̈_ref (in place) and u."""
        nv = self._nv
        kin.qdot_ref = np.clip(kin.qdot_ref, lo[:nv], hi[:nv])
        kin.qddot_ref = np.clip(kin.qddot_ref, lo[nv : 2 * nv], hi[nv : 2 * nv])
        return np.clip(u, lo[2 * nv : 3 * nv], hi[2 * nv : 3 * nv])

    def _clipped(
        self,
        alpha: float,
        kin: Any,
        u: FloatArray,
        a_dot: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
        binding: str,
    ) -> Scaled:
        return Scaled(alpha, kin, self._clip(kin, u, lo, hi), a_dot, binding)


class Recovery:
    """The time scale α's way back to 1 after a limit bound: a jerk-limited profile from the
    current (α, α̇, α̈) to (1, 0, 0) by ruckig (an online trajectory generator made for this),
    cut to the admissible α, at rest, whenever a limit binds."""

    def __init__(self, rate: float, acceleration: float, jerk: float) -> None:
        self._otg = Ruckig(1)
        self._in = InputParameter(1)
        self._in.max_velocity = [float(rate)]
        self._in.max_acceleration = [float(acceleration)]
        self._in.max_jerk = [float(jerk)]
        self._in.target_position, self._in.target_velocity = [1.0], [0.0]
        self._in.target_acceleration = [0.0]
        self._trajectory = Trajectory(1)
        self.reset()

    def reset(self) -> None:
        """Back at the nominal pace, at rest."""
        self.state = (1.0, 0.0, 0.0)
        self._next = self.state

    def ceiling(self, dt: float) -> float:
        """The largest α the profile allows dt (s) after the last :meth:`commit`."""
        alpha, rate, acc = self.state
        if alpha >= 1.0 or dt <= 0.0:
            self._next = self.state if dt <= 0.0 else (1.0, 0.0, 0.0)
            return min(alpha, 1.0) if dt <= 0.0 else 1.0
        inp = self._in
        inp.current_position, inp.current_velocity = [alpha], [rate]
        inp.current_acceleration = [acc]
        if self._otg.calculate(inp, self._trajectory) not in (Result.Working, Result.Finished):
            self._next = (min(1.0, alpha + inp.max_velocity[0] * dt), 0.0, 0.0)
            return self._next[0]
        if dt >= self._trajectory.duration:
            self._next = (1.0, 0.0, 0.0)
        else:
            p, v, a = self._trajectory.at_time(dt)
            self._next = (min(1.0, p[0]), v[0], a[0])
        return self._next[0]

    def commit(self, alpha: float) -> None:
        """The α the step used: the profile's (it goes on) or below it (a cut: at rest there)."""
        self.state = self._next if alpha >= self._next[0] - 1e-12 else (alpha, 0.0, 0.0)


def limiter_for(
    robot: Any, limits: LimitsConfig | JointLimits | None
) -> tuple[JointLimits | None, Limiter | None]:
    """(the arm's limits, the limiter that keeps them) for ``PathFollower(limits=...)``: from a
    :class:`~pathctl.robot.limits.LimitsConfig` (the URDF's; no limiter when not ``enabled``),
    explicit :class:`~pathctl.robot.limits.JointLimits`, or None (neither)."""
    config = limits if isinstance(limits, LimitsConfig) else LimitsConfig()
    if isinstance(limits, LimitsConfig):
        if not limits.enabled:
            return limits.joint_limits(robot), None
        limits = limits.joint_limits(robot)
    if limits is None:
        return None, None
    if not isinstance(limits, JointLimits) or len(limits.names) != robot.nv:
        raise InvalidParameterError(
            "limits must be a LimitsConfig, JointLimits for the robot's"
            f" {robot.nv} joints, or None; got {limits!r}"
        )
    return limits, Limiter(limits.scaled(1.0 - config.margin), config, robot.nv > 3)
