"""Moved to :mod:`pathctl.control.tasks.barrier` (read from here until the next release)."""

import warnings

from pathctl.control.tasks.barrier import SATURATION, LimitBarrier

warnings.warn(
    "pathctl.control.joint_limits moved to pathctl.control.tasks.barrier",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = ["SATURATION", "LimitBarrier"]
