"""Closed-loop simulation in continuous time: eq. (10), M q̈ + C q̇ + D = u, with the cascade of a
:class:`~pathctl.control.PathFollower` evaluated at every right-hand side (its ``rates``).

The state is x = (δq, q̇, s, â): δq (nv) is the displacement from the start configuration q0, so
that q = q0 ⊕ δq is exact on the configuration manifold for revolute, continuous and prismatic
joints (kinova's continuous joints included); s is the virtual object's arc length, whose rate is
the formulation's law (eq. 30 or 18); â are the adaptive estimates (eq. 52). The plant's
acceleration comes from Pinocchio's articulated-body algorithm (:class:`~pathctl.sim.PinocchioPlant`).

Integration is adaptive (scipy's DOP853 by default, tolerances ``rtol``/``atol`` settable), step by
step, so that a run that fails (a non-finite value, the singularity margin under its threshold, a
kinematic singularity, s leaving the frame's span) stops cleanly and keeps everything recorded up to
that instant. Signals are recorded at ``output_rate`` Hz from the integrator's dense output. Steps
end on the path's breakpoints rather than straddle them (:class:`~pathctl.sim.seams.Seams`).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import pinocchio as pin
from scipy.integrate import DOP853, LSODA, RK45, Radau

from pathctl.config import POSITIVE, Choice, Config, Number, given, setting
from pathctl.control import Command, PathFollower
from pathctl.control.gains import velocity_loop_rate
from pathctl.exceptions import DivergedError, InvalidParameterError, PathctlError
from pathctl.interrupts import received
from pathctl.paths import FloatArray
from pathctl.sim.base import (
    RunConfig,
    RunInterrupted,
    SimulationStop,
    check_contact,
    check_joint_limits,
    check_limits,
    joins,
    record,
    run_info,
    start_of_run,
)
from pathctl.sim.lost import PathWatch
from pathctl.sim.plant import PinocchioPlant
from pathctl.sim.recorder import Recorder
from pathctl.sim.results import Results
from pathctl.sim.seams import Seams
from pathctl.sim.stall import StallWatch

METHODS = {"DOP853": DOP853, "RK45": RK45, "Radau": Radau, "LSODA": LSODA}


@dataclass(frozen=True)
class IntegratorConfig(Config):
    """How the continuous loop is integrated (:func:`simulate`)."""

    what = "the integrator"
    rtol: float = setting(
        1e-9,
        doc="relative tolerance of the integrator",
        check=Number(0, 1, open_lo=True, open_hi=True),
    )
    atol: float = setting(
        1e-11, unit="SI", doc="absolute tolerance of the integrator", check=POSITIVE
    )
    method: str = setting(
        "DOP853",
        doc=", ".join(METHODS) + " (an explicit one moves to LSODA when the loop is stiff)",
        check=Choice(tuple(METHODS)),
    )
    max_step: float | None = setting(
        None, unit="s", doc="the longest step of the integrator (default: no limit)", check=POSITIVE
    )
    stiff_rate: float | None = setting(
        5_000.0,
        unit="1/s",
        doc="right-hand sides per simulated second past which an explicit method moves to LSODA"
        " (none: never)",
        check=POSITIVE,
    )
    max_rate: float = setting(
        500_000.0,
        unit="1/s",
        doc="right-hand sides per simulated second past which LSODA moves to Radau, then stops",
        check=POSITIVE,
    )


def check_gains(follower: PathFollower, integrator: IntegratorConfig) -> None:
    """Refuse, before integrating, a loop faster than the integrator's work cap can follow: its
    fastest rate λ (the largest eigenvalue of K_k, or of M⁻¹ K_d at the start) against
    ``max_rate`` right-hand sides per simulated second (an implicit method still needs about one
    per 1/λ where the loop moves; ``Kk = 1e9`` once ran a minute, then failed in the
    integrator)."""
    kk = float(np.abs(np.linalg.eigvals(follower.kinematic.Kk)).max())
    Kd = follower.dynamic.damping
    lam = 0.0 if Kd is None else velocity_loop_rate(follower.robot, follower.reset_state[0], Kd)
    fastest, which = max((kk, "the kinematic gain Kk"), (lam, "Kd (the velocity loop, M⁻¹ Kd)"))
    if fastest > integrator.max_rate:
        raise InvalidParameterError(
            f"{which} makes the loop converge at {fastest:.3g} 1/s, faster than the integrator"
            f" can follow within max_rate = {integrator.max_rate:g} right-hand sides per second:"
            ' lower the gain (the paper\'s Kk is about 1 1/s; Kd = "auto" gives a bandwidth of'
            " 20 1/s)"
        )


class ContinuousLoop:
    """The right-hand side ẋ = f(t, x) of a follower on a Pinocchio plant, x = (δq, q̇, s, â, τ, α):
    τ is the pace's own clock (τ̇ = α), α the time scale the arm's limits allow, following its
    target with the time constant ``[limits] settle`` (:attr:`Command.scale_dot`; 0 without
    limits)."""

    def __init__(self, follower: PathFollower, plant: PinocchioPlant) -> None:
        self.follower = follower
        self.plant = plant
        self.robot = follower.robot
        self.q0 = follower.robot.normalize(plant.state()[1])

    def unpack(
        self, x: FloatArray
    ) -> tuple[FloatArray, FloatArray, float, FloatArray, float, float]:
        """(q, q̇, s, â, τ, α) from the integrator's state x (q as a displacement from the
        start)."""
        nv = self.robot.nv
        return (
            pin.integrate(self.robot.model, self.q0, x[:nv]),
            x[nv : 2 * nv],
            x[2 * nv],
            x[2 * nv + 1 : -2],
            x[-2],
            x[-1],
        )

    def pack(
        self,
        q: FloatArray,
        v: FloatArray,
        s: float,
        a_hat: FloatArray,
        tau: float = 0.0,
        scale: float = 1.0,
    ) -> FloatArray:
        """The integrator's state x of (q, q̇, s, â, τ, α), the inverse of :meth:`unpack`."""
        dq = self.robot.difference(self.q0, q)
        return np.concatenate([dq, v, [s], a_hat, [tau, scale]])

    def evaluate(self, t: float, x: FloatArray) -> tuple[FloatArray, Command]:
        """(ẋ, the command) at (t, x)."""
        q, v, s, a, tau, scale = self.unpack(x)
        cmd = self.follower.rates(t, q, v, s, a, tau, scale)
        qddot = self.plant.acceleration(q, v, cmd.u)
        rates = [cmd.sdot], cmd.a_hat_dot, [cmd.tau_dot, cmd.scale_dot]
        return np.concatenate([v, qddot, *rates]), cmd

    def rhs(self, t: float, x: FloatArray) -> FloatArray:
        """ẋ at (t, x) for the integrator; a controller error or a non-finite ẋ ends the run."""
        try:
            xdot = self.evaluate(t, x)[0]
        except PathctlError as exc:
            raise SimulationStop(f"at t = {t:.6g} s: {exc}") from exc
        if not np.all(np.isfinite(xdot)):
            raise SimulationStop(f"non-finite state derivative at t = {t:.6g} s (divergence)")
        return xdot

    def record(self, t: float, x: FloatArray) -> dict:
        """The recorded signals at (t, x): the cascade evaluated once (see :func:`record`); the
        command is kept as :attr:`last`."""
        q, v, s, a, tau, scale = self.unpack(x)
        self.last = self.follower.rates(t, q, v, s, a, tau, scale)
        return record(self.follower, q, v, self.last)

    def check_limits(self, t: float, x: FloatArray, margin_stop: float, mu_stop: float) -> None:
        """Stop if the margin or the manipulability at (t, x) is under its threshold; only the
        kinematic level is evaluated."""
        q, v, s, _, tau, _ = self.unpack(x)
        kin = self.follower.kinematics(t, q, v, s, tau)
        check_limits(t, kin.state.margin, kin.manipulability, margin_stop, mu_stop)


def simulate(
    follower: PathFollower,
    run: RunConfig | None = None,
    integrator: IntegratorConfig | None = None,
    *,
    progress: bool = False,
    meta: dict | None = None,
    **deprecated: Any,
) -> Results:
    """Integrate ``follower`` from its last reset (reset at its defaults if it has none) on a
    Pinocchio plant for ``run.duration`` seconds, recording at ``run.output_rate`` Hz, with the
    ``integrator``'s method and tolerances (defaults: :class:`RunConfig`,
    :class:`IntegratorConfig`). The follower's own states are left as the reset set them, so a
    second run from the same follower is the same run.

    The run stops early, keeping its record, when the singularity margin falls under
    ``margin_stop``, the manipulability under ``mu_stop``, or the closed loop fails; with
    ``joint_limits = "stop"`` also when q leaves the joint limits, and with ``collisions =
    "stop"`` when the arm touches itself or an obstacle (else they are flagged).

    Stiffness guard: when an explicit method (DOP853, RK45) spends more than ``stiff_rate``
    right-hand sides per simulated second over three stretches of 0.1 s in a row, the run goes on
    with LSODA (which switches to an implicit BDF method when the system is stiff) from that
    instant; the switch is in the metadata (``method_switch``) and the summary. ``None`` turns the
    guard off.

    Bounded work: when LSODA, too, uses more than ``max_rate`` right-hand sides per simulated second
    (past a floor of 20,000), the run goes on with Radau (fully implicit); when Radau does too, the
    run stops, keeping its record, with a message that names the likely cause (a gain far too high,
    or a diverging loop). It also stops after ``max_wall`` seconds of wall time. The record holds at
    most ``max_records`` instants (:class:`~pathctl.sim.results.Recorder` halves the recording rate
    when it would hold more).
    """
    run, integrator = (
        given(run, RunConfig, "run"),
        given(integrator, IntegratorConfig, "integrator"),
    )
    chosen = start_of_run(follower, deprecated, run, integrator)
    run, integrator = cast(RunConfig, chosen[0]), cast(IntegratorConfig, chosen[1])
    duration, max_wall = run.duration, run.max_wall
    margin_stop, mu_stop, joint_limits = run.margin_stop, run.mu_stop, run.joint_limits
    collisions = run.collisions
    rtol, atol, method = integrator.rtol, integrator.atol, integrator.method
    max_step = integrator.max_step
    follower.check_run(duration)
    check_gains(follower, integrator)
    # the idealized run: the plant is the laws' own model, the URDF's friction in it as far as
    # the dynamic law compensates it
    plant = PinocchioPlant(
        follower.robot, friction=getattr(follower.dynamic, "friction", None) is not None
    )
    plant.reset(*follower.reset_state)
    loop = ContinuousLoop(follower, plant)
    _, q, v = plant.state()
    alpha0 = follower.rates(0.0, q, v, follower.s, follower.a_hat, 0.0).scale  # α the start allows
    x0 = loop.pack(q, v, follower.s, follower.a_hat, 0.0, alpha0)
    t_out, thin = run.record_times()
    records = Recorder(run.max_records, thinned=thin)
    watch, lost = StallWatch(follower, run), PathWatch(follower, run)
    rec0 = loop.record(0.0, x0)
    records.append(rec0)
    k = 1
    status, reason = "completed", ""
    wall = time.perf_counter()
    bar = _progress(duration, progress)

    def start(cls, t: float, x: FloatArray):
        """An integrator of ``cls`` from (t, x) to the run's end, at the run's tolerances."""
        longest = math.inf if max_step is None else max_step
        return cls(loop.rhs, t, x, duration, rtol=rtol, atol=atol, max_step=longest)

    solver = start(METHODS[method], 0.0, x0)
    stiff_rate = integrator.stiff_rate if method in ("DOP853", "RK45") else None
    guard = StiffnessGuard(stiff_rate, integrator.max_rate)
    nfev = 0
    rough, smooth = joins(follower)
    seams = Seams(rough, 2 * follower.robot.nv, reach=atol, smooth=smooth)
    try:
        check_joint_limits(follower, 0.0, rec0["q"], joint_limits, rec0["qdot"], rec0["u"])
        check_contact(follower, 0.0, rec0["q"], collisions)
        while solver.status == "running":
            t_prev = solver.t
            if max_wall is not None and time.perf_counter() - wall > max_wall:
                raise SimulationStop(
                    f"at t = {solver.t:.6g} s the run reached max_wall = {max_wall:g} s of wall time"
                    f" ({nfev + solver.nfev} right-hand sides); {guard.hint}"
                )
            over_budget = guard.over_budget(solver.t, nfev + solver.nfev)
            if over_budget and guard.switched is not None and not guard.escalated:
                # LSODA can linger in its non-stiff mode on an extreme transient: go fully implicit
                guard.escalate(solver.t, nfev + solver.nfev)
                nfev += solver.nfev
                solver = start(Radau, solver.t, solver.y)
            elif over_budget:
                guard.stop(solver.t, nfev + solver.nfev)
            if guard.is_stiff(solver.t, nfev + solver.nfev):
                nfev += solver.nfev
                solver = start(LSODA, solver.t, solver.y)
            seams.aim(solver, duration)
            msg = solver.step()
            restart = seams.release(solver, duration)
            if solver.status == "failed":
                raise SimulationStop(f"the integrator failed at t = {solver.t:.6g} s: {msg}")
            first = j = k
            while j < len(t_out) and t_out[j] <= solver.t + 1e-12:
                j += 1
            states = solver.dense_output()(t_out[first:j]) if j > first else solver.y[:, None]
            while k < j:
                rec = loop.record(float(t_out[k]), states[:, k - first])
                records.append(rec, force=k == len(t_out) - 1)
                k += 1
                follower.check_runaway(rec["t"], float(rec["s"]), float(rec["sdot"]))
                watch.update(
                    rec["t"], float(rec["s"]), float(rec["scale"]), loop.last.binding, rec["q"]
                )
                lost.update(rec["t"], float(rec["s"]), rec["d"], last=k == len(t_out))
                check_limits(rec["t"], rec["margin"], rec["manipulability"], margin_stop, mu_stop)
                check_joint_limits(
                    follower, rec["t"], rec["q"], joint_limits, rec["qdot"], rec["u"]
                )
                check_contact(follower, rec["t"], rec["q"], collisions)
            loop.check_limits(solver.t, solver.y, margin_stop, mu_stop)
            if restart is not None:  # on the far side of a breakpoint: the method starts afresh
                nfev += solver.nfev
                solver = start(type(solver), solver.t, restart)
            if bar is not None:
                bar.update(solver.t - t_prev)
    except KeyboardInterrupt:
        received()  # the run stops here, with its record
        status, reason = "interrupted", f"interrupted at t = {solver.t:.6g} s"
    except (SimulationStop, DivergedError) as exc:
        status, reason = exc.status, str(exc)
        last = records.last
        if last is not None and last["t"] < solver.t and np.all(np.isfinite(solver.y)):
            try:
                records.append(loop.record(solver.t, solver.y), force=True)
            except PathctlError:
                pass
    finally:
        if bar is not None:
            bar.close()
    info = run_info(
        follower,
        meta,
        status=status,
        reason=reason,
        wall_time=time.perf_counter() - wall,
        rhs_evaluations=int(nfev + solver.nfev),
        method=method
        if guard.switched is None
        else f"{method} -> LSODA" + (" -> Radau" if guard.escalated else ""),
        **({} if guard.switched is None else {"method_switch": guard.switched}),
        rtol=rtol,
        atol=atol,
        breakpoints_met=seams.crossed,
    )
    results = records.results(info)
    if status == "interrupted":
        raise RunInterrupted(results)
    return results


class StiffnessGuard:
    """Watches the integrator's work per simulated second, over stretches of ``window`` s or of
    ``count`` right-hand sides, whichever comes first (a loop stiff enough to take 10⁻⁹ s steps is
    noticed after ``count`` evaluations, not after 0.1 s)."""

    hint = (
        "a gain far too high (Kk, Kd, Gamma), a diverging loop, or a limit switching on and off at"
        ' its edge is the likely cause: lower the gains (Kd = "auto" suits the arm\'s inertia) or'
        ' run the digital controller ([simulation] loop = "sampled")'
    )

    def __init__(
        self, rate: float | None, max_rate: float, window: float = 0.1, count: int = 2000
    ) -> None:
        self.rate, self.max_rate, self.window, self.count = rate, max_rate, window, count
        self.t0, self.n0 = 0.0, 0
        self.budget_t0, self.budget_n0 = 0.0, 0
        self.window_t0, self.window_n0 = 0.0, 0
        self.escalated = False
        self.over, self.sustain = 0, 3
        self.switched: dict | None = None

    def is_stiff(self, t: float, nfev: int) -> bool:
        """True once, when an explicit method should hand over to LSODA."""
        if t - self.t0 < self.window and nfev - self.n0 < self.count:
            return False
        rate = (nfev - self.n0) / max(t - self.t0, 1e-300)
        self.t0, self.n0 = t, nfev
        # Sustained, not a spike: a path's corner (a jump in curvature) also shortens the steps
        # for a moment, and LSODA is no help there.
        self.over = self.over + 1 if self.rate is not None and rate > self.rate else 0
        if self.switched is None and self.over >= self.sustain:
            self.switched = {
                "t": float(t),
                "to": "LSODA",
                "rhs_per_second": float(rate),
                "why": f"{rate:.3g} right-hand sides per simulated second (> {self.rate:g}): stiff",
            }
            return True
        return False

    def over_budget(self, t: float, nfev: int, floor: int = 20_000, span: float = 1.0) -> bool:
        """Whether the work since the last escalation, or within the last ``span`` simulated
        seconds, exceeds ``max_rate`` right-hand sides per simulated second (past ``floor``): the
        total is then bounded by about 2 floor + max_rate x t, and an integrator stuck at one
        instant (a law switching back and forth there) is noticed after ``floor`` evaluations,
        not after max_rate x t."""
        if t - self.window_t0 >= span:
            self.window_t0, self.window_n0 = t, nfev
        for t0, n0 in ((self.budget_t0, self.budget_n0), (self.window_t0, self.window_n0)):
            n = nfev - n0
            if n > floor and n > self.max_rate * (t - t0):
                return True
        return False

    def escalate(self, t: float, nfev: int) -> None:
        """Record the hand-over from LSODA to Radau and start a fresh budget."""
        self.escalated = True
        if self.switched is not None:
            self.switched["then"] = {"t": float(t), "to": "Radau"}
        self.budget_t0, self.budget_n0 = t, nfev
        self.window_t0, self.window_n0 = t, nfev

    def stop(self, t: float, nfev: int) -> None:
        """End the run: the integrator spent its budget of right-hand sides at time t (s)."""
        raise SimulationStop(
            f"at t = {t:.6g} s the integrator had used {nfev} right-hand sides,"
            f" {nfev / max(t, 1e-300):.3g} per simulated second (cap {self.max_rate:g});"
            f" {self.hint}"
        )


class ProgressLines:
    """Progress as plain lines on stderr every ``every`` wall seconds, for logs and CI (where a
    bar, which redraws one line, is not readable): simulated time, share done, wall time."""

    def __init__(self, duration: float, every: float = 10.0, stream=None) -> None:
        self.duration, self.every = duration, every
        self.stream = sys.stderr if stream is None else stream
        self.t = 0.0
        self.start = self.last = time.monotonic()

    def update(self, dt: float) -> None:
        """Advance the bar by ``dt`` simulated seconds (redrawn at most every ``every`` s)."""
        self.t += dt
        now = time.monotonic()
        if now - self.last >= self.every:
            self.last = now
            print(
                f"simulating: t = {self.t:.3g} of {self.duration:.3g} s"
                f" ({100 * self.t / self.duration:.0f}%), {now - self.start:.0f} s wall",
                file=self.stream,
                flush=True,
            )

    def close(self) -> None:
        """Close the bar."""
        pass


def _progress(duration: float, enabled: bool):
    """A tqdm bar on a terminal, :class:`ProgressLines` elsewhere, or nothing."""
    if not enabled:
        return None
    if not sys.stderr.isatty():
        return ProgressLines(duration)
    from tqdm import tqdm

    return tqdm(
        total=duration,
        unit="s",
        desc="simulating",
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]",
    )
