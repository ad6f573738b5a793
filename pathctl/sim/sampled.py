"""A digital controller in a non-ideal world: sampling, delay, noise, quantisation, saturation and a
plant that differs from the model.

At each sample t_k the :class:`~pathctl.control.PathFollower` steps on *measured* joint positions and
velocities (true values plus Gaussian noise, positions optionally quantised like an encoder); its
states (s, â) advance by its own rule (the rates of the previous sample held over the period). The
actuators apply u_(k − delay), saturated at the torque limits, held over the period (zero-order
hold), to a :class:`~pathctl.sim.Plant`: by default a :class:`~pathctl.sim.PinocchioPlant` whose
inertial parameters may be scaled by ``mass_factor`` against the controller's model, integrated by
classical Runge–Kutta substeps. The follower's singularity guard, if set, is recorded as ``guard``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from pathctl.config import (
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Config,
    Number,
    Vector,
    either,
    given,
    setting,
)
from pathctl.control import PathFollower
from pathctl.control.gains import velocity_loop_rate
from pathctl.exceptions import InvalidParameterError, PathctlError
from pathctl.interrupts import received
from pathctl.paths import FloatArray
from pathctl.sim.base import (
    RunConfig,
    RunInterrupted,
    SimulationStop,
    check_command,
    check_contact,
    check_joint_limits,
    record,
    run_info,
    start_of_run,
)
from pathctl.sim.lost import PathWatch
from pathctl.sim.plant import PinocchioPlant, Plant
from pathctl.sim.recorder import Recorder
from pathctl.sim.results import Results
from pathctl.sim.stall import StallWatch


@dataclass(frozen=True)
class NonIdeal(Config):
    """The non-ideal effects of a sampled run (SI units; zeros mean ideal)."""

    what = "the non-ideal effects"
    rate: float = setting(1000.0, unit="Hz", doc="control rate", check=POSITIVE)
    delay: int = setting(
        0,
        unit="samples",
        doc="delay between measurement and actuation",
        check=Number(0, integer=True),
    )
    noise_q: float = setting(
        0.0, unit="rad | m", doc="std of the position noise", check=NONNEGATIVE
    )
    noise_v: float = setting(
        0.0, unit="rad/s | m/s", doc="std of the velocity noise", check=NONNEGATIVE
    )
    encoder: float = setting(
        0.0, unit="rad | m", doc="position quantum (0: none)", check=NONNEGATIVE
    )
    torque_limit: Any = setting(
        None,
        unit="N·m | N",
        doc='saturation |u_i| <= limit_i: per joint, a fraction of the URDF\'s effort limits, or "urdf"',
        check=either(POSITIVE, Vector(), Choice(("urdf",))),
    )
    mass_factor: float = setting(
        1.0, doc="the plant's inertial parameters = factor x the model's", check=POSITIVE
    )
    seed: int = setting(0, doc="random seed of the noise", check=Number(0, integer=True))

    def limits(self, effort_limits: FloatArray) -> FloatArray | None:
        """The saturation per joint (N·m or N) on an arm with these URDF effort limits."""
        limit = self.torque_limit
        if limit is None:
            return None
        if limit == "urdf":
            return np.asarray(effort_limits, dtype=float)
        if isinstance(limit, list):
            out = np.asarray(limit, dtype=float)
            if out.shape != effort_limits.shape or np.any(out <= 0):
                raise InvalidParameterError(
                    f"torque_limit must hold {effort_limits.size} positive values, got {limit}"
                )
            return out
        return float(limit) * np.asarray(effort_limits, dtype=float)


class Sensors:
    """Measurement of the true joint state: Gaussian noise on q (on the manifold) and q̇, and an
    encoder quantum on q (for arms whose nq = nv)."""

    def __init__(self, follower: PathFollower, cfg: NonIdeal) -> None:
        self.robot = follower.robot
        self.cfg = cfg
        self.rng = np.random.default_rng(cfg.seed)
        self.quantise = cfg.encoder > 0 and self.robot.nq == self.robot.nv

    def __call__(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The measured (q, q̇): the plant's state through the encoder's quantization and the noise."""
        cfg, nv = self.cfg, self.robot.nv
        if cfg.noise_q:
            q = self.robot.integrate(q, self.rng.normal(0.0, cfg.noise_q, nv))
        if self.quantise:
            q = np.round(q / cfg.encoder) * cfg.encoder
        if cfg.noise_v:
            v = v + self.rng.normal(0.0, cfg.noise_v, nv)
        return q, v


def check_sampling(follower: PathFollower, rate: float) -> None:
    """Refuse a control rate too slow for the dynamic law's damping: the sampled velocity loop
    e_{k+1} = (I - T M⁻¹ K_d) e_k diverges when λ T > 2, λ the largest eigenvalue of M⁻¹ K_d at
    the start (:func:`~pathctl.control.gains.velocity_loop_rate`), T = 1 / rate."""
    T = 1.0 / rate
    kk = float(np.abs(np.linalg.eigvals(follower.kinematic.Kk)).max())
    if kk * T >= 2.0:
        raise InvalidParameterError(
            f"the digital controller is unstable at {rate:g} Hz: the kinematic gain Kk = {kk:.4g} 1/s"
            f" times the period T = {T:.3g} s is {kk * T:.3g} >= 2 (the sampled error e_(k+1) ="
            f" (1 - Kk T) e_k diverges); lower Kk under {2 / T:.4g} 1/s or raise the control rate"
        )
    Kd = follower.dynamic.damping
    if Kd is None:
        return
    lam = velocity_loop_rate(follower.robot, follower.reset_state[0], Kd)
    if lam * T >= 2.0:
        raise InvalidParameterError(
            f"the digital controller is unstable at {rate:g} Hz: Kd gives the velocity loop a rate"
            f" λ = {lam:.4g} 1/s (largest eigenvalue of M⁻¹ Kd at q0), and λ T = {lam * T:.3g} >= 2"
            f' for T = {T:.3g} s; lower Kd (Kd = "auto" with bandwidth < {2 / T:.4g} 1/s sets'
            f" K_d = bandwidth x M(q0)) or raise the control rate above {lam / 2:.4g} Hz"
        )


def simulate_sampled(
    follower: PathFollower,
    nonideal: NonIdeal | None = None,
    plant: Plant | None = None,
    run: RunConfig | None = None,
    *,
    meta: dict | None = None,
    **deprecated: Any,
) -> Results:
    """A run of ``follower`` from its last reset (reset at its defaults if it has none), stepped
    at ``nonideal.rate`` Hz under ``nonideal``'s effects (default: :class:`NonIdeal`, none but the
    sampling), on ``plant`` (default: Pinocchio's, scaled by ``nonideal.mass_factor``), for
    ``run.duration`` s (:class:`RunConfig`: its ``joint_limits`` "flag" the joints that leave their
    limits in the summary or "stop" the run there; ``collisions`` the same for contact). A plant
    that reports contact (MuJoCo's, ``contact_force``) has its largest contact force recorded. The
    follower steps from its reset's state, a second run as the first (:meth:`PathFollower
    .restart`)."""
    chosen = start_of_run(follower, deprecated, given(run, RunConfig, "run"))
    run = cast(RunConfig, chosen[0])
    duration, output_rate, max_wall = run.duration, run.output_rate, run.max_wall
    margin_stop, mu_stop = run.margin_stop, run.mu_stop
    joint_limits, collisions = run.joint_limits, run.collisions
    cfg = given(nonideal, NonIdeal, "nonideal")
    robot = follower.robot
    limit = cfg.limits(robot.effort_limits)
    if plant is None:
        plant = PinocchioPlant(robot, mass_factor=cfg.mass_factor)
    check_period = getattr(plant, "check_period", None)
    if check_period is not None:
        check_period(1.0 / cfg.rate)
    follower.check_run(duration)
    check_sampling(follower, cfg.rate)
    plant.reset(*follower.reset_state)
    sensors = Sensors(follower, cfg)
    contact_force = getattr(plant, "contact_force", None)
    T = 1.0 / cfg.rate
    n_samples = int(round(duration * cfg.rate))
    every = max(1, int(round(cfg.rate / output_rate)))
    records, status, reason = Recorder(run.max_records), "completed", ""
    watch, lost = StallWatch(follower, run), PathWatch(follower, run)
    queue: list[FloatArray] = []
    wall = time.perf_counter()
    try:
        for k in range(n_samples + 1):
            t = k * T
            _, q, v = plant.state()
            cmd = follower.step(t, *sensors(q, v))
            watch.update(t, cmd.s, cmd.scale * cmd.guard, cmd.binding, q)
            queue.append(cmd.u)
            applied = queue.pop(0) if len(queue) > cfg.delay else queue[0]
            if limit is not None:
                applied = np.clip(applied, -limit, limit)
            if k % every == 0 or k == n_samples:
                # the true state's signals, with what was commanded (the references the step
                # sent, the torque applied) and the guard's scale
                true = follower.rates(t, q, v, follower.s, cmd.a_hat, follower.tau)
                sent = true._replace(qdot_ref=cmd.qdot_ref.copy(), qddot_ref=cmd.qddot_ref.copy())
                rec = record(follower, q, v, sent)  # V's velocity error against what was sent
                rec["u"] = applied.copy()
                rec["guard"] = cmd.guard
                rec["scale"] = cmd.scale
                if contact_force is not None:
                    rec["contact_force"] = contact_force()
                records.append(rec, force=k == n_samples)
                lost.update(t, float(rec["s"]), rec["d"], last=k == n_samples)
                check_command(true, margin_stop, mu_stop)
                check_joint_limits(follower, t, q, joint_limits, v, applied)
                check_contact(follower, t, q, collisions)
            if k == n_samples:
                break
            if max_wall is not None and time.perf_counter() - wall > max_wall:
                raise SimulationStop(f"at t = {t:.6g} s the run reached max_wall = {max_wall:g} s")
            plant.apply(applied)
            plant.advance(T)
    except KeyboardInterrupt:
        received()  # the run stops here, with its record
        last = records.last
        status, reason = "interrupted", f"interrupted at t = {last['t'] if last else 0:.6g} s"
    except (SimulationStop, PathctlError) as exc:
        status, reason = getattr(exc, "status", "stopped"), str(exc)
    report = getattr(plant, "report", None)
    info = run_info(
        follower,
        meta,
        status=status,
        reason=reason,
        wall_time=time.perf_counter() - wall,
        method=f"sampled {cfg.rate:g} Hz, ZOH, {getattr(plant, 'description', type(plant).__name__)}",
        nonideal=cfg.as_dict(),
        **({"plant": dict(report)} if report else {}),
    )
    results = records.results(info)
    if status == "interrupted":
        raise RunInterrupted(results)
    return results
