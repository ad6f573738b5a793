"""Plants: what a :class:`~pathctl.control.PathFollower` drives.

A :class:`Plant` is a small protocol, so that another engine slots in beside pathctl's own:
``reset(q, v, t)`` puts it in a state, ``state()`` reads (t, q, v), ``apply(u)`` sets the joint forces
(held until the next call: a zero-order hold), ``advance(dt)`` integrates dt seconds.
:class:`PinocchioPlant` is eq. (10), M q̈ + C q̇ + D = u, by Pinocchio's articulated-body algorithm,
integrated by classical Runge–Kutta substeps on the configuration manifold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.config import Config, Flag, Number, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray
from pathctl.robot import Robot
from pathctl.robot.friction import JointFriction


@runtime_checkable
class Plant(Protocol):
    """A physical system with nq positions, nv velocities and nv joint forces."""

    nq: int
    nv: int

    def reset(self, q: ArrayLike, v: ArrayLike, t: float = 0.0) -> None:
        """Put the plant at configuration q (nq), velocity v (nv), time t (s)."""
        ...

    def state(self) -> tuple[float, FloatArray, FloatArray]:
        """(t, q, v) now."""
        ...

    def apply(self, u: ArrayLike) -> None:
        """Joint forces u (nv; N·m or N), held until the next call."""
        ...

    def advance(self, dt: float) -> None:
        """Integrate dt seconds under the applied forces."""
        ...


def scaled_model(model: pin.Model, factor: float) -> pin.Model:
    """A copy of ``model`` with every body's mass and inertia scaled by ``factor``."""
    plant = model.copy()
    for i in range(1, plant.njoints):
        inertia = plant.inertias[i]
        plant.inertias[i] = pin.Inertia(
            factor * inertia.mass, inertia.lever, factor * inertia.inertia
        )
    return plant


@dataclass(frozen=True)
class PinocchioPlantConfig(Config):
    """The controller's own model as the plant (:class:`~pathctl.sim.PinocchioPlant`, eq. 10)."""

    what = "the pinocchio plant"
    substeps: int = setting(
        2, doc="RK4 steps of the plant per control period", check=Number(1, integer=True)
    )
    friction: bool = setting(
        True,
        doc="apply the URDF's joint damping and friction, D q̇ + F tanh(q̇/ε)"
        " (pathctl.robot.friction)",
        check=Flag(),
    )


class PinocchioPlant:
    """Eq. (10) on ``robot``'s model, its inertial parameters scaled by ``mass_factor`` (a plant
    that differs from the controller's model), integrated by ``substeps`` RK4 steps per
    :meth:`advance` with u held. The state is the displacement δq from the reset configuration and
    v, so that q = q_reset ⊕ δq stays exact on the manifold (continuous joints included)."""

    def __init__(
        self,
        robot: Robot,
        *,
        mass_factor: float = 1.0,
        substeps: int = PinocchioPlantConfig.substeps,
        friction: bool = PinocchioPlantConfig.friction,
    ) -> None:
        if not mass_factor > 0:
            raise InvalidParameterError(f"mass_factor must be > 0, got {mass_factor!r}")
        PinocchioPlantConfig.check("substeps", substeps)
        self.robot = robot
        self.model = robot.model if mass_factor == 1.0 else scaled_model(robot.model, mass_factor)
        #: How the plant integrates, for a run's metadata.
        self.description = f"Pinocchio ABA, RK4 x {int(substeps)}"
        self.data = self.model.createData()
        self.nq, self.nv = robot.nq, robot.nv
        self.substeps = int(substeps)
        losses = JointFriction(self.model)
        self.friction = losses if friction and losses.active else None
        self.reset(robot.neutral(), np.zeros(self.nv))

    def acceleration(self, q: FloatArray, v: FloatArray, u: FloatArray) -> FloatArray:
        """q̈ = M⁻¹ (u - C q̇ - D - the joint friction) by the articulated-body algorithm
        (rad/s² or m/s²)."""
        if self.friction is not None:
            u = u - self.friction.torque(v)
        return pin.aba(self.model, self.data, q, v, u)

    def reset(self, q: ArrayLike, v: ArrayLike, t: float = 0.0) -> None:
        self._q_ref = self.robot.normalize(q)
        self._y = np.concatenate([np.zeros(self.nv), self.robot.check_v(v)])
        self._u = np.zeros(self.nv)
        self._t = float(t)

    def state(self) -> tuple[float, FloatArray, FloatArray]:
        nv = self.nv
        return self._t, pin.integrate(self.model, self._q_ref, self._y[:nv]), self._y[nv:].copy()

    def apply(self, u: ArrayLike) -> None:
        self._u = np.asarray(u, dtype=float)

    def advance(self, dt: float) -> None:
        nv, u, h = self.nv, self._u, dt / self.substeps

        def f(y: FloatArray) -> FloatArray:
            q = pin.integrate(self.model, self._q_ref, y[:nv])
            return np.concatenate([y[nv:], self.acceleration(q, y[nv:], u)])

        y = self._y
        for _ in range(self.substeps):
            k1 = f(y)
            k2 = f(y + 0.5 * h * k1)
            k3 = f(y + 0.5 * h * k2)
            k4 = f(y + h * k3)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self._y = y
        self._t += dt
