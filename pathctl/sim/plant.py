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
from pathctl.robot.physics import mass_matrix_of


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
        False,
        doc="apply the URDF's joint damping and friction, D q̇ + F tanh(q̇/ε)"
        " (pathctl.robot.friction): a plant with friction the default law does not model"
        " (its friction = true compensates it); off, the plant is the laws' own model",
        check=Flag(),
    )


#: The largest h λ at which the plant's RK4 step takes its friction explicitly (RK4 is stable on
#: the negative real axis up to h λ = 2.785; the margin keeps its damping accurate).
RK4_STABLE = 2.0


class PinocchioPlant:
    """Eq. (10) on ``robot``'s model, its inertial parameters scaled by ``mass_factor`` (a plant
    that differs from the controller's model), integrated by ``substeps`` RK4 steps per
    :meth:`advance` with u held. The state is the displacement δq from the reset configuration and
    v, so that q = q_reset ⊕ δq stays exact on the manifold (continuous joints included).

    The URDF's joint friction can be far stiffer than the rigid body: xarm7 declares 10 N·m·s/rad
    of damping on joints whose inertia is 1e-4 kg·m², and the Coulomb term F tanh(q̇/ε) has the
    slope F/ε; the rate of M⁻¹ (D + F/ε) reaches 7e5 1/s there, and RK4 at half a millisecond
    oscillates or blows up (xarm7's first run diverged in 2 ms). Where h λ > :data:`RK4_STABLE`
    at the reset configuration, each substep is linearly implicit in the friction instead (as
    MuJoCo's implicit integrators treat joint damping): v⁺ = v + h (M + h ∂f/∂q̇)⁻¹ M q̈(q, v),
    q⁺ = q ⊕ h v⁺, with q̈ from the articulated-body algorithm and f = D q̇ + F tanh(q̇/ε). It is
    stable at any step and first order in h: on xarm7 at mid-range under a constant torque for
    0.1 s, 1.6e-4 rad/s from Radau's solution (of 0.084) at 2 substeps a millisecond, 3.8e-5 at 8.
    """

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
        self.data = self.model.createData()
        self.nq, self.nv = robot.nq, robot.nv
        self.substeps = int(substeps)
        losses = JointFriction(self.model)
        self.friction = losses if friction and losses.active else None
        #: the friction's fastest rate at the reset configuration (1/s) once it made the plant
        #: integrate implicitly; 0 while RK4 integrates it
        self.friction_rate = 0.0
        self.reset(robot.neutral(), np.zeros(self.nv))

    @property
    def report(self) -> dict[str, list[float]]:
        """The joint damping and Coulomb friction the plant applies (zeros when it applies
        none), for a run's metadata: the summary names what differs from the controller's."""
        f = self.friction
        zeros = [0.0] * self.nv
        if f is None:
            return {"damping": zeros, "frictionloss": zeros}
        return {"damping": f.damping.tolist(), "frictionloss": f.coulomb.tolist()}

    @property
    def description(self) -> str:
        """How the plant integrates, for a run's metadata."""
        if self.friction_rate:
            return (
                f"Pinocchio ABA, {self.substeps} steps implicit in the friction (its rate"
                f" {self.friction_rate:.3g} 1/s is too stiff for RK4)"
            )
        return f"Pinocchio ABA, RK4 x {self.substeps}"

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
        self.friction_rate = 0.0
        #: the largest rate of M⁻¹ (D + F/ε) at the reset configuration (1/s)
        self._stiffness = 0.0
        if self.friction is not None:
            M = mass_matrix_of(self.model, self.data, self._q_ref)
            losses = self.friction
            slope = losses.damping + losses.coulomb / losses.smoothing
            Li = np.linalg.inv(np.linalg.cholesky(M))
            self._stiffness = float(np.linalg.eigvalsh(Li @ np.diag(slope) @ Li.T).max())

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
        if h * self._stiffness > RK4_STABLE:
            self.friction_rate = self._stiffness
            for _ in range(self.substeps):
                y = self._implicit_step(y, h)
        else:
            for _ in range(self.substeps):
                k1 = f(y)
                k2 = f(y + 0.5 * h * k1)
                k3 = f(y + 0.5 * h * k2)
                k4 = f(y + h * k3)
                y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self._y = y
        self._t += dt

    def _implicit_step(self, y: FloatArray, h: float) -> FloatArray:
        """One step of h (s) linearly implicit in the friction (see the class's docstring)."""
        nv, losses = self.nv, self.friction
        assert losses is not None
        x, v = y[:nv], y[nv:]
        q = pin.integrate(self.model, self._q_ref, x)
        M = mass_matrix_of(self.model, self.data, q)
        # M q̈ = u − C q̇ − D − f(q̇): the right-hand side by the nonlinear effects, no ABA and M q̈
        force = self._u - losses.torque(v) - pin.nonLinearEffects(self.model, self.data, q, v)
        t = np.tanh(v / losses.smoothing)
        slope = losses.damping + losses.coulomb * (1.0 - t * t) / losses.smoothing
        v = v + h * np.linalg.solve(M + h * np.diag(slope), force)
        return np.concatenate([x + h * v, v])
