"""Where a digital loop's command is evaluated: the middle of the period it is held over.

A stepped loop measures (q, q̇) at t_k and holds its torque (or q̇_ref) constant until t_k + h. The
continuous law's torque changes over that period at the rate u̇; the held one equals its mean only
if it is evaluated at t_k + h/2. A hold evaluated at t_k acts as the continuous law delayed by h/2
(the zero-order hold's delay), and the path error it leaves is first order in h: panda on its
helix at 20 times its pace was 1.9 mm off at 1 kHz against 0.46 mm in the continuous run.

:meth:`Hold.midpoint` predicts the state half a period ahead from the measurement, under the model's
acceleration with the last command still applied,

    q̈ = M(q)⁻¹ (u_(k−1) − C(q, q̇) q̇ − g(q))          (Pinocchio's ABA),
    q_m = q ⊕ (h/2 q̇ + h²/8 q̈),    q̇_m = q̇ + h/2 q̈,

(⊕ Pinocchio's ``integrate``), and the follower evaluates the cascade there, with the virtual
object and the pace's clock advanced by h/2 as well. The new command differs from the last by
O(h), so q̇_m is right to O(h²); the prediction is a model's, not a difference of measurements,
so it adds no derivative action, and the loop's gains on q and q̇ are those of the unpredicted
law to O(h K). The same run's error is then 0.48 mm at 1 kHz.
"""

from __future__ import annotations

import pinocchio as pin

from pathctl.paths import FloatArray
from pathctl.robot import Robot


class Hold:
    """The half-period prediction of ``robot``'s state (see the module), with its own Pinocchio
    data."""

    def __init__(self, robot: Robot) -> None:
        self.model = robot.model
        self._data = robot.model.createData()

    def midpoint(
        self, q: FloatArray, v: FloatArray, u: FloatArray, h: float
    ) -> tuple[FloatArray, FloatArray]:
        """(q, q̇) predicted h/2 s ahead of the measured (q, v) under the model's acceleration
        with the command u (N·m or N; the last one) held, h (s) the coming period."""
        qddot = pin.aba(self.model, self._data, q, v, u)
        half = 0.5 * h
        q_m = pin.integrate(self.model, q, half * v + 0.5 * half * half * qddot)
        return q_m, v + half * qddot
