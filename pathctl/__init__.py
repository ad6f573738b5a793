"""pathctl: path following for robot manipulators described by URDF (Dyba & Mazur).

Data flows one way, one subpackage per stage:

    paths (r(s)) -> frames (S(s)) -> robot (k(q), J, M) -> control (PathFollower) -> sim (plants,
    Results) -> viz (plots, meshcat), with app (scenarios, CLI, sweeps) on top.

The names users type are importable from here.
"""

from pathctl.app.scenario import Scenario
from pathctl.control import (
    AdaptiveController,
    Command,
    ComputedTorque,
    ConstantPace,
    DynamicController,
    KinematicController,
    Pace,
    PathFollower,
    SCurvePace,
    TrapezoidPace,
)
from pathctl.exceptions import PathctlError
from pathctl.frames import FRAME_VARIANTS, Bishop, Frame, FrameSample, SerretFrenet, make_frame
from pathctl.paths import (
    BlendedPolyline,
    BSplinePath,
    Circle,
    Curve,
    Helix,
    Line,
    Shifted,
    WaypointSpline,
)
from pathctl.robot import Robot, UnknownParameters
from pathctl.sim import (
    NonIdeal,
    PinocchioPlant,
    Plant,
    Results,
    simulate,
    simulate_sampled,
)

__version__ = "0.1.0"


def __getattr__(name: str):
    """:class:`MujocoPlant` on first use: MuJoCo's import is left to the runs that need it."""
    if name == "MujocoPlant":
        from pathctl.sim.mujoco_plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "FRAME_VARIANTS",
    "AdaptiveController",
    "BSplinePath",
    "Bishop",
    "BlendedPolyline",
    "Circle",
    "Command",
    "ComputedTorque",
    "ConstantPace",
    "Curve",
    "DynamicController",
    "Frame",
    "FrameSample",
    "Helix",
    "KinematicController",
    "Line",
    "NonIdeal",
    "Pace",
    "PathFollower",
    "PathctlError",
    "MujocoPlant",
    "PinocchioPlant",
    "Plant",
    "Results",
    "Robot",
    "SCurvePace",
    "Scenario",
    "SerretFrenet",
    "Shifted",
    "TrapezoidPace",
    "UnknownParameters",
    "WaypointSpline",
    "make_frame",
    "simulate",
    "simulate_sampled",
]
