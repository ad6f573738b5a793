"""The posture task of a redundant arm: a rest posture kept in the null space.

z = −k_null (q ⊖ q_rest), ż = −k_null q̇ (⊖ the configuration manifold's difference, ``pin.
difference``): added as (I − J⁺J) z, it pulls the joints toward q_rest without moving the
guidance point. q_rest is the plan's (the config's, or the start posture of a redundant arm).
"""

from __future__ import annotations

from typing import Any

import pinocchio as pin

from pathctl.control.plan import Plan
from pathctl.paths import FloatArray


class PostureTask:
    """z = −k_null (q ⊖ q_rest) on ``model`` (a Pinocchio model) with gain ``k_null`` (1/s)."""

    def __init__(self, model: Any, k_null: float) -> None:
        self.model = model
        self.k_null = float(k_null)

    def motion(
        self, plan: Plan, q: FloatArray, x: FloatArray, qdot: FloatArray, gain_scale: float
    ) -> tuple[FloatArray, FloatArray] | None:
        """(z, ż), or None without a rest posture (:class:`~pathctl.control.tasks.NullTask`)."""
        if plan.q_rest is None:
            return None
        k = self.k_null * gain_scale
        return -k * pin.difference(self.model, plan.q_rest, q), -k * qdot
