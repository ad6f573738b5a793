"""The cascade of Section 4, and the component that runs it: :class:`PathFollower`.

- :mod:`~pathctl.control.path_state`: the guidance point relative to the path (d, ξ, δ, P, R) in
  the three formulations;
- :mod:`~pathctl.control.pace`: the :class:`Pace` protocol and its profiles (constant, trapezoid,
  S-curve, tabulated), :mod:`~pathctl.control.toppra_pace` the time-optimal one,
  :mod:`~pathctl.control.paces` the kinds by name (:data:`PACES`);
- :mod:`~pathctl.control.kinematic`: the kinematic law (41) with its exact rate;
- :mod:`~pathctl.control.dynamic`: the :class:`DynamicController` base, the computed-torque law
  (42) and the adaptive law (51)-(52);
- :mod:`~pathctl.control.follower`: :class:`PathFollower` (reset, step, rates) and its
  :class:`Command`; :mod:`~pathctl.control.assembly` a whole follower from one
  :class:`CascadeConfig` (``PathFollower.from_config``).

This layer knows no plant: simulators, other engines and real arms drive a follower from outside.
"""

from pathctl.control.assembly import CascadeConfig
from pathctl.control.command import Command
from pathctl.control.dynamic import (
    DYNAMICS,
    AdaptiveConfig,
    AdaptiveController,
    ComputedTorque,
    ComputedTorqueConfig,
    DynamicController,
)
from pathctl.control.follower import PathFollower, frame_span
from pathctl.control.follower_config import FollowerConfig
from pathctl.control.gains import gain_matrix
from pathctl.control.kinematic import KinematicConfig, KinematicController, KinematicOutput
from pathctl.control.pace import (
    ConstantConfig,
    ConstantPace,
    Pace,
    SCurvePace,
    TabulatedPace,
    TrapezoidConfig,
    TrapezoidPace,
)
from pathctl.control.paces import PACES, ToppraConfig, make_pace
from pathctl.control.path_state import FORMULATIONS, PathState, check_formulation

__all__ = [
    "DYNAMICS",
    "PACES",
    "AdaptiveConfig",
    "CascadeConfig",
    "ComputedTorqueConfig",
    "ConstantConfig",
    "FollowerConfig",
    "KinematicConfig",
    "ToppraConfig",
    "TrapezoidConfig",
    "make_pace",
    "FORMULATIONS",
    "AdaptiveController",
    "Command",
    "ComputedTorque",
    "ConstantPace",
    "DynamicController",
    "KinematicController",
    "KinematicOutput",
    "Pace",
    "PathFollower",
    "PathState",
    "SCurvePace",
    "TabulatedPace",
    "TrapezoidPace",
    "check_formulation",
    "frame_span",
    "gain_matrix",
]
