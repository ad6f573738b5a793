"""A redundant arm's joint velocity kept within its bounds by a small QP, the task kept.

For an arm with more joints than its task (n > m), eq. (41) picks q̇_n = J⁺ v + (I − J⁺J) z: the
task velocity v and, in the null space, the rest posture and the limit barrier. When q̇_n breaks a
joint's velocity bound (its velocity limit, or the position limit's velocity damper k (q_hi − q)
of :meth:`~pathctl.control.constraints.VelocityLimit.velocity_bounds`), the redundancy can often
absorb it without touching the task. :class:`BoundedRedundancy` solves

    min ½ ‖q̇ − q̇_n‖²   subject to   J q̇ = J q̇_n,   lo <= q̇ <= hi,

with a dense active-set solver (DAQP, :mod:`pathctl.control.qp`), the same kind of velocity-level QP with
joint bounds as pink's and mink's differential IK, here with the task as an equality: the
guidance point (and the tool, in a pose task) moves exactly as eq. (41) asks, so the closed loop
ė = −K_k e is unchanged, and only the null-space motion yields. When no joint velocity within
the bounds gives J q̇_n, the joint velocity within them that comes closest (min ‖J (q̇ − q̇_n)‖²
+ ε ‖q̇ − q̇_n‖², continuous with the exact solution where that exists) is returned with its
shortfall ‖J (q̇ − q̇_n)‖ / ‖J q̇_n‖, and the limiter of :mod:`pathctl.control.time_scaling` slows the
pace until the shortfall is gone (the bounds hold at α = 0 inside the limits).

The dynamic law needs q̈_ref = d/dt q̇_ref. With the active set A (joints held at a bound b_A) and
the free joints F, the QP's solution is, in closed form,

    q̇_A = b_A,    q̇_F = q̇_nF + J_F⁺ J_A (q̇_nA − b_A),    J_F⁺ = J_Fᵀ (J_F J_Fᵀ)⁻¹,

whose derivative at a fixed active set is exact:

    q̈_F = q̈_nF + (d/dt J_F⁺) J_A d + J_F⁺ (J̇_A d + J_A ḋ),   d = q̇_nA − b_A,
    d/dt J_F⁺ = (J̇_Fᵀ − J_F⁺ (J̇_F J_Fᵀ + J_F J̇_Fᵀ)) (J_F J_Fᵀ)⁻¹,   q̈_A = ḃ_A.

A stacked task (a pose or axis task: the path task's :data:`PRIMARY_ROWS` rows of J first, the
tool task's after them) whose rows cannot all be kept within the bounds lets the tool task yield
first: the QP is solved again with the path task's rows as the equality and the tool task's as
the objective,

    min ½ ‖J_o (q̇ − q̇_n)‖² + ½ ε ‖q̇ − q̇_n‖²   subject to   J_p q̇ = J_p q̇_n,   lo <= q̇ <= hi,

so the guidance point still moves exactly as eq. (41) asks (no shortfall: the pace does not
yield) and the tool's rotation error grows only as far as the bounds force it; its rate comes
from the same problem's KKT system at the active set. Only when the path task's rows alone cannot
be kept does the closest joint velocity to the whole task come back with its shortfall.

The solver finds A; the closed form then gives the solution (polished) and its rate. Where the
free joints barely span the task (σ_min(J_F) < 0.1 σ_min(J)) that rate grows without bound (a
panda's joints 2, 4, 6 nearly parallel gave q̈_ref ≈ 500 rad/s²): the redundancy counts as
exhausted there, the shortfall is 1, and the pace yields as when the QP is infeasible.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import numpy as np

from pathctl.control.constraints import Rows
from pathctl.control.qp import QP, solve_qp
from pathctl.paths import FloatArray

#: Weight of the distance to q̇_n when the task cannot be met within the bounds (dimensionless).
EPSILON = 1e-6

#: The redundancy counts as exhausted when the free joints' J_F has a smallest singular value
#: under this fraction of J's: q̈_ref grows as its inverse there (dimensionless).
CONDITION = 0.1

#: The path task's rows, first in a stacked task's J (the guidance point's velocity); the rows
#: after them (a pose or axis task's) yield first when the bounds cannot keep them all.
PRIMARY_ROWS = 3

#: The proximal weight that makes :meth:`BoundedRedundancy.largest_scale`'s LP a strictly convex
#: QP for DAQP (dimensionless against the unit weight on α).
LP_WEIGHT = 1e-9

#: A joint counts as held at a bound within this distance of it (rad/s or m/s).
ACTIVE_TOL = 1e-9


class VelocityBounds(Protocol):
    """Joint velocity bounds at a joint state, and their time derivatives along q̇."""

    def velocity_within(self, x: FloatArray, qd: FloatArray) -> bool:
        """Whether the joint velocity qd (nv) is within the bounds at x (a fast check)."""

    def velocity_bounds(
        self, x: FloatArray, qdot: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(lo, hi, d/dt lo, d/dt hi) of q̇_ref (nv each) at the tangent coordinates x moving at
        q̇."""


class Projection(Protocol):
    """What the kinematic level calls to bound a redundant arm's null-space motion."""

    def project(
        self,
        x: FloatArray,
        qdot: FloatArray,
        J: FloatArray,
        Jdot: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
    ) -> tuple[FloatArray, FloatArray, float]:
        """(q̇_ref, q̈_ref, shortfall) within the bounds, the task J q̇_n kept."""


class BoundedRedundancy:
    """Projects a redundant arm's q̇_n (and its rate) onto the joint velocity bounds of
    ``bounds`` and an evaluation's linear rows G q̇ <= h (the collision damper's
    :class:`~pathctl.control.constraints.Rows`), with the task velocity J q̇_n kept (see the
    module's docstring)."""

    def __init__(self, bounds: VelocityBounds) -> None:
        self.bounds = bounds
        #: the last projection's nominal q̇_n, and its problem (J, lo, hi, rows) once the
        #: nominal broke a bound: what :meth:`largest_scale` reads
        self.nominal: FloatArray | None = None
        self.problem: tuple[FloatArray, FloatArray, FloatArray, Rows | None] | None = None
        self.solves = 0  #: QPs solved (the nominal was outside the bounds)
        self._smallest_of: tuple[FloatArray, float] | None = None
        self._bounds_of: (
            tuple[bytes, Ahead | None, tuple[FloatArray, FloatArray, FloatArray, FloatArray]] | None
        ) = None

    def project(
        self,
        x: FloatArray,
        qdot: FloatArray,
        J: FloatArray,
        Jdot: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
    ) -> tuple[FloatArray, FloatArray, float]:
        """:meth:`project_within` without extra rows."""
        return self.project_within(None, x, qdot, (J, Jdot), (qd, qdd))

    def with_rows(self, rows: Rows | None, ahead: Ahead | None = None) -> RowsProjection:
        """This projection with an evaluation's ``rows`` (G q̇ <= h, ḣ = rate q̇) kept as well,
        and the bounds tightened by ``ahead`` (the look-ahead from the last step)."""
        return RowsProjection(self, rows, ahead)

    def project_within(
        self,
        rows: Rows | None,
        x: FloatArray,
        qdot: FloatArray,
        jacobian: tuple[FloatArray, FloatArray],
        nominal: tuple[FloatArray, FloatArray],
        ahead: Ahead | None = None,
    ) -> tuple[FloatArray, FloatArray, float]:
        """(q̇_ref, q̈_ref, shortfall) from ``nominal`` = (q̇_n, q̈_n): within the bounds at
        (x, q̇) (tightened by ``ahead``: :meth:`state_bounds`) and ``rows`` with J q̇_ref = J q̇_n
        (``jacobian`` = (J, J̇)) and shortfall 0; (q̇_n, q̈_n, 0) when they are within already;
        or the closest within the bounds and its shortfall when no q̇_ref keeps the task (1 when
        the redundancy is exhausted: see the module's docstring)."""
        J, Jdot = jacobian
        qd, qdd = nominal
        self.nominal = qd
        n, m = qd.size, J.shape[0]
        if rows is None:
            G, h, H = np.zeros((0, n)), np.zeros(0), None
        else:
            G, h, H = rows.G, rows.h, rows.rate
        rows_ok = not len(h) or bool(np.all(G @ qd <= h + ACTIVE_TOL))
        if rows_ok and self.bounds.velocity_within(x, qd) and (ahead is None or ahead.within(qd)):
            return qd, qdd, 0.0
        lo, hi, lo_dot, hi_dot = self.state_bounds(x, qdot, ahead)
        self.problem = (J, lo, hi, rows)
        if m >= n or np.any(lo > hi):
            return qd, qdd, 0.0
        self.solves += 1
        # solved cold: warm-started from the last solve (pathctl.control.qp.Workspace), DAQP's
        # answers at a bound differ within its tolerance, the held joints read off them change,
        # and bravo7's circle went 15 -> 52 mm off its path
        y = solve_qp(QP(np.eye(n), -qd, (J, J @ qd), (G, h), (lo, hi)))
        if y is None and m > PRIMARY_ROWS:
            yielded = self._tool_yields(rows, (J, Jdot), qdot, qd, qdd, (lo, hi, lo_dot, hi_dot))
            if yielded is not None:
                return yielded
        if y is None:
            return self._closest(J, qd, qdd, lo, hi, rows)
        at_hi = y >= hi - ACTIVE_TOL
        at_lo = (y <= lo + ACTIVE_TOL) & ~at_hi
        held = at_hi | at_lo
        active = G @ y >= h - ACTIVE_TOL
        # the constraints held with equality besides the task: joints at a bound, damper rows
        B = np.vstack([np.eye(n)[held], G[active]])
        if len(B) + m > n:
            return y, qdd, 0.0
        b = np.concatenate([np.where(at_hi, hi, lo)[held], h[active]])
        rate = H[active] @ qdot if H is not None else np.zeros(0)
        B_dot = np.zeros_like(B)  # joint bounds stand still; a damper row turns as the arm moves
        if rows is not None and rows.turn is not None and np.any(active):
            B_dot[int(held.sum()) :] = rows.turn(qdot)[active]
        b_dot = np.concatenate([np.where(at_hi, hi_dot, lo_dot)[held], rate])
        if not self._spans(J, held, B, bool(active.any())):  # exhausted (the module's docstring)
            return y, qdd, 1.0
        try:
            out, out_dot = self._closed_form((J, Jdot), (B, B_dot), b, b_dot, qd, qdd)
        except np.linalg.LinAlgError:  # singular within rounding past the check: exhausted
            return y, qdd, 1.0
        if np.any(out > hi + 1e-7 * (1 + np.abs(hi))) or np.any(out < lo - 1e-7 * (1 + np.abs(lo))):
            return y, qdd, 0.0  # the solver's active set was off: its solution, the nominal rate
        return out, out_dot, 0.0

    def _spans(self, J: FloatArray, held: np.ndarray, B: FloatArray, rows: bool) -> bool:
        """Whether the directions the held constraints B leave free span the task J well: the
        task's room in B's null space, λ_min(J N Jᵀ), at least :data:`CONDITION`² of λ_min(J Jᵀ)
        (N the free joints' diagonal where B holds joints only, J N Jᵀ = J_F J_Fᵀ; ``rows``:
        B also holds damper rows). Where it does not, the active set's rate grows without bound
        and its KKT system nears singular."""
        if rows:
            N = np.eye(J.shape[1]) - np.linalg.pinv(B) @ B
            room = J @ N @ J.T
        else:
            free = J[:, ~held]
            room = free @ free.T
        smallest = self._smallest(J)
        return smallest > 0.0 and bool(np.linalg.eigvalsh(room)[0] >= CONDITION**2 * smallest)

    def _smallest(self, J: FloatArray) -> float:
        """The smallest eigenvalue of J Jᵀ, kept for the next call with the same (read-only) J:
        a step's several α share the state's Jacobian."""
        kept = self._smallest_of
        if kept is not None and kept[0] is J:
            return kept[1]
        value = float(np.linalg.eigvalsh(J @ J.T)[0])
        if not J.flags.writeable:
            self._smallest_of = (J, value)
        return value

    def state_bounds(
        self, x: FloatArray, qdot: FloatArray, ahead: Ahead | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(lo, hi, d/dt lo, d/dt hi) of the joint velocity at the state (x, q̇), tightened by
        ``ahead``: the same at every α of one step, so kept for the next call at that state."""
        key = x.tobytes() + qdot.tobytes()
        kept = self._bounds_of
        if kept is not None and kept[0] == key and kept[1] is ahead:
            return kept[2]
        bounds = self.bounds.velocity_bounds(x, qdot)
        bounds = bounds if ahead is None else ahead.tighten(bounds)
        self._bounds_of = (key, ahead, bounds)
        return bounds

    def largest_scale(self, low: FloatArray, high: FloatArray, alpha_max: float) -> float | None:
        """The largest α in [0, α_max] at which the last problem's bounds can keep the path task.

        A joint velocity within the bounds (and rows) must keep it, the nominal being affine in
        α: q̇_n(α) = ``low`` + α (``high`` − ``low``)/α_max (the nominals at 0 and α_max). One LP
        in (q̇, α):

            max α   subject to   J_p q̇ − α J_p d = J_p q̇_n(0),   lo <= q̇ <= hi,   G q̇ <= h,

        d = (high − low)/α_max, J_p the path task's rows (a tool task's yield first), solved as
        DAQP's QP with a proximal weight of 1e-9 (the maximiser of α is unchanged by it). None
        when even α = 0 is infeasible or nothing was recorded."""
        if self.problem is None:
            return None
        J, lo, hi, rows = self.problem
        Jp = J[:PRIMARY_ROWS]
        n = low.size
        slope = Jp @ ((high - low) / alpha_max)
        A = np.hstack([Jp, -slope[:, None]])
        P = LP_WEIGHT * np.eye(n + 1)
        q = np.zeros(n + 1)
        q[-1] = -1.0
        damper = None
        if rows is not None and len(rows.h):
            damper = (np.hstack([rows.G, np.zeros((len(rows.h), 1))]), rows.h)
        box = (np.append(lo, 0.0), np.append(hi, alpha_max))
        y = solve_qp(QP(P, q, (A, Jp @ low), damper, box))
        return None if y is None else float(min(max(y[-1], 0.0), alpha_max))

    @staticmethod
    def _closed_form(
        task: tuple[FloatArray, FloatArray],
        held: tuple[FloatArray, FloatArray],
        b: FloatArray,
        b_dot: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """The QP's solution at its active set and its rate: the least change of q̇_n that meets
        C y = c, C = [J; B], c = [J q̇_n; b], is y = q̇_n − Cᵀ K r with K = (C Cᵀ)⁻¹ and r = C q̇_n − c;
        its derivative, with Ċ = [J̇; Ḃ] (``task`` = (J, J̇), ``held`` = (B, Ḃ): Ḃ is 0 on joint
        bounds, Ġ on damper rows), is
        ẏ = q̈_n − Ċᵀ K r − Cᵀ K̇ r − Cᵀ K ṙ, K̇ = −K (Ċ Cᵀ + C Ċᵀ) K, ṙ = Ċ q̇_n + C q̈_n − ċ."""
        J, Jdot = task
        B, B_dot = held
        m = J.shape[0]
        C = np.vstack([J, B])
        Cd = np.vstack([Jdot, B_dot])
        r = np.concatenate([np.zeros(m), B @ qd - b])
        r_dot = np.concatenate([np.zeros(m), B_dot @ qd + B @ qdd - b_dot])
        K = np.linalg.inv(C @ C.T)
        K_dot = -K @ (Cd @ C.T + C @ Cd.T) @ K
        Kr = K @ r
        y = qd - C.T @ Kr
        y_dot = qdd - Cd.T @ Kr - C.T @ (K_dot @ r) - C.T @ (K @ r_dot)
        return y, y_dot

    def _tool_yields(
        self,
        rows: Rows | None,
        task: tuple[FloatArray, FloatArray],
        qdot: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        bounds: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    ) -> tuple[FloatArray, FloatArray, float] | None:
        """The tool task yields to the path task (see the module's docstring): the joint velocity
        within the bounds that keeps the path task's rows exactly and comes closest to the tool
        task's, and its rate at the active set; None when the path task alone cannot be kept."""
        J, Jdot = task
        lo, hi, lo_dot, hi_dot = bounds
        n = qd.size
        Jp, Jo = J[:PRIMARY_ROWS], J[PRIMARY_ROWS:]
        P = Jo.T @ Jo + EPSILON * np.eye(n)
        G, h = (None, None) if rows is None or not len(rows.h) else (rows.G, rows.h)
        damper = None if rows is None or not len(rows.h) else (rows.G, rows.h)
        y = solve_qp(QP(P, -P @ qd, (Jp, Jp @ qd), damper, (lo, hi)))
        if y is None:
            return None
        at_hi = y >= hi - ACTIVE_TOL
        at_lo = (y <= lo + ACTIVE_TOL) & ~at_hi
        held = at_hi | at_lo
        B = np.eye(n)[held]
        b = np.where(at_hi, hi, lo)[held]
        b_dot = np.where(at_hi, hi_dot, lo_dot)[held]
        B_dot = np.zeros_like(B)
        if G is not None and rows is not None and h is not None:
            active = G @ y >= h - ACTIVE_TOL
            B = np.vstack([B, G[active]])
            b = np.concatenate([b, h[active]])
            rate = (
                rows.rate[active] @ qdot if rows.rate is not None else np.zeros(int(active.sum()))
            )
            b_dot = np.concatenate([b_dot, rate])
            turn = rows.turn(qdot)[active] if rows.turn is not None and active.any() else None
            B_dot = np.vstack(
                [B_dot, turn if turn is not None else np.zeros((int(active.sum()), n))]
            )
        if len(B) + PRIMARY_ROWS > n:
            return y, qdd, 0.0
        if not self._spans(Jp, held, B, len(B) > int(held.sum())):
            return y, qdd, 1.0  # the path task's rows barely spanned: exhausted, the pace yields
        Jod = Jdot[PRIMARY_ROWS:]
        metric = (P, Jod.T @ Jo + Jo.T @ Jod)
        try:
            out, out_dot = _weighted_closed_form(
                metric, (Jp, Jdot[:PRIMARY_ROWS]), (B, B_dot), b, b_dot, qd, qdd
            )
        except np.linalg.LinAlgError:  # singular within rounding past the check: exhausted
            return y, qdd, 1.0
        if np.any(out > hi + 1e-7 * (1 + np.abs(hi))) or np.any(out < lo - 1e-7 * (1 + np.abs(lo))):
            return y, qdd, 0.0  # the solver's active set was off: its solution, the nominal rate
        return out, out_dot, 0.0

    def _closest(
        self,
        J: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
        rows: Rows | None,
    ) -> tuple[FloatArray, FloatArray, float]:
        """The joint velocity within [lo, hi] (and the damper rows) closest to delivering J q̇_n,
        and its shortfall; the rate is the nominal one clipped (the limiter does not keep a
        command with a shortfall: it is only what a continuous run's lagging scale meets on the
        way)."""
        n = qd.size
        P = J.T @ J + EPSILON * np.eye(n)
        damper = None if rows is None else (rows.G, rows.h)
        found = solve_qp(QP(P, -P @ qd, None, damper, (lo, hi)))
        y = np.clip(qd, lo, hi) if found is None else found
        task = float(np.linalg.norm(J @ qd))
        gap = float(np.linalg.norm(J @ (y - qd)))
        return y, qdd, gap / task if task > 0 else 0.0


def _weighted_closed_form(
    metric: tuple[FloatArray, FloatArray],
    task: tuple[FloatArray, FloatArray],
    held: tuple[FloatArray, FloatArray],
    b: FloatArray,
    b_dot: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """The least change δ = y − q̇_n in the metric P that meets C y = c, and its rate.

    ``metric`` = (P, Ṗ); C = [J_p; B], c = [J_p q̇_n; b], ``task`` = (J_p, J̇_p), ``held`` =
    (B, Ḃ). The KKT system and its time derivative at the fixed active set give both:

        [P  Cᵀ] [δ]   [ 0]        [P  Cᵀ] [δ̇]     [Ṗ  Ċᵀ] [δ]   [ 0]
        [C  0 ] [λ] = [−r],       [C  0 ] [λ̇] = − [Ċ  0 ] [λ] + [−ṙ],

    r = C q̇_n − c = [0; B q̇_n − b], ṙ = [0; Ḃ q̇_n + B q̈_n − ḃ], y = q̇_n + δ, ẏ = q̈_n + δ̇.
    (The KKT form, not P⁻¹: the small regularisation of P makes P⁻¹ ill-conditioned.)"""
    P, P_dot = metric
    Jp, Jp_dot = task
    B, B_dot = held
    m, n = Jp.shape[0], qd.size
    C = np.vstack([Jp, B])
    Cd = np.vstack([Jp_dot, B_dot])
    k = C.shape[0]
    r = np.concatenate([np.zeros(m), B @ qd - b])
    r_dot = np.concatenate([np.zeros(m), B_dot @ qd + B @ qdd - b_dot])
    kkt = np.block([[P, C.T], [C, np.zeros((k, k))]])
    sol = np.linalg.solve(kkt, np.concatenate([np.zeros(n), -r]))
    delta, lam = sol[:n], sol[n:]
    rhs = -np.concatenate([P_dot @ delta + Cd.T @ lam, Cd @ delta + r_dot])
    delta_dot = np.linalg.solve(kkt, rhs)[:n]
    return qd + delta, qdd + delta_dot


class Ahead(NamedTuple):
    """The look-ahead the QP keeps in a stepped loop: ``row`` (a
    :class:`~pathctl.control.constraints.VelocityAhead`) from the ``previous`` step's q̇_ref,
    ``period`` s ago."""

    row: Any
    previous: FloatArray
    period: float

    def tighten(
        self, bounds: tuple[FloatArray, FloatArray, FloatArray, FloatArray]
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``bounds`` (lo, hi and their rates) with the look-ahead kept."""
        return self.row.tighten(bounds, self.previous, self.period)

    def within(self, qd: FloatArray) -> bool:
        """Whether ``qd`` keeps the look-ahead (a fast check)."""
        return bool(self.row.approach_within(qd, self.previous, self.period))


class RowsProjection(NamedTuple):
    """A :class:`BoundedRedundancy` with one evaluation's rows (and look-ahead): what the
    kinematic level calls."""

    redundancy: BoundedRedundancy
    rows: Rows | None
    ahead: Ahead | None = None

    def project(
        self,
        x: FloatArray,
        qdot: FloatArray,
        J: FloatArray,
        Jdot: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
    ) -> tuple[FloatArray, FloatArray, float]:
        """:meth:`BoundedRedundancy.project_within` with :attr:`rows` and :attr:`ahead`."""
        return self.redundancy.project_within(self.rows, x, qdot, (J, Jdot), (qd, qdd), self.ahead)
