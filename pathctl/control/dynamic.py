"""The dynamic level of the cascade: joint forces u that make q̇ track q̇_ref (Section 4).

A dynamic controller is a :class:`DynamicController`: it maps (q, q̇, q̇_ref, q̈_ref, â) to the joint
forces u (N·m or N, nv) and the rate of its own parameter estimates â (``n_params`` of them; none
for a non-adaptive law). It also gives its term of the Lyapunov function, so that a simulator
records V without knowing which law it runs. Two laws ship:

- :class:`ComputedTorque`, eq. (42): u = M q̈_ref + C q̇_ref + D - K_d (q̇ - q̇_ref);
- :class:`AdaptiveController`, eqs. (51)-(52), with unknowns π = π0 + A a.

Add a law by subclassing :class:`DynamicController`; the scenario layer registers it by name
(:func:`pathctl.app.registry.register_dynamic`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.control.gains import gain_matrix
from pathctl.paths import FloatArray
from pathctl.robot import Robot, UnknownParameters


class DynamicController(ABC):
    """Base of the dynamic laws: u and d â/dt from the joint state and the kinematic reference."""

    robot: Robot
    #: Number of parameter estimates â the law carries as state (0: not adaptive).
    n_params: int = 0

    @abstractmethod
    def __call__(
        self,
        q: FloatArray,
        qdot: FloatArray,
        qdot_ref: FloatArray,
        qddot_ref: FloatArray,
        a_hat: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """(u, d â/dt): joint forces (N·m or N, nv) and the estimates' rate (n_params)."""

    @property
    def damping(self) -> FloatArray | None:
        """The velocity-error gain K_d (nv x nv) where the law has one: what sets the fastest rate
        of the closed velocity loop (:func:`pathctl.control.gains.velocity_loop_rate`)."""
        return getattr(self, "Kd", None)

    def lyapunov(self, a_hat: FloatArray) -> float:
        """The parameter term of the Lyapunov function (eq. 54: ½ ãᵀ Γ⁻¹ ã); 0 if not adaptive."""
        return 0.0

    def metadata(self) -> dict[str, Any]:
        """What a run's record should keep about this law (the adaptive unknowns, say)."""
        return {}


class ComputedTorque(DynamicController):
    """The dynamic controller of eq. (42): u = M q̈_ref + C(q, q̇) q̇_ref + D - K_d (q̇ - q̇_ref).

    ``Kd``: a scalar, nv diagonal entries or an nv x nv positive-definite matrix (N·m·s/rad, N·s/m).
    """

    n_params = 0

    def __init__(self, robot: Robot, Kd: ArrayLike = 100.0) -> None:
        self.robot = robot
        self.Kd = gain_matrix(Kd, robot.nv, "Kd")

    def __call__(
        self,
        q: FloatArray,
        qdot: FloatArray,
        qdot_ref: FloatArray,
        qddot_ref: FloatArray,
        a_hat: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """(u, d â/dt); the latter is empty for this non-adaptive law."""
        m, d = self.robot.model, self.robot.data
        e = qdot - qdot_ref
        # rnea gives M q̈_ref + C(q, q̇) q̇ + D; correct the velocity the Coriolis term multiplies.
        u = (
            pin.rnea(m, d, q, qdot, qddot_ref)
            - (pin.computeCoriolisMatrix(m, d, q, qdot) + self.Kd) @ e
        )
        return u, np.empty(0)


class AdaptiveController(DynamicController):
    """The adaptive law of eqs. (51)-(52) with unknowns π = π0 + A a (:mod:`pathctl.robot.parameters`):

    u = M0 q̈_ref + C0 q̇_ref + D0 + Y_a â - K_d ė_q,   d â/dt = -Γ Y_aᵀ ė_q,   ė_q = q̇ - q̇_ref.
    """

    def __init__(
        self, unknown: UnknownParameters, Kd: ArrayLike = 100.0, Gamma: ArrayLike = 50.0
    ) -> None:
        self.unknown = unknown
        self.robot = unknown.robot
        self.Kd = gain_matrix(Kd, self.robot.nv, "Kd")
        self.Gamma = gain_matrix(Gamma, unknown.size, "Gamma")

    @property
    def n_params(self) -> int:  # type: ignore[override]
        return self.unknown.size

    def __call__(
        self,
        q: FloatArray,
        qdot: FloatArray,
        qdot_ref: FloatArray,
        qddot_ref: FloatArray,
        a_hat: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        known, Ya = self.unknown.split(q, qdot, qdot_ref, qddot_ref)
        e_qdot = qdot - qdot_ref
        u = known + Ya @ a_hat - self.Kd @ e_qdot
        return u, -self.Gamma @ (Ya.T @ e_qdot)

    def lyapunov(self, a_hat: FloatArray) -> float:
        a_err = a_hat - self.unknown.a_true
        return float(0.5 * a_err @ np.linalg.solve(self.Gamma, a_err))

    def metadata(self) -> dict[str, Any]:
        return {"a_true": self.unknown.a_true.tolist(), "a_names": list(self.unknown.names)}
