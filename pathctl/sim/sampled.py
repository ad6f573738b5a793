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

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pathctl.control import PathFollower
from pathctl.control.gains import velocity_loop_rate
from pathctl.exceptions import InvalidParameterError, PathctlError
from pathctl.paths import FloatArray
from pathctl.sim.plant import PinocchioPlant, Plant
from pathctl.sim.results import Recorder, Results
from pathctl.sim.run import (
    SimulationStop,
    check_command,
    check_duration,
    check_joint_limit_mode,
    check_joint_limits,
    record,
    run_info,
)


@dataclass(frozen=True)
class NonIdeal:
    """The non-ideal effects of a sampled run (SI units; zeros mean ideal)."""

    rate: float = 1000.0  # Hz
    delay: int = 0  # whole samples between measurement and actuation
    noise_q: float = 0.0  # std of the position noise (rad or m)
    noise_qdot: float = 0.0  # std of the velocity noise (rad/s or m/s)
    encoder: float = 0.0  # position quantum (rad or m); 0: none
    torque_limit: tuple[float, ...] | None = None  # |u_i| <= limit_i (N·m or N)
    mass_factor: float = 1.0  # the plant's inertial parameters = factor x the model's
    seed: int = 0
    substeps: int = 2  # RK4 steps of the default plant per sample

    def __post_init__(self) -> None:
        if not (self.rate > 0 and math.isfinite(self.rate)):
            raise InvalidParameterError(f"rate must be a positive number of Hz, got {self.rate!r}")
        if self.delay < 0 or int(self.delay) != self.delay:
            raise InvalidParameterError(
                f"delay must be a whole number of samples >= 0, got {self.delay!r}"
            )
        for name in ("noise_q", "noise_qdot", "encoder"):
            if not getattr(self, name) >= 0:
                raise InvalidParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not self.mass_factor > 0:
            raise InvalidParameterError(f"mass_factor must be > 0, got {self.mass_factor!r}")
        if self.substeps < 1:
            raise InvalidParameterError(f"substeps must be >= 1, got {self.substeps!r}")


class Sensors:
    """Measurement of the true joint state: Gaussian noise on q (on the manifold) and q̇, and an
    encoder quantum on q (for arms whose nq = nv)."""

    def __init__(self, follower: PathFollower, cfg: NonIdeal) -> None:
        self.robot = follower.robot
        self.cfg = cfg
        self.rng = np.random.default_rng(cfg.seed)
        self.quantise = cfg.encoder > 0 and self.robot.nq == self.robot.nv

    def __call__(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        cfg, nv = self.cfg, self.robot.nv
        if cfg.noise_q:
            q = self.robot.integrate(q, self.rng.normal(0.0, cfg.noise_q, nv))
        if self.quantise:
            q = np.round(q / cfg.encoder) * cfg.encoder
        if cfg.noise_qdot:
            v = v + self.rng.normal(0.0, cfg.noise_qdot, nv)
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
            f" (1 - Kk T) e_k diverges); lower Kk under {2 / T:.4g} 1/s or raise [nonideal] rate"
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
            f" K_d,i = bandwidth x M_ii) or raise [nonideal] rate above {lam / 2:.4g} Hz"
        )


def simulate_sampled(
    follower: PathFollower,
    nonideal: NonIdeal = NonIdeal(),
    *,
    plant: Plant | None = None,
    q0: ArrayLike | None = None,
    qdot0: ArrayLike | None = None,
    s0: float | None = None,
    a0: ArrayLike | None = None,
    duration: float,
    output_rate: float = 100.0,
    margin_stop: float = 1e-9,
    mu_stop: float = 1e-6,
    meta: dict | None = None,
    joint_limits: str = "flag",
    max_wall: float | None = None,
    max_records: int = 200_000,
) -> Results:
    """A run of ``follower`` stepped at ``nonideal.rate`` Hz under ``nonideal``'s effects, on
    ``plant`` (default: Pinocchio's, scaled by ``nonideal.mass_factor``). ``joint_limits``: "flag"
    the joints that leave their limits (in the summary) or "stop" the run there."""
    check_joint_limit_mode(joint_limits)
    cfg = nonideal
    robot = follower.robot
    nv = robot.nv
    check_duration(duration, output_rate)
    limit = None if cfg.torque_limit is None else np.asarray(cfg.torque_limit, dtype=float)
    if limit is not None and (limit.shape != (nv,) or np.any(limit <= 0)):
        raise InvalidParameterError(f"torque_limit must hold {nv} positive values, got {limit}")
    if plant is None:
        plant = PinocchioPlant(robot, mass_factor=cfg.mass_factor, substeps=cfg.substeps)
    follower.reset(q0, qdot0, 0.0, s0, a0)
    follower.check_run(duration)
    check_sampling(follower, cfg.rate)
    plant.reset(*follower.reset_state)
    sensors = Sensors(follower, cfg)
    T = 1.0 / cfg.rate
    n_samples = int(round(duration * cfg.rate))
    every = max(1, int(round(cfg.rate / output_rate)))
    records, status, reason = Recorder(max_records), "completed", ""
    queue: list[FloatArray] = []
    wall = time.perf_counter()
    try:
        for k in range(n_samples + 1):
            t = k * T
            _, q, v = plant.state()
            cmd = follower.step(t, *sensors(q, v))
            queue.append(cmd.u)
            applied = queue.pop(0) if len(queue) > cfg.delay else queue[0]
            if limit is not None:
                applied = np.clip(applied, -limit, limit)
            if k % every == 0 or k == n_samples:
                # the true state's signals, with what was applied and the guard's scale
                true = follower.rates(t, q, v, cmd.s, cmd.a_hat)
                rec = record(follower, q, v, true)
                rec["u"] = applied.copy()
                rec["guard"] = cmd.guard
                records.append(rec, force=k == n_samples)
                check_command(true, margin_stop, mu_stop)
                check_joint_limits(follower, t, q, joint_limits)
            if k == n_samples:
                break
            if max_wall is not None and time.perf_counter() - wall > max_wall:
                raise SimulationStop(f"at t = {t:.6g} s the run reached max_wall = {max_wall:g} s")
            plant.apply(applied)
            plant.advance(T)
    except KeyboardInterrupt:
        status, reason = (
            "interrupted",
            f"interrupted at t = {records.last['t'] if len(records) else 0:.6g} s",
        )
    except (SimulationStop, PathctlError) as exc:
        status, reason = "stopped", str(exc)
    info = run_info(
        follower,
        meta,
        status=status,
        reason=reason,
        wall_time=time.perf_counter() - wall,
        method=f"sampled {cfg.rate:g} Hz, ZOH, {getattr(plant, 'description', type(plant).__name__)}",
        nonideal={k: getattr(cfg, k) for k in cfg.__dataclass_fields__},
        **({"plant": dict(plant.report)} if getattr(plant, "report", None) else {}),
    )
    return records.results(info)
