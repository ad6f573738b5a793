"""The robot layer: any fixed-base URDF manipulator on Pinocchio (:class:`Robot`: guidance point
k(q), its Jacobian J and J̇ q̇, M, C, D, the regressor, inverse kinematics) and the unknown inertial
parameters π = π0 + A a of the adaptive law (eq. 11). It knows no path."""

from pathctl.robot.parameters import UnknownParameters
from pathctl.robot.robot import Robot, example_robot_names, shipped_robots, shipped_urdf

__all__ = ["Robot", "UnknownParameters", "example_robot_names", "shipped_robots", "shipped_urdf"]
