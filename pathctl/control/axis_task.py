"""Moved to :mod:`pathctl.control.tasks.axis` (read from here until the next release)."""

import warnings

from pathctl.control.tasks.axis import AxisTask, axis_task

warnings.warn(
    "pathctl.control.axis_task moved to pathctl.control.tasks.axis",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = ["AxisTask", "axis_task"]
