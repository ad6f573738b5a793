"""The joint friction a URDF declares (``<dynamics damping="..." friction="..."/>``), as a torque.

Pinocchio's model holds both per degree of freedom (``model.damping``, N·m·s/rad or N·s/m, and
``model.friction``, N·m or N). :class:`JointFriction` turns them into the torque the joints lose,
D q̇ + F tanh(q̇ / ε): viscous damping, and Coulomb friction smoothed over ``ε`` (rad/s or m/s) so
that the closed loop's right-hand side stays Lipschitz. The Pinocchio plant applies it and the
dynamic laws compensate it with the same expression, so a model that matches the plant cancels it
exactly; MuJoCo applies the URDF's damping natively (its friction loss is a dry-friction
constraint, which the smooth term only approximates).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pathctl.paths import FloatArray

#: The velocity (rad/s or m/s) over which Coulomb friction reaches 76 % of its value (tanh(1)).
SMOOTHING = 1e-2


class JointFriction:
    """D q̇ + F tanh(q̇ / ε) per degree of freedom, from a Pinocchio model."""

    def __init__(self, model: pin.Model, smoothing: float = SMOOTHING) -> None:
        self.damping = np.array(model.damping, dtype=float)
        self.coulomb = np.array(model.friction, dtype=float)
        self.smoothing = float(smoothing)
        #: Whether there is any friction to apply or compensate.
        self.active = bool(np.any(self.damping) or np.any(self.coulomb))

    def torque(self, v: FloatArray) -> FloatArray:
        """The friction torque at joint velocity v (nv; N·m or N), opposing the motion."""
        out = self.damping * v
        if np.any(self.coulomb):
            out = out + self.coulomb * np.tanh(v / self.smoothing)
        return out
