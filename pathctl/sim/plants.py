"""The plants by name (:data:`PLANTS`), each with its config: what ``[plant] engine`` chooses.

A builder takes (config, robot, mass_factor, period) and returns a :class:`~pathctl.sim.Plant`:
``mass_factor`` scales the plant's inertial parameters against the controller's model, ``period``
(s) is the control period it will be advanced by, checked here so that a plant that cannot step
by it is refused before the run (not found halfway). ``make_plant("mujoco", robot, timestep=5e-4)``
builds one in Python with the same defaults and checks.
"""

from __future__ import annotations

from typing import Any

from pathctl.config import (
    Registry,
)
from pathctl.robot import Robot
from pathctl.sim.mujoco_plant import MujocoPlant, MujocoPlantConfig
from pathctl.sim.plant import PinocchioPlant, PinocchioPlantConfig, Plant

#: Plants by name; builders take (config, robot, mass_factor, period) and return a Plant.
PLANTS: Registry[Plant] = Registry("plant engine", "engine", "pinocchio")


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
    if period is not None:
        c.check_period(period)
    return MujocoPlant(robot, mass_factor=mass_factor, config=c, collisions=collisions)
