"""The whole cascade as one component with its own states: :class:`PathFollower`.

A follower holds the kinematic controller (41), a dynamic controller (42) or (51)-(52), the pace,
and the states that the cascade integrates itself: the virtual object's arc length s (m), the
parameter estimates â (adaptive law) and the pace's clock. It is driven from outside, by whatever
owns the plant: pathctl's simulators, another physics engine, or a real arm.

- :meth:`PathFollower.reset` sets the start: q (and v), t, and s by the start rule (the orthogonal
  projection of p(q) on the path, the nearest point, or a number); â = a0.
- :meth:`PathFollower.step` takes the *measured* (t, q, v) of a sampled loop and returns a
  :class:`Command`. Between two calls the states advance by the rates computed at the earlier call,
  held over the interval (forward Euler, as a digital controller updates its states):
  s_k = s_(k-1) + (t_k - t_(k-1)) ṡ_(k-1), and likewise â. Off the path, s is then re-read as the
  projection of the measured guidance point (one Newton step), and the pace's acceleration is
  its mean over the coming period. The command is evaluated at the state predicted half a
  period ahead (``predict``, :mod:`pathctl.control.hold`), where a command held over the period
  equals the continuous law's mean: the error against the continuous loop is second order in
  the period.
- :meth:`PathFollower.rates` is the same evaluation at a given (s, â) without touching the states:
  the right-hand side for a continuous-time integrator, which integrates ṡ and d â/dt itself.

Torque-controlled arms take ``Command.u`` (N·m or N); velocity-controlled ones ``Command.qdot_ref``
(eq. 41), whose loop ė_ξ = -K_k e_ξ needs only that the arm's joint velocity follow it.

A singularity guard (``guard_margin`` > ``guard_stop`` >= 0) slows the pace's clock by
φ = smoothstep((margin - guard_stop) / (guard_margin - guard_stop)) ∈ [0, 1] as the margin to the
orthogonal singularity shrinks; the virtual object slows down instead of ṡ blowing up (stepped
loops only: φ is updated by :meth:`step`).

:meth:`PathFollower.from_config` assembles a follower from one :class:`~pathctl.control.assembly
.CascadeConfig` (the frame, the laws, the pace, the start rule and the limits, each a config):
what a scenario file gives, in Python.
"""

from __future__ import annotations

import math
import threading
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from pathctl.config import Config, Tagged
from pathctl.control.cascade import Cascade, TimeScale
from pathctl.control.command import Command, checked_params, checked_vector, finite_time, smoothstep
from pathctl.control.dynamic import DYNAMICS, DynamicController
from pathctl.control.follower_config import FollowerConfig, read_deprecated
from pathctl.control.hold import Hold
from pathctl.control.kinematic import (
    KinematicConfig,
    KinematicController,
    KinematicOutput,
)
from pathctl.control.pace import ConstantConfig, ConstantPace, Pace
from pathctl.control.redundancy import BoundedRedundancy
from pathctl.control.runaway import RunawayBound
from pathctl.control.start import (
    check_corners,
    check_run_on_path,
    check_start_clear,
    check_start_limits,
    check_start_margin,
    frame_span,
    search_window,
    start_arc_length,
)
from pathctl.control.time_scaling import limiter_for
from pathctl.exceptions import DivergedError, InvalidParameterError, PathctlError
from pathctl.frames import FRAMES, Frame, make_frame
from pathctl.paths import Curve, FloatArray
from pathctl.robot import Robot
from pathctl.robot.limits import JointLimits, LimitsConfig

if TYPE_CHECKING:
    from pathctl.control.assembly import CascadeConfig, FrameSource

#: The default of ``PathFollower(limits=...)``: the URDF's limits, kept by the loop.
DEFAULT_LIMITS = LimitsConfig()


class PathFollower:
    """The cascade of Section 4 for ``robot`` on ``path``, as a component with its own states.

    Args:
        robot: the arm (its guidance frame is the point that follows the path).
        path: the curve r(s), by arc length.
        frame: a :class:`~pathctl.frames.Frame` on ``path``, or a variant of
            :data:`~pathctl.frames.FRAMES` (a name, or ``FRAMES.choose(name, ...)`` with its
            settings), then built at each reset, initialised at the start s, its table covering
            ``config.horizon`` seconds of the pace.
        pace: s_d(t), a :class:`~pathctl.control.Pace` (default: the constant pace of eq. 58);
            moved along the path at each reset so that s_d(0) is the start s.
        dynamic: the dynamic law: a :class:`DynamicController`, or a kind of
            :data:`~pathctl.control.DYNAMICS` (a name, its config, or ``DYNAMICS.choose(name,
            ...)``; default "computed-torque") built here on ``robot``.
        config: the follower's own settings (:class:`FollowerConfig`: start rule, start checks,
            guard).
        kinematic: the kinematic law's settings (:class:`~pathctl.control.KinematicConfig`).
        limits: the arm's limits kept by the loop (:mod:`pathctl.control.time_scaling`): a
            :class:`~pathctl.robot.limits.LimitsConfig` (default: the URDF's, on), explicit
            :class:`~pathctl.robot.limits.JointLimits`, or None to ignore them.
        collisions: a :class:`~pathctl.robot.collision.Collisions` whose margin the loop keeps
            (with the limits: the damper's rows join them) and whose start is checked; or None.
        q0: the default start configuration (default: :meth:`~pathctl.robot.Robot.default_start`).
        a0: initial estimates â(0) (default zeros, or the adaptive law's ``a0``).

    The settings once given by keyword (``Kk=...``, ``start=...``) and ``frame_options`` are
    still read in this release, with a :class:`DeprecationWarning`.
    """

    def __init__(
        self,
        robot: Robot,
        path: Curve,
        frame: Frame | str | Tagged = FRAMES.default,
        *,
        pace: Pace | None = None,
        dynamic: DynamicController | str | Tagged | Config = DYNAMICS.default,
        config: FollowerConfig | None = None,
        kinematic: KinematicConfig | None = None,
        limits: LimitsConfig | JointLimits | None = DEFAULT_LIMITS,
        collisions: Any = None,
        q0: ArrayLike | None = None,
        a0: ArrayLike | None = None,
        **deprecated: Any,
    ) -> None:
        if not isinstance(path, Curve):
            raise InvalidParameterError(f"path must be a pathctl Curve, got {type(path).__name__}")
        pace = ConstantPace(ConstantConfig.sdot) if pace is None else pace
        if not isinstance(pace, Pace):
            raise InvalidParameterError(
                f"pace must be a Pace (callable at t, with span and starting_at), got"
                f" {type(pace).__name__}"
            )
        if deprecated:
            config, kinematic, dynamic, frame = read_deprecated(
                deprecated, config, kinematic, dynamic, frame
            )
        self.config = config = FollowerConfig() if config is None else config
        if not isinstance(config, FollowerConfig):
            raise InvalidParameterError(
                f"config must be a FollowerConfig, got {type(config).__name__}"
            )
        self.robot = robot
        self.path = path
        self.pace = pace
        self._q0 = robot.normalize(robot.default_start(collisions) if q0 is None else q0)
        self._variant: Tagged | None = None
        if not isinstance(frame, Frame):
            self._variant = FRAMES.choose(frame)
            # a first frame now, so that a wrong name or option fails here and not at reset
            s_hint = path.s_min if math.isfinite(path.s_min) else 0.0
            frame = make_frame(self._variant, path, span=frame_span(path, s_hint, pace, 1.0))
        elif frame.curve is not path:
            raise InvalidParameterError("the frame must be built on the follower's path")
        self.kinematic = KinematicController(robot, frame, config=kinematic or KinematicConfig())
        if not isinstance(dynamic, DynamicController):
            dynamic, law_a0 = DYNAMICS.build(DYNAMICS.choose(dynamic), robot, self._q0)
            a0 = law_a0 if a0 is None else a0
        if not isinstance(dynamic, DynamicController):
            raise InvalidParameterError(
                f"dynamic must be a DynamicController or one of {', '.join(DYNAMICS.names())},"
                f" got {type(dynamic).__name__}"
            )
        self.dynamic = dynamic
        if self.dynamic.robot is not robot:
            raise InvalidParameterError("the dynamic controller must be built on the same Robot")
        self.window = search_window(path, config.window)
        self.a0 = self._params(a0, "a0")
        #: what the pace's builder reported (a time-optimal pace's profile), when assembled
        self.pace_report: dict[str, Any] = {}
        self._ready = False
        self._busy = threading.Lock()
        self.limits, self._limiter = limiter_for(robot, limits)
        self.collisions = collisions
        #: the laws under the limits: one evaluation at an instant (:mod:`pathctl.control.cascade`)
        self.cascade = Cascade(self.kinematic, self.dynamic, self._limiter, collisions, self.limits)
        self._hold = Hold(robot)  #: the half-period prediction of a step (config.predict)

    @classmethod
    def from_config(
        cls,
        robot: Robot,
        path: Curve,
        config: CascadeConfig | None = None,
        *,
        q0: ArrayLike | None = None,
        v0: ArrayLike | None = None,
        collisions: Any = None,
        frames: FrameSource | None = None,
    ) -> PathFollower:
        """The follower a :class:`~pathctl.control.assembly.CascadeConfig` describes, reset at
        (q0, v0) (default: the neutral configuration, at rest): the start s by the start rule,
        the pace built from there, the frame initialised at s and covering ``horizon`` seconds
        of the pace, the dynamic law on ``robot``. ``frames`` (optional) builds the frame from
        (variant, s0, span): a cache shared between runs. What a scenario builds, in Python."""
        from pathctl.control.assembly import assemble

        return assemble(
            cls, robot, path, config, q0=q0, v0=v0, collisions=collisions, frames=frames
        )

    # -- readable state --------------------------------------------------------------------------

    @property
    def tau(self) -> float:
        """The pace's own clock (s) as :meth:`step` keeps it: the time since reset, slowed by the
        guard's φ and the limits' α."""
        return self._tau

    @property
    def limiting(self) -> bool:
        """Whether the loop keeps to :attr:`limits` (slowing the pace when one binds)."""
        return self._limiter is not None

    @property
    def q0(self) -> FloatArray:
        """The default start configuration (nq)."""
        return self._q0.copy()

    @property
    def redundancy(self) -> BoundedRedundancy | None:
        """The QP that keeps a redundant arm's null-space motion within the joint velocity bounds
        (:mod:`pathctl.control.redundancy`; stepped loops with limits), or None."""
        return self.cascade.redundancy

    @property
    def ready(self) -> bool:
        """Whether the follower has been reset (and so can step)."""
        return self._ready

    @property
    def frame(self) -> Frame:
        """The local frame along the path in use."""
        return self.kinematic.frame

    @property
    def formulation(self) -> str:
        """The kinematic controller's formulation, ``off-path``, ``on-path`` or ``non-orthogonal``."""
        return self.kinematic.formulation

    @property
    def n_params(self) -> int:
        """Number of parameter estimates â (0 unless the dynamic law is adaptive)."""
        return self.dynamic.n_params

    @property
    def s(self) -> float:
        """The virtual object's arc length now (m)."""
        self._require_reset()
        return self._s

    @property
    def a_hat(self) -> FloatArray:
        """The parameter estimates now."""
        self._require_reset()
        return self._a.copy()

    @property
    def t(self) -> float:
        """The time of the last reset or step (s)."""
        self._require_reset()
        return self._t

    @property
    def reset_state(self) -> tuple[FloatArray, FloatArray]:
        """(q, v) of the last reset: where a plant driven by this follower starts."""
        self._require_reset()
        return self._q_start.copy(), self._v_start.copy()

    @property
    def s0(self) -> float:
        """The start s of the last reset (m)."""
        self._require_reset()
        return self._s_start

    # -- the loop --------------------------------------------------------------------------------

    def reset(
        self,
        q: ArrayLike | None = None,
        v: ArrayLike | None = None,
        t: float = 0.0,
        s: float | None = None,
        a0: ArrayLike | None = None,
    ) -> PathFollower:
        """Start at configuration q (default :attr:`q0`), velocity v (default 0), time t (s).

        s (m) defaults to the start rule; â to ``a0``. The pace is moved so that s_d(t) = s. A start
        outside the joint limits, at a kinematic singularity or at the orthogonal singularity is
        refused.
        """
        self._enter()
        try:
            return self._reset(q, v, t, s, a0)
        finally:
            self._busy.release()

    def _reset(
        self,
        q: ArrayLike | None,
        v: ArrayLike | None,
        t: float,
        s: float | None,
        a0: ArrayLike | None,
    ) -> PathFollower:
        robot = self.robot
        q = self._q0 if q is None else checked_vector(q, robot.nq, "q")
        v = np.zeros(robot.nv) if v is None else checked_vector(v, robot.nv, "v")
        t = finite_time(t)
        check_start_limits(robot, q)
        check_start_clear(self.collisions, q)
        mu = robot.manipulability(q)
        if mu < self.config.mu_start:
            raise InvalidParameterError(
                f"the arm starts at a kinematic singularity: manipulability {mu:.3g} <"
                f" {self.config.mu_start:g} at q0 = {np.round(q, 6).tolist()}; start from another"
                " configuration"
            )
        p = robot.position(q)
        if s is None:
            s = self._start_s(p)
        elif not math.isfinite(s):
            raise InvalidParameterError(f"s must be a finite arc length (m), got {s!r}")
        s = float(self.path.check_s(float(s)))
        self._pace = self.pace.starting_at(s)
        frame = self.frame
        if self._variant is not None:
            span = frame_span(self.path, s, self._pace, self.config.horizon)
            frame = make_frame(self._variant, self.path, s0=s, span=span)
        check_start_margin(frame(s), p, self.kinematic.formulation, self.config.margin_start)
        #: |ṡ| beyond ``runaway`` times the pace's top speed ahead is a runaway
        self._runaway = RunawayBound(self._pace, self.config.horizon, self.config.runaway)
        stops = tuple(getattr(self._pace, "stops", ()))
        self.kinematic.plan = self.kinematic.planned(frame, stops, q, s)  # fixed until the next
        self._q_start, self._v_start = q.copy(), v.copy()
        self._t = self._t0 = float(t)
        self._s = self._s_start = s
        self._a = self.a0.copy() if a0 is None else self._params(a0, "a0")
        self._a_start = self._a.copy()
        self._checked: float | None = None  # the duration check_run passed since this reset
        self._tau, self._phi = 0.0, 1.0
        self._ahead = 0.0  # the coming sample period on the pace's clock (s): the last one's
        self._last: Command | None = None
        self._recovery = self._limiter.recovery_profile() if self._limiter is not None else None
        self._ready = True
        return self

    def restart(self) -> PathFollower:
        """Back to the state of the last :meth:`reset` (q, v, t, s, â, the pace's clock), without
        redoing its checks and builds: a second run from the same start."""
        self._enter()
        try:
            self._require_reset()
            self._t, self._s = self._t0, self._s_start
            self._a = self._a_start.copy()
            self._tau, self._phi, self._ahead = 0.0, 1.0, 0.0
            self._last = None
            self._recovery = self._limiter.recovery_profile() if self._limiter is not None else None
            return self
        finally:
            self._busy.release()

    def step(self, t: float, q: ArrayLike, v: ArrayLike) -> Command:
        """The command for the measured joint state (q: nq, on the configuration manifold; v: nv)
        at time t (s, never before the previous call's). s and â first advance from the previous
        call's t by the rates computed there (held over the interval); in the off-path
        formulation s is then re-read as the projection of the measured guidance point
        (:meth:`KinematicController.projected`), and the pace's acceleration is its mean over a
        period as long as the last one (:meth:`_desired`): the command a torque held until the
        next call should be."""
        self._enter()
        try:
            return self._step(finite_time(t), q, v)
        finally:
            self._busy.release()

    def _step(self, t: float, q: ArrayLike, v: ArrayLike) -> Command:
        self._require_reset()
        dt = t - self._t
        if not dt >= 0.0:
            raise InvalidParameterError(
                f"step at t = {t!r} s comes before the previous call's t = {self._t:.9g} s: time"
                " must not go backwards (reset to start again)"
            )
        q = checked_vector(q, self.robot.nq, "q")
        v = checked_vector(v, self.robot.nv, "v")
        last = self._last
        if last is not None and dt > 0.0:
            self._s += dt * last.sdot
            if last.a_hat_dot.size:
                self._a = self._a + dt * last.a_hat_dot
            self._tau += dt * self._phi * last.scale
        self._t, alpha_max = t, 1.0
        if self._recovery is not None and last is not None:
            alpha_max = self._recovery.ceiling(dt)
        guard = self.config
        clocked = guard.guard_margin or self._limiter is not None
        tau = self._tau if clocked else None  # the pace's own clock, slowed by φ and α
        if dt > 0.0:  # the coming sample period, on the pace's clock: the last one's
            self._ahead = dt * (self._phi * last.scale if last is not None and clocked else 1.0)
        desired = self._desired(t, tau, self._ahead)
        s = self._s
        if last is None:  # the first measurement: the hold's start
            self._hold.reset(v)
        if last is not None and dt > 0.0:  # s advanced: re-read where the arm now is
            s = self._s = self.kinematic.projected(q, s, desired[0])
            if guard.predict:  # at the middle of the period the command is held over
                q, v = self._hold.midpoint(q, v, dt)
                mid = None if tau is None else tau + 0.5 * self._ahead
                s_d, v_d, _ = self._desired(t + 0.5 * dt, mid)
                desired = (s_d, v_d, desired[2])  # s̈_d: still the period's mean
                s = self.kinematic.projected(q, s + 0.5 * dt * last.sdot, s_d)
        held, previous = ((last.scale, dt), last.qdot_ref) if last is not None else (None, None)
        time_scale = TimeScale(alpha_max, None, held, previous)
        cmd = self._evaluate(t, q, v, s, self._a, desired, time_scale)
        if guard.guard_margin:
            span = guard.guard_margin - guard.guard_stop
            self._phi = smoothstep((cmd.margin - guard.guard_stop) / span)
        if self._recovery is not None:
            self._recovery.commit(cmd.scale)
        self.check_runaway(cmd.t, cmd.s, cmd.sdot)
        self._last = cmd
        return cmd

    def check_runaway(self, t: float, s: float, sdot: float) -> None:
        """Raise :class:`~pathctl.exceptions.DivergedError` when ṡ (m/s) at (t, s) is beyond what
        the pace allows (``runaway`` times its top speed): the loop has diverged, and the virtual
        object would run off along the path. :meth:`step` checks every command; a continuous
        integrator checks the instants it records (its trial stages may stray)."""
        self._runaway.check(t, s, sdot)

    def rates(
        self,
        t: float,
        q: ArrayLike,
        v: ArrayLike,
        s: float,
        a_hat: ArrayLike | None = None,
        tau: float | None = None,
        scale: float | None = None,
    ) -> Command:
        """The command at (t, q, v) with the virtual object at s (m) and estimates â, leaving the
        follower's states alone: ``sdot``, ``a_hat_dot`` and ``tau_dot`` are the rates a
        continuous-time integrator integrates. The pace is read at ``tau`` (s), the pace's own
        clock, which the limits slow (τ̇ = :attr:`Command.tau_dot`); without it, at t counted
        from the reset. ``scale``: the time scale α as a state of the integrator, which then
        follows the largest α the limits allow at the rate :attr:`Command.scale_dot` (time
        constant ``[limits] settle``), the command at α clipped to the limits; without it α is
        chosen afresh at each call."""
        self._enter()
        try:
            self._require_reset()
            t = finite_time(t)
            q = checked_vector(q, self.robot.nq, "q")
            v = checked_vector(v, self.robot.nv, "v")
            a = self._a if a_hat is None else self._params(a_hat, "a_hat")
            if not isinstance(s, (int, float, np.floating, np.integer)) or not math.isfinite(s):
                raise InvalidParameterError(f"s must be a finite arc length (m), got {s!r}")
            if tau is not None and not math.isfinite(tau):
                raise InvalidParameterError(f"tau must be a finite time (s), got {tau!r}")
            return self._evaluate(
                t,
                q,
                v,
                float(s),
                a,
                self._desired(t, None if tau is None else float(tau)),
                TimeScale(state=None if scale is None else float(scale)),
            )
        finally:
            self._busy.release()

    def kinematics(
        self, t: float, q: FloatArray, v: FloatArray, s: float, tau: float | None = None
    ) -> KinematicOutput:
        """The kinematic level alone at (t, q, v, s), the pace read at ``tau`` as in
        :meth:`rates`, at the nominal time scale: q̇_ref, q̈_ref, the path state, μ (cheaper than
        :meth:`rates` when only the margins are needed)."""
        self._require_reset()
        return self.kinematic.evaluate(q, v, s, self._desired(t, tau))

    # -- internals -------------------------------------------------------------------------------

    def _evaluate(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        s: float,
        a: FloatArray,
        desired: tuple[float, float, float],
        time_scale: TimeScale = TimeScale(),  # noqa: B008 (immutable)
    ) -> Command:
        out = self.cascade.evaluate(q, v, s, a, desired, time_scale)
        kin, u, a_dot = out.kinematic, out.u, out.a_hat_dot
        if not math.isfinite(kin.sdot + sum(u.tolist()) + sum(a_dot.tolist())):
            raise DivergedError(
                f"the cascade gave a non-finite command at t = {t:.6g} s (s = {s:.6g} m): the loop"
                " diverged or met a singularity"
            )
        return Command(
            t=t,
            u=u,
            qdot_ref=kin.qdot_ref,
            qddot_ref=kin.qddot_ref,
            s=s,
            sdot=kin.sdot,
            e_xi=kin.e_xi,
            margin=kin.margin,
            a_hat=a,
            a_hat_dot=a_dot,
            guard=self._phi,
            e_o=kin.e_o,
            kinematic=kin,
            scale=out.scale,
            binding=out.binding,
            scale_dot=out.scale_dot,
            evaluations=out.evaluations,
        )

    def _desired(
        self, t: float, tau: float | None = None, ahead: float = 0.0
    ) -> tuple[float, float, float]:
        """(s_d, ṡ_d, s̈_d) at t: the pace at the time since reset, or on the pace's own clock τ
        (the guard's and the limits', given by a continuous integrator or kept by :meth:`step`).

        ``ahead`` > 0 (s, on the pace's clock: a digital loop's coming sample period h): s̈_d is
        the pace's mean acceleration over it, (ṡ_d(τ + h) − ṡ_d(τ)) / h, the one a torque held
        over the period must carry. The pace's s̈_d jumps (a time-optimal pace's switches, a stop
        at a corner) then fall where the samples do: read at τ alone, a jump inside a period
        left a velocity error of up to |Δs̈_d| h, which the kinematic gain then took seconds to
        remove (panda on its toppra pace at 1 kHz: 1.2 mm behind)."""
        if tau is None:
            tau = self._tau if self.config.guard_margin else t - self._t0
        s_d, v_d, a_d = self._pace(tau)
        if ahead > 0.0:
            a_d = (self._pace(tau + ahead)[1] - v_d) / ahead
        if not self.config.guard_margin:
            return s_d, v_d, a_d
        phi = self._phi
        return s_d, phi * v_d, phi * phi * a_d

    def _enter(self) -> None:
        """Take the follower for one call, or refuse: its state is one loop's, not shared."""
        if not self._busy.acquire(blocking=False):
            raise PathctlError(
                "this PathFollower is already computing a command in another thread: a follower"
                " holds one control loop's state; give each thread its own PathFollower"
            )

    def _require_reset(self) -> None:
        if not self._ready:
            raise PathctlError("the PathFollower has not been reset: call reset(q) before stepping")

    def _params(self, a: ArrayLike | None, name: str) -> FloatArray:
        return checked_params(a, self.dynamic.n_params, name)

    def check_run(self, duration: float) -> None:
        """Refuse a run of ``duration`` s (from the last reset) whose pace takes s_d off an open
        path or through a corner, saying when and what to do instead; call after :meth:`reset`.
        A run already checked since the last reset is not checked again."""
        self._require_reset()
        if self._checked == duration:
            return
        check_run_on_path(self._pace, self.path, self._s_start, duration)
        check_corners(self._pace, self.path, duration)
        self._checked = duration

    def _start_s(self, p: FloatArray) -> float:
        return start_arc_length(self.path, p, self.config.start, self.window)
