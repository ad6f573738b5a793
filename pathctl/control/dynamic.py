"""The dynamic level of the cascade: joint forces u that make q̇ track q̇_ref (Section 4).

A dynamic controller is a :class:`DynamicController`: it maps (q, q̇, q̇_ref, q̈_ref, â) to the joint
forces u (N·m or N, nv) and the rate of its own parameter estimates â (``n_params`` of them; none
for a non-adaptive law). It also gives its term of the Lyapunov function, so that a simulator
records V without knowing which law it runs. Two laws ship:

- :class:`ComputedTorque`, eq. (42): u = M q̈_ref + C q̇_ref + D - K_d (q̇ - q̇_ref);
- :class:`AdaptiveController`, eqs. (51)-(52), with unknowns π = π0 + A a.

Add a law by subclassing :class:`DynamicController`, and register it in :data:`DYNAMICS` with its
config to choose it by name (``[control] dynamic`` in a scenario, ``dynamic=`` of a follower).
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.config import (
    POSITIVE,
    Choice,
    Config,
    Flag,
    Gain,
    Registry,
    Texts,
    Vector,
    either,
    setting,
)
from pathctl.control.gains import auto_damping, gain_matrix
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray
from pathctl.robot import Robot, UnknownParameters
from pathctl.robot.friction import JointFriction

#: The gain that sets K_d from the arm's inertia: K_d = bandwidth x M(q0).
AUTO = "auto"


@dataclass(frozen=True)
class ComputedTorqueConfig(Config):
    """The settings of the computed-torque law (42) (:class:`ComputedTorque`)."""

    what = "the computed-torque law"
    Kd: Any = setting(
        AUTO,
        unit="N·m·s/rad | N·s/m",
        doc=f'velocity-error gain K_d: scalar, per joint, matrix, or "{AUTO}"'
        " (K_d = bandwidth x M(q0), the mass matrix at the start)",
        check=either(Gain(), Choice((AUTO,))),
    )
    bandwidth: float = setting(
        20.0, unit="1/s", doc=f'the rate ω_d of Kd = "{AUTO}"', check=POSITIVE
    )
    friction: bool = setting(
        False,
        doc="add the URDF's joint damping and friction along the reference, D q̇_ref +"
        " F tanh(q̇_ref/ε) (a feedforward: it never acts as negative damping on a plant with"
        " less friction; pathctl.robot.friction)",
        check=Flag(),
    )

    def damping(self, robot: Robot, q0: ArrayLike | None = None) -> FloatArray:
        """K_d (nv x nv) on ``robot``, "auto" evaluated at q0 (default: the neutral configuration)."""
        if isinstance(self.Kd, str):
            q = robot.neutral() if q0 is None else q0
            return auto_damping(robot, q, self.bandwidth)
        return gain_matrix(self.Kd, robot.nv, "Kd")


@dataclass(frozen=True)
class AdaptiveConfig(ComputedTorqueConfig):
    """The settings of the adaptive law (51)-(52) (:class:`AdaptiveController`)."""

    what = "the adaptive law"
    Gamma: Any = setting(
        50.0, unit="SI", doc="adaptation gain: scalar, per unknown, or matrix", check=Gain()
    )
    unknown: Any = setting(
        "scale",
        doc='unknown parameters by name (joint.param, e.g. "q3.mcx"), or "scale": one factor on all',
        check=either(Texts(), Choice(("scale",))),
    )
    a0: list[float] | None = setting(
        None, unit="SI", doc="initial estimates â(0) (default zeros)", check=Vector()
    )

    def unknowns(self, robot: Robot) -> UnknownParameters:
        """The unknown parameters on ``robot``: named ones, or one factor on all ("scale")."""
        if self.unknown == "scale":
            return UnknownParameters.linear(
                robot, robot.parameters[:, None], np.zeros_like(robot.parameters), [1.0], ["scale"]
            )
        return UnknownParameters.select(robot, list(self.unknown))


C = TypeVar("C", bound=ComputedTorqueConfig)


def _config_of(kind: type[C], config: Any, deprecated: dict[str, Any]) -> C:
    """A law's config: ``config`` itself, or (deprecated in 0.9) made from the settings once given
    by keyword (``Kd=...``) or a gain given in its place."""
    if config is not None and not isinstance(config, kind):
        deprecated = {"Kd": config, **deprecated}
        config = None
    if not deprecated:
        return kind() if config is None else config
    warnings.warn(
        f"a dynamic law's settings by keyword are deprecated: give {kind.__name__}(...) as its"
        " config (read until the next release)",
        DeprecationWarning,
        stacklevel=3,
    )
    return (kind() if config is None else config).replace(**deprecated)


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

    ``Kd``: a scalar, nv diagonal entries or an nv x nv positive-definite matrix (N·m·s/rad, N·s/m),
    or "auto": K_d = ``bandwidth`` x M(q0) (:func:`~pathctl.control.gains.auto_damping`, q0 the
    neutral configuration unless given).
    """

    n_params = 0

    def __init__(
        self,
        robot: Robot,
        config: ComputedTorqueConfig | None = None,
        q0: ArrayLike | None = None,
        **deprecated: Any,
    ) -> None:
        config = _config_of(ComputedTorqueConfig, config, deprecated)
        self.robot = robot
        self.config = config
        self.Kd = config.damping(robot, q0)
        self.Kd_rule = "auto" if isinstance(config.Kd, str) else "given"  #: how Kd was chosen
        self.friction = JointFriction(robot.model) if config.friction else None
        self._damping_of: tuple[bytes, Any, FloatArray] | None = None  # C(q, q̇) + K_d, one state

    def metadata(self) -> dict[str, Any]:
        """How K_d was chosen ("auto": from the arm's inertia, or "given")."""
        return {"Kd_rule": self.Kd_rule}

    def _damping(self, q: FloatArray, qdot: FloatArray) -> FloatArray:
        """C(q, q̇) + K_d, kept for the next call at the same state (a step's several α)."""
        key, kept = q.tobytes() + qdot.tobytes(), self._damping_of
        if kept is None or kept[0] != key or kept[1] is not self.Kd:  # (a K_d set anew too)
            m, d = self.robot.model, self.robot.data
            kept = (key, self.Kd, pin.computeCoriolisMatrix(m, d, q, qdot) + self.Kd)
            self._damping_of = kept
        return kept[2]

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
        u = pin.rnea(m, d, q, qdot, qddot_ref) - self._damping(q, qdot) @ e
        if self.friction is not None and self.friction.active:
            u = u + self.friction.torque(qdot_ref)  # feedforward: never negative damping
        return u, np.empty(0)


class AdaptiveController(DynamicController):
    """The adaptive law of eqs. (51)-(52) with unknowns π = π0 + A a (see pathctl.robot.parameters).

    u = M0 q̈_ref + C0 q̇_ref + D0 + Y_a â - K_d ė_q,   d â/dt = -Γ Y_aᵀ ė_q,   ė_q = q̇ - q̇_ref.
    """

    def __init__(
        self,
        unknown: UnknownParameters,
        config: AdaptiveConfig | None = None,
        q0: ArrayLike | None = None,
        **deprecated: Any,
    ) -> None:
        config = _config_of(AdaptiveConfig, config, deprecated)
        self.unknown = unknown
        self.robot = unknown.robot
        self.config = config
        self.Kd = config.damping(self.robot, q0)
        self.friction = JointFriction(self.robot.model) if config.friction else None
        self.Gamma = gain_matrix(config.Gamma, unknown.size, "Gamma")

    @property
    def n_params(self) -> int:  # type: ignore[override]
        """Number of unknown parameters the law estimates (the size of â)."""
        return self.unknown.size

    def __call__(
        self,
        q: FloatArray,
        qdot: FloatArray,
        qdot_ref: FloatArray,
        qddot_ref: FloatArray,
        a_hat: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """u = Y₀ + Y_a â − K_d ė_q and â̇ = −Γ Y_aᵀ ė_q, eqs. (51)-(52) (N·m or N; a's unit per s)."""
        known, Ya = self.unknown.split(q, qdot, qdot_ref, qddot_ref)
        e_qdot = qdot - qdot_ref
        u = known + Ya @ a_hat - self.Kd @ e_qdot
        if self.friction is not None and self.friction.active:
            u = u + self.friction.torque(qdot_ref)  # feedforward: never negative damping
        return u, -self.Gamma @ (Ya.T @ e_qdot)

    def check_estimates(self, a: ArrayLike | None) -> FloatArray:
        """â as n_params finite estimates (zeros when None)."""
        if a is None:
            return np.zeros(self.n_params)
        arr = np.asarray(a, dtype=float).reshape(-1)
        if arr.shape != (self.n_params,) or not np.isfinite(arr).all():
            raise InvalidParameterError(
                f"a0 must hold {self.n_params} finite estimates (one per unknown parameter:"
                f" {', '.join(self.unknown.names)}), got {np.asarray(a).tolist()}"
            )
        return arr

    def lyapunov(self, a_hat: FloatArray) -> float:
        """The estimation term of eq. (54), ½ (â − a)ᵀ Γ⁻¹ (â − a)."""
        a_err = a_hat - self.unknown.a_true
        return float(0.5 * a_err @ np.linalg.solve(self.Gamma, a_err))

    def metadata(self) -> dict[str, Any]:
        """What a run records about the law: the true parameters and their names."""
        return {"a_true": self.unknown.a_true.tolist(), "a_names": list(self.unknown.names)}


#: Dynamic laws by name; builders take (config, robot, q0) and return (law, â(0) or None).
DYNAMICS: Registry[tuple[DynamicController, FloatArray | None]] = Registry(
    "dynamic controller", "dynamic", "computed-torque"
)


@DYNAMICS.register("computed-torque", "eq. (42)", ComputedTorqueConfig)
def _computed_torque(
    c: ComputedTorqueConfig, robot: Robot, q0: ArrayLike | None
) -> tuple[DynamicController, None]:
    return ComputedTorque(robot, c, q0), None


@DYNAMICS.register("adaptive", "eqs. (51)-(52)", AdaptiveConfig)
def _adaptive(
    c: AdaptiveConfig, robot: Robot, q0: ArrayLike | None
) -> tuple[DynamicController, FloatArray]:
    law = AdaptiveController(c.unknowns(robot), c, q0)
    return law, law.check_estimates(c.a0)
