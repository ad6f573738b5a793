"""The joint friction a URDF declares (``<dynamics damping="..." friction="..."/>``), as a torque.

Pinocchio's model holds both per degree of freedom (``model.damping``, N·m·s/rad or N·s/m, and
``model.friction``, N·m or N). :class:`JointFriction` turns them into the torque the joints lose,
D q̇ + F tanh(q̇ / ε): viscous damping, and Coulomb friction smoothed over ``ε`` (rad/s or m/s) so
that the closed loop's right-hand side stays Lipschitz. The Pinocchio plant applies it; MuJoCo
applies the URDF's damping natively (its friction loss is a dry-friction constraint, which the
smooth term only approximates). The dynamic laws, with ``friction = true``, add the same expression
at the reference velocity q̇_ref (a feedforward): where the arm tracks its reference it cancels the
plant's friction, and the rest, D (q̇_ref − q̇), damps the velocity error. Computed from the
measured q̇ instead, it would be negative damping wherever the plant has less friction than the URDF
claims (a user's frictionless loop on xarm7, whose URDF declares 10 N·m·s/rad, diverged in 9 ms).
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
