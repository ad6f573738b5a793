"""The robot layer: any fixed-base URDF manipulator on Pinocchio (:class:`Robot`: guidance point
k(q), its Jacobian J and J̇ q̇, M, C, D, the regressor, inverse kinematics) and the unknown inertial
parameters π = π0 + A a of the adaptive law (eq. 11). It knows no path."""

from pathctl.robot.loading import (
    RobotConfig,
    example_robot_names,
    is_example_robot_data,
    load_robot,
    shipped_robots,
    shipped_urdf,
)
from pathctl.robot.parameters import UnknownParameters
from pathctl.robot.robot import Robot, Snapshot
from pathctl.robot.tool import ToolConfig, mounted

__all__ = [
    "Robot",
    "Snapshot",
    "RobotConfig",
    "ToolConfig",
    "UnknownParameters",
    "example_robot_names",
    "is_example_robot_data",
    "load_robot",
    "mounted",
    "shipped_robots",
    "shipped_urdf",
]
