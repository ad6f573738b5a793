"""Where a digital loop's command is evaluated: the middle of the period it is held over.

A stepped loop measures (q, q̇) at t_k and holds its torque (or q̇_ref) constant until t_k + h. The
continuous law's torque changes over that period at the rate u̇; the held one equals its mean only
if it is evaluated at t_k + h/2. A hold evaluated at t_k acts as the continuous law delayed by h/2
(the zero-order hold's delay), and the error it leaves is first order in h: the RTR's default run
at 1 kHz ended 2.0e-4 from the continuous run, panda on its helix at 20 times its pace 1.9 mm off
its path against the continuous run's 0.46 mm.

:class:`Hold` predicts the state half a period ahead from the last two measurements,

    q̈ ≈ (q̇_k − q̇_(k−1)) / h,    q̇_m = q̇_k + h/2 q̈ = 1.5 q̇_k − 0.5 q̇_(k−1),
    q_m = q_k ⊕ (h/2 q̇_k + h²/8 q̈)                 (⊕ Pinocchio's ``integrate``),

and the follower evaluates the cascade there, with the virtual object and the pace's clock advanced
by h/2 as well. The error against the continuous loop is then second order in h (the RTR at 1 kHz:
1.4e-7). The prediction takes the arm's own acceleration, whatever drives it: a first version took
the model's (ABA under the last torque), and on a plant 20 % heavier than the model the adaptive
law's error at 20 s grew from 2.8e-5 m to 2.0e-3 m. The price is the velocity's noise, which reaches
the law with the gain √(1.5² + 0.5²) = 1.58 instead of 1.
"""

from __future__ import annotations

import pinocchio as pin

from pathctl.paths import FloatArray
from pathctl.robot import Robot


class Hold:
    """The half-period prediction of ``robot``'s state (see the module); it keeps the last
    measured joint velocity."""

    def __init__(self, robot: Robot) -> None:
        self.model = robot.model
        self._v: FloatArray | None = None

    def reset(self, v: FloatArray) -> None:
        """The joint velocity measured at the start (rad/s or m/s)."""
        self._v = v.copy()

    def midpoint(self, q: FloatArray, v: FloatArray, h: float) -> tuple[FloatArray, FloatArray]:
        """(q, q̇) predicted h/2 s ahead of the measured (q, v), h (s) the period since the last
        call (and the coming one); the measurement is kept for the next call."""
        last, self._v = self._v, v.copy()
        if last is None or not h > 0.0:
            return q, v
        qddot = (v - last) / h
        half = 0.5 * h
        return pin.integrate(self.model, q, half * v + 0.5 * half * half * qddot), v + half * qddot
