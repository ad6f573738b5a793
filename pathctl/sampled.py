"""A digital controller in a non-ideal world: sampling, delay, noise, quantisation, saturation, a
plant that differs from the model, and a guard that slows the pace near the orthogonal singularity.

At each sample t_k the controller reads *measured* joint positions and velocities (true values plus
Gaussian noise, positions optionally quantised like an encoder), computes u_k and the rates of its own
states (s, â) from them, and the actuators apply u_(k − delay), saturated at the torque limits, held
over the period (zero-order hold). The plant — which may have its inertial parameters scaled by
``mass_factor`` against the controller's model — is integrated accurately between samples by
classical Runge–Kutta substeps; s and â advance by their held rates (forward Euler, as a digital
controller updates its states). The singularity guard scales the pace by φ ∈ [0, 1], a smoothstep of
the margin between ``guard_stop`` and ``guard_margin``: the virtual object slows down instead of ṡ
blowing up; φ is recorded as the signal ``guard``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.curves import FloatArray
from pathctl.errors import InvalidParameterError, PathctlError
from pathctl.results import Results, stack_records
from pathctl.simulate import ClosedLoop, SimulationStop, _check_limits, run_info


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
    guard_margin: float = 0.0  # slow the pace below this margin; 0: no guard
    guard_stop: float = 0.0  # margin at which the pace stops
    seed: int = 0
    substeps: int = 2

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
        if self.guard_margin and not self.guard_margin > self.guard_stop >= 0:
            raise InvalidParameterError("the guard needs guard_margin > guard_stop >= 0")


class GuardedPace:
    """A pace whose clock runs at φ(t) times real time (φ set by the sampler): ṡ_d scales by φ."""

    def __init__(self, base) -> None:
        self.base = base
        self.tau = 0.0
        self.phi = 1.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        s, v, a = self.base(self.tau)
        return s, self.phi * v, self.phi**2 * a

    def span(self, duration: float) -> tuple[float, float]:
        return self.base.span(duration)


def _smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def scaled_plant(model: pin.Model, factor: float) -> pin.Model:
    """A copy of ``model`` with every body's mass and inertia scaled by ``factor``."""
    plant = model.copy()
    for i in range(1, plant.njoints):
        inertia = plant.inertias[i]
        plant.inertias[i] = pin.Inertia(
            factor * inertia.mass, inertia.lever, factor * inertia.inertia
        )
    return plant


def simulate_sampled(
    loop: ClosedLoop,
    nonideal: NonIdeal = NonIdeal(),
    *,
    qdot0: ArrayLike | None = None,
    s0: float,
    a0: ArrayLike | None = None,
    duration: float,
    output_rate: float = 100.0,
    margin_stop: float = 1e-9,
    mu_stop: float = 1e-6,
    meta: dict | None = None,
) -> Results:
    """A run of the digital controller at ``nonideal.rate`` Hz under ``nonideal``'s effects."""
    cfg = nonideal
    robot = loop.robot
    nv = robot.nv
    plant_model = (
        scaled_plant(robot.model, cfg.mass_factor) if cfg.mass_factor != 1.0 else robot.model
    )
    plant_data = plant_model.createData()
    qdot0 = np.zeros(nv) if qdot0 is None else robot.check_v(qdot0, "qdot0")
    n_par = loop.dynamic.n_params
    a0 = np.zeros(n_par) if a0 is None else np.asarray(a0, dtype=float).reshape(-1)
    limit = None if cfg.torque_limit is None else np.asarray(cfg.torque_limit, dtype=float)
    if limit is not None and (limit.shape != (nv,) or np.any(limit <= 0)):
        raise InvalidParameterError(f"torque_limit must hold {nv} positive values, got {limit}")
    rng = np.random.default_rng(cfg.seed)
    guard = None
    if cfg.guard_margin:
        guard = GuardedPace(loop.kinematic.pace)
        loop.kinematic.pace = guard
    x = loop.pack(loop.q0, qdot0, float(s0), a0)
    T = 1.0 / cfg.rate
    h = T / cfg.substeps
    n_samples = int(round(duration * cfg.rate))
    every = max(1, int(round(cfg.rate / output_rate)))
    records, status, reason = [], "completed", ""
    queue: list[FloatArray] = []
    wall = time.perf_counter()
    quantise = cfg.encoder > 0 and robot.nq == nv

    def plant(y: FloatArray, u: FloatArray) -> FloatArray:
        q = pin.integrate(plant_model, loop.q0, y[:nv])
        return np.concatenate([y[nv:], pin.aba(plant_model, plant_data, q, y[nv:], u)])

    def measured(x: FloatArray) -> FloatArray:
        q, qdot, s, a_hat = loop.unpack(x)
        if cfg.noise_q:
            q = robot.integrate(q, rng.normal(0.0, cfg.noise_q, nv))
        if quantise:
            q = np.round(q / cfg.encoder) * cfg.encoder
        if cfg.noise_qdot:
            qdot = qdot + rng.normal(0.0, cfg.noise_qdot, nv)
        return loop.pack(q, qdot, s, a_hat)

    try:
        for k in range(n_samples + 1):
            t = k * T
            xdot, kin, u = loop.evaluate(t, measured(x))
            if not np.all(np.isfinite(xdot)):
                raise SimulationStop(f"non-finite state derivative at t = {t:.6g} s (divergence)")
            queue.append(u)
            applied = queue.pop(0) if len(queue) > cfg.delay else queue[0]
            if limit is not None:
                applied = np.clip(applied, -limit, limit)
            if k % every == 0 or k == n_samples:
                rec = loop.record(t, x)  # the true state's signals, with what was applied
                rec["u"] = applied.copy()
                rec["guard"] = guard.phi if guard is not None else 1.0
                records.append(rec)
                _check_limits(rec, margin_stop, mu_stop)
            if k == n_samples:
                break
            y = x[: 2 * nv].copy()
            for _ in range(cfg.substeps):  # RK4 with u held
                k1 = plant(y, applied)
                k2 = plant(y + 0.5 * h * k1, applied)
                k3 = plant(y + 0.5 * h * k2, applied)
                k4 = plant(y + h * k3, applied)
                y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            x = np.concatenate([y, x[2 * nv :] + T * xdot[2 * nv :]])
            if guard is not None:
                span = cfg.guard_margin - cfg.guard_stop
                guard.phi = _smoothstep((kin.state.margin - cfg.guard_stop) / span)
                guard.tau += T * guard.phi
    except (SimulationStop, PathctlError) as exc:
        status, reason = "stopped", str(exc)
    finally:
        if guard is not None:
            loop.kinematic.pace = guard.base
    info = run_info(
        loop,
        meta,
        status=status,
        reason=reason,
        wall_time=time.perf_counter() - wall,
        method=f"sampled {cfg.rate:g} Hz, ZOH, RK4 x {cfg.substeps}",
        nonideal={k: getattr(cfg, k) for k in cfg.__dataclass_fields__},
    )
    return Results(stack_records(records), info)
