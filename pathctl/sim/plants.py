"""The plants by name (:data:`PLANTS`), each with its config: what ``[plant] engine`` chooses.

A builder takes (config, robot, mass_factor, period) and returns a :class:`~pathctl.sim.Plant`:
``mass_factor`` scales the plant's inertial parameters against the controller's model, ``period``
(s) is the control period it will be advanced by, checked here so that a plant that cannot step
by it is refused before the run (not found halfway). ``make_plant("mujoco", robot, timestep=5e-4)``
builds one in Python with the same defaults and checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from pathctl.config import (
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Config,
    Registry,
    SettingError,
    Vector,
    either,
    setting,
)
from pathctl.robot import Robot
from pathctl.sim.plant import PinocchioPlant, PinocchioPlantConfig, Plant

#: Plants by name; builders take (config, robot, mass_factor, period) and return a Plant.
PLANTS: Registry[Plant] = Registry("plant engine", "engine", "pinocchio")

#: MuJoCo's integrators by the names a scenario uses (``mujoco.mjtIntegrator`` members).
MUJOCO_INTEGRATORS = {
    "RK4": "mjINT_RK4",
    "implicitfast": "mjINT_IMPLICITFAST",
    "Euler": "mjINT_EULER",
}

_PER_JOINT = either(NONNEGATIVE, Vector())


@dataclass(frozen=True)
class MujocoPlantConfig(Config):
    """The same URDF on MuJoCo, an independent engine (:class:`~pathctl.sim.MujocoPlant`)."""

    what = "the mujoco plant"
    #: A plant that simulates contact: its builder takes the arm's collision geometry and the
    #: obstacles (a :class:`~pathctl.robot.collision.Collisions`) as a fifth argument.
    contact: ClassVar[bool] = True
    timestep: float = setting(
        1e-3, unit="s", doc="MuJoCo's timestep (a divisor of the control period)", check=POSITIVE
    )
    integrator: str = setting(
        "RK4",
        doc="MuJoCo's integrator: " + ", ".join(MUJOCO_INTEGRATORS),
        check=Choice(tuple(MUJOCO_INTEGRATORS)),
    )
    joint_damping: Any = setting(
        None,
        unit="N·m·s/rad | N·s/m",
        doc="joint damping: one value or one per joint (default: the URDF's <dynamics>)",
        check=_PER_JOINT,
    )
    frictionloss: Any = setting(
        None,
        unit="N·m | N",
        doc="joint friction loss: one value or one per joint (default: the URDF's)",
        check=_PER_JOINT,
    )
    armature: Any = setting(
        None,
        unit="kg·m² | kg",
        doc="joint armature: one value or one per joint (default: the URDF's, 0)",
        check=_PER_JOINT,
    )
    min_mass: float = setting(
        1e-6, unit="kg", doc="bodies lighter than this are raised to it", check=POSITIVE
    )
    min_inertia: float = setting(
        1e-9, unit="kg·m²", doc="principal inertias under this are raised to it", check=POSITIVE
    )

    def check_period(self, period: float) -> None:
        """Refuse a control period (s) that is not a whole number of timesteps."""
        steps = period / self.timestep
        n = round(steps)
        if n < 1 or abs(steps - n) > 1e-6 * max(1.0, steps):
            k = max(1, round(steps))
            raise SettingError(
                f"{{where}}timestep = {self.timestep:g} s does not divide the control period"
                f" {period:g} s: give a divisor such as {period / k:g} or {period / (2 * k):g} s"
            )


def make_plant(
    engine: str,
    robot: Robot,
    *,
    mass_factor: float = 1.0,
    period: float | None = None,
    **settings: Any,
) -> Plant:
    """The plant ``engine`` of :data:`PLANTS` for ``robot`` from its settings."""
    return PLANTS.build(engine, robot, mass_factor, period, **settings)


@PLANTS.register(
    "pinocchio", "the controller's own model (Pinocchio's ABA, RK4 substeps)", PinocchioPlantConfig
)
def _pinocchio(
    c: PinocchioPlantConfig, robot: Robot, mass_factor: float, period: float | None
) -> Plant:
    return PinocchioPlant(robot, mass_factor=mass_factor, substeps=c.substeps, friction=c.friction)


@PLANTS.register("mujoco", "the same URDF on MuJoCo, an independent engine", MujocoPlantConfig)
def _mujoco(
    c: MujocoPlantConfig,
    robot: Robot,
    mass_factor: float,
    period: float | None,
    collisions: Any = None,
) -> Plant:
    from pathctl.sim.mujoco_plant import MujocoPlant

    if period is not None:
        c.check_period(period)
    return MujocoPlant(robot, mass_factor=mass_factor, config=c, collisions=collisions)
