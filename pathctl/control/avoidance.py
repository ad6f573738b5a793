"""Moved to :mod:`pathctl.control.constraints.collision_damper` (read from here until the next
release): ``damper_rows(collisions, q)`` is ``CollisionDamper(collisions).rows(q)``."""

import warnings
from typing import Any

from pathctl.control.constraints import CollisionDamper, Rows
from pathctl.paths import FloatArray

warnings.warn(
    "pathctl.control.avoidance moved to pathctl.control.constraints (CollisionDamper)",
    DeprecationWarning,
    stacklevel=2,
)


def damper_rows(collisions: Any, q: FloatArray) -> Rows | None:
    """``CollisionDamper(collisions).rows(q)``."""
    return CollisionDamper(collisions).rows(q)
