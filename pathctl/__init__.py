"""pathctl: path following for robot manipulators described by URDF (Dyba & Mazur).

Data flows one way, one subpackage per stage:

    paths (r(s)) -> frames (S(s)) -> robot (k(q), J, M) -> control (PathFollower) -> sim (plants,
    Results) -> viz (plots, meshcat), with app (scenarios, CLI, sweeps) on top.

The names users type are importable from here; each is imported on first use, so that ``import
pathctl`` (or ``import pathctl.paths``) loads only what it needs: no Pinocchio, no MuJoCo, no app.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Where each public name lives.
_EXPORTS = {
    "pathctl.app.scenario": ("Scenario",),
    "pathctl.config": ("Tagged",),
    "pathctl.control": (
        "DYNAMICS",
        "PACES",
        "AdaptiveConfig",
        "AdaptiveController",
        "CascadeConfig",
        "Command",
        "ComputedTorque",
        "ComputedTorqueConfig",
        "ConstantPace",
        "DynamicController",
        "FollowerConfig",
        "KinematicConfig",
        "KinematicController",
        "Pace",
        "PathFollower",
        "SCurvePace",
        "TrapezoidPace",
    ),
    "pathctl.exceptions": ("PathctlError",),
    "pathctl.frames": (
        "FRAME_VARIANTS",
        "FRAMES",
        "Bishop",
        "Frame",
        "FrameSample",
        "SerretFrenet",
        "make_frame",
    ),
    "pathctl.paths": (
        "PATHS",
        "BlendedPolyline",
        "BSplinePath",
        "Circle",
        "Curve",
        "Helix",
        "Line",
        "Path",
        "Shifted",
        "WaypointSpline",
        "make_path",
        "read_points",
    ),
    "pathctl.paths.gcode": ("read_gcode",),
    "pathctl.paths.segments": ("WorkFrame",),
    "pathctl.paths.svg": ("read_svg",),
    "pathctl.robot": ("Robot", "RobotConfig", "ToolConfig", "UnknownParameters", "load_robot"),
    "pathctl.robot.collision": ("CollisionConfig", "Collisions"),
    "pathctl.robot.limits": ("LimitsConfig",),
    "pathctl.robot.obstacles": ("Obstacle",),
    "pathctl.sim": (
        "PLANTS",
        "IntegratorConfig",
        "LoopRecorder",
        "NonIdeal",
        "RunConfig",
        "PinocchioPlant",
        "Plant",
        "Results",
        "simulate",
        "simulate_sampled",
    ),
    "pathctl.sim.mujoco_plant": ("MujocoPlant",),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    """A public name, imported from its subpackage on first use."""
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    if name == "Results":  # its figures and playback in Jupyter are the app layer's
        importlib.import_module("pathctl.app.notebook")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])


if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from pathctl.app.scenario import Scenario
    from pathctl.config import Tagged
    from pathctl.control import (
        DYNAMICS,
        PACES,
        AdaptiveConfig,
        AdaptiveController,
        CascadeConfig,
        Command,
        ComputedTorque,
        ComputedTorqueConfig,
        ConstantPace,
        DynamicController,
        FollowerConfig,
        KinematicConfig,
        KinematicController,
        Pace,
        PathFollower,
        SCurvePace,
        TrapezoidPace,
    )
    from pathctl.exceptions import PathctlError
    from pathctl.frames import (
        FRAME_VARIANTS,
        FRAMES,
        Bishop,
        Frame,
        FrameSample,
        SerretFrenet,
        make_frame,
    )
    from pathctl.paths import (
        PATHS,
        BlendedPolyline,
        BSplinePath,
        Circle,
        Curve,
        Helix,
        Line,
        Path,
        Shifted,
        WaypointSpline,
        make_path,
    )
    from pathctl.robot import Robot, RobotConfig, ToolConfig, UnknownParameters, load_robot
    from pathctl.robot.collision import CollisionConfig, Collisions
    from pathctl.robot.limits import LimitsConfig
    from pathctl.robot.obstacles import Obstacle
    from pathctl.sim import (
        PLANTS,
        IntegratorConfig,
        LoopRecorder,
        NonIdeal,
        PinocchioPlant,
        Plant,
        Results,
        RunConfig,
        simulate,
        simulate_sampled,
    )
    from pathctl.sim.mujoco_plant import MujocoPlant
