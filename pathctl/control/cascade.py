"""One evaluation of the cascade at an instant: :class:`Cascade`.

The kinematic law (41) gives q̇_ref and q̈_ref; the dynamic law (42) or (51)-(52) gives u and d â/dt;
under the arm's limits (:mod:`pathctl.control.time_scaling`) the time scale α is chosen so that all
of them, and the collision damper's rows (:mod:`pathctl.control.constraints`), stay within bounds.
An evaluation reads no clock and keeps no state: it takes the joint state, the virtual object's s,
the estimates â and the desired motion (s_d, ṡ_d, s̈_d) at nominal pace, and returns what the
:class:`~pathctl.control.PathFollower` turns into a :class:`~pathctl.control.Command`. The follower
holds the states and the clocks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import pinocchio as pin

from pathctl.control.constraints import ArmGuard, CollisionDamper
from pathctl.control.constraints.joint_box import VelocityAhead
from pathctl.control.dynamic import DynamicController
from pathctl.control.kinematic import KinematicController, KinematicOutput
from pathctl.control.redundancy import Ahead, BoundedRedundancy
from pathctl.control.time_scaling import Limiter, Search
from pathctl.paths import FloatArray
from pathctl.robot.limits import JointLimits

#: The step in α of :meth:`Cascade.slope`'s difference (dimensionless).
SLOPE_STEP = 1e-3


class TimeScale(NamedTuple):
    """How an evaluation finds its time scale α (:mod:`pathctl.control.time_scaling`)."""

    #: the largest α allowed (a stepped loop's recovery, :class:`~pathctl.control.time_scaling
    #: .Recovery`)
    ceiling: float = 1.0
    #: α as a continuous integrator's state, which then follows the largest α the limits allow
    #: at the rate ``scale_dot`` (None: α is chosen afresh)
    state: float | None = None
    #: (α, s since) of a stepped loop's last command, whose change to this α q̈_ref then
    #: carries (:meth:`Cascade.slope`)
    last: tuple[float, float] | None = None
    #: the last command's q̇_ref, from which the redundancy's QP keeps its look-ahead (None:
    #: not kept)
    previous: FloatArray | None = None


class Evaluated(NamedTuple):
    """What one evaluation gives: the kinematic output, u (N·m or N), d â/dt, the time scale α
    used, what bound it ("" when nothing did) and α̇ (a continuous run's α lagging its target)."""

    kinematic: KinematicOutput
    u: FloatArray
    a_hat_dot: FloatArray
    scale: float = 1.0
    binding: str = ""
    scale_dot: float = 0.0
    #: the evaluations of the cascade this one took (the limiter's search, the slope in α)
    evaluations: int = 1


class Cascade:
    """The kinematic and dynamic laws on one arm, under ``limiter`` (None: no limits kept) and
    the collision damper of ``collisions`` (None: none); a redundant arm's null space is bounded
    by the QP of :mod:`pathctl.control.redundancy` when the limits ask for it."""

    def __init__(
        self,
        kinematic: KinematicController,
        dynamic: DynamicController,
        limiter: Limiter | None = None,
        collisions: Any = None,
        limits: JointLimits | None = None,
    ) -> None:
        self.kinematic, self.dynamic, self.limiter = kinematic, dynamic, limiter
        #: the last word on u: the arm's own ``limits`` (no margin), kept wherever the limiter
        #: keeps the references (None: not kept)
        self.guard: ArmGuard | None = None
        if limiter is not None and limits is not None:
            c = limiter.config
            self.guard = ArmGuard(kinematic.robot, limits, c.position_gain, c.settle)
        self.damper = CollisionDamper(collisions)
        robot = kinematic.robot
        #: the QP that keeps a redundant arm's null-space motion within the velocity bounds
        self.redundancy: BoundedRedundancy | None = None
        #: the QP's look-ahead: q̇_ref + H q̈_ref within the velocity limits, H the guard's
        #: horizon, so that the reference never asks the arm what the guard would then refuse
        self.ahead: VelocityAhead | None = None
        if limiter is not None and limiter.redundancy and robot.nv > 3:
            self.redundancy = BoundedRedundancy(limiter.velocity)
            self.ahead = VelocityAhead(limiter.limits, limiter.config.settle)
        self._model, self._neutral = robot.model, robot.neutral()

    def evaluate(
        self,
        q: FloatArray,
        v: FloatArray,
        s: float,
        a: FloatArray,
        desired: tuple[float, float, float],
        time_scale: TimeScale = TimeScale(),  # noqa: B008 (immutable)
    ) -> Evaluated:
        """The cascade at (q, v), the virtual object at s (m), estimates â and the desired motion
        at nominal pace, the time scale α found as ``time_scale`` says."""
        alpha_max, alpha, last, previous = time_scale
        limiter = self.limiter
        if limiter is None:
            kin = self.kinematic.evaluate(q, v, s, desired)
            return Evaluated(kin, *self.dynamic(q, v, kin.qdot_ref, kin.qddot_ref, a))
        s_d, v_d, a_d = desired
        x = pin.difference(self._model, self._neutral, q)
        # a continuous integrator (α a state) needs a smooth right-hand side: the QP's active-set
        # changes and the bisection are not (LSODA stalls), so there the limits are kept by the
        # time scale alone
        stepped = alpha is None
        rows = self.damper.rows(q)
        redundancy = None
        if stepped and self.redundancy is not None:
            ahead = None
            if self.ahead is not None and previous is not None and last is not None and last[1] > 0:
                ahead = Ahead(self.ahead, previous, last[1])
            redundancy = self.redundancy.with_rows(rows, ahead)

        def kinematic_at(alpha: float, beta: float = 1.0) -> KinematicOutput:
            desired_at = (s_d, alpha * v_d, alpha**2 * a_d)
            return self.kinematic.evaluate(q, v, s, desired_at, alpha, redundancy, beta)

        nominals: dict[float, FloatArray] = {}  # q̇_n at each α tried, for the QP's largest α

        def at(alpha: float, beta: float = 1.0) -> tuple[KinematicOutput, FloatArray, FloatArray]:
            k = kinematic_at(alpha, beta)
            if redundancy is not None and self.redundancy is not None:
                nominal = self.redundancy.nominal
                if nominal is not None:
                    nominals[alpha] = nominal
            return (k, *self.dynamic(q, v, k.qdot_ref, k.qddot_ref, a))

        def largest(top: float) -> float | None:
            if self.redundancy is None or 0.0 not in nominals or top not in nominals:
                return None
            return self.redundancy.largest_scale(nominals[0.0], nominals[top], top)

        search = Search(stepped, largest if redundancy is not None else None)
        scaled = limiter.scale(at, alpha_max, x, search, rows)
        scale, kin, u, a_dot, binding, kept = scaled[:6]
        evaluations = scaled.evaluations
        beta = 1.0
        if not kept and scale == 0.0 and binding.startswith("collision"):
            # even the standing pace breaks a collision row: the correction toward the path
            # would take the arm into the margin, so it yields too, by the same rule (the
            # largest β in [0, 1] within every limit, at α = 0)
            held = limiter.scale(lambda b: at(0.0, b), 1.0, x, Search(stepped), rows)
            beta, kin, u, a_dot = held.alpha, held.kinematic, held.u, held.a_hat_dot
        if alpha is None or alpha == scale:
            if last is not None and kept and last[1] > 0.0 and scale != last[0]:
                rate = (scale - last[0]) / last[1]
                # q̈_ref carries α's change as far as the acceleration and effort limits admit:
                # a cut (α 1 -> 0.6 within a step) asks a rate no arm has, and taken whole it
                # drove bravo7's joint 2 past its limit and the arm 14 mm off its circle
                extra = rate * self.slope(kinematic_at, kin, scale)
                evaluations += 1
                u_whole = self.dynamic(q, v, kin.qdot_ref, kin.qddot_ref + extra, a)[0]
                share = limiter.share_within(kin.qddot_ref, extra, u, u_whole - u)
                if share > 0.0:
                    kin.qddot_ref = kin.qddot_ref + share * extra
                    u, a_dot = self.dynamic(q, v, kin.qdot_ref, kin.qddot_ref, a)
            u, binding = self.kept(q, v, u, x, binding)
            return Evaluated(kin, u, a_dot, scale, binding, 0.0, evaluations)
        # a continuous run, α lagging its target
        alpha_dot = (scale - alpha) / limiter.settle
        kin = self.kinematic.evaluate(
            q, v, s, (s_d, alpha * v_d, alpha**2 * a_d), alpha, correction=beta
        )
        # q̈_ref gains α̇ ∂q̇_ref/∂α; without the QP q̇_ref is affine in α, a + α b, and b is
        # q̇_ref(1) − q̇_ref(0) exactly
        ends = [
            self.kinematic.evaluate(q, v, s, (s_d, k * v_d, k * a_d), k, correction=beta)
            for k in (0.0, 1.0)
        ]
        kin.qddot_ref = kin.qddot_ref + alpha_dot * (ends[1].qdot_ref - ends[0].qdot_ref)
        # u from the references before the clip keeps the task's direction while α catches up
        # (clipping first distorted a pose task: |e_o| at 6 s 4x larger); the clipped references
        # are what a velocity-level interface gets
        u, a_dot = self.dynamic(q, v, kin.qdot_ref, kin.qddot_ref, a)
        limiter.clip(kin, x, v)
        u, binding = self.kept(q, v, limiter.clip_effort(u), x, binding)
        return Evaluated(kin, u, a_dot, alpha, binding, alpha_dot)

    @staticmethod
    def slope(
        evaluate: Callable[[float], KinematicOutput], kin: KinematicOutput, alpha: float
    ) -> FloatArray:
        """∂q̇_ref/∂α at α (``kin`` the kinematic output there, ``evaluate`` the kinematic level
        at another α) by a one-sided difference of :data:`SLOPE_STEP`: exact where q̇_ref is
        affine in α (a + α b, the law without the QP), the active set's slope with it.

        A stepped loop chooses α afresh at each step; where a limit moves it, the reference
        q̇_ref(α(t)) changes by ∂q̇_ref/∂α Δα besides its change at a fixed α, and q̈_ref at a
        fixed α misses that term: the arm, tracking q̈_ref, then ran past the q̇_ref a binding
        row held (panda at 20x its pace: joint 1 at 0.998 of its limit against q̇_ref's 0.98,
        the arm guard then bending the path by 42 mm). With α̇ the backward difference of the
        last two steps' α, q̈_ref + α̇ ∂q̇_ref/∂α is the rate of the reference the arm gets."""
        step = SLOPE_STEP if alpha >= SLOPE_STEP else -SLOPE_STEP
        other = evaluate(alpha - step)
        return (kin.qdot_ref - other.qdot_ref) / step

    def kept(
        self, q: FloatArray, v: FloatArray, u: FloatArray, x: FloatArray, binding: str
    ) -> tuple[FloatArray, str]:
        """u through the :attr:`guard` (unchanged without one), and what bound: the limiter's
        binding, else what the guard changed."""
        if self.guard is None:
            return u, binding
        u, changed = self.guard(q, v, u, x)
        return u, binding or changed
