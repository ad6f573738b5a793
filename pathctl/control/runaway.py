"""The virtual object's runaway bound: when ṡ says the loop has diverged.

A loop that goes wrong drives the virtual object off along the path (s to −59 m on z1 in 0.48 s,
to 485 m on xarm7). The bound is |ṡ| <= ``factor`` x max(top speed of the pace over the run,
:data:`RUNAWAY_FLOOR`) (m/s); past it the run ends as "diverged" at the first sign, not later at a
frame's span.
"""

from __future__ import annotations

import numpy as np

from pathctl.control.pace import Pace
from pathctl.exceptions import DivergedError

#: The smallest top speed the runaway bound is measured against (m/s): a pace at rest still lets
#: the virtual object follow an arm that corrects its start error.
RUNAWAY_FLOOR = 0.05


def top_speed(pace: Pace, horizon: float, samples: int = 257) -> float:
    """The largest |ṡ_d| (m/s) of ``pace`` over [0, ``horizon``] s, sampled."""
    return max(abs(pace(float(t))[1]) for t in np.linspace(0.0, horizon, samples))


class RunawayBound:
    """|ṡ| beyond ``factor`` times the top speed of ``pace`` over ``horizon`` s (at least
    :data:`RUNAWAY_FLOOR`) is a runaway."""

    def __init__(self, pace: Pace, horizon: float, factor: float) -> None:
        self.factor = float(factor)
        #: the bound on |ṡ| (m/s)
        self.bound = self.factor * max(top_speed(pace, horizon), RUNAWAY_FLOOR)

    def check(self, t: float, s: float, sdot: float) -> None:
        """Raise :class:`~pathctl.exceptions.DivergedError` when ṡ (m/s) at (t, s) is past the
        bound, with the likely causes."""
        if abs(sdot) > self.bound:
            raise DivergedError(
                f"the loop diverged at t = {t:.6g} s (s = {s:.6g} m): the virtual object"
                f" runs along the path at ṡ = {sdot:.3g} m/s, beyond {self.bound:.3g}"
                f" m/s ({self.factor:g} times the pace's top speed); the arm is not"
                " tracking its references: look for gains the plant cannot follow (Kk, Kd), a"
                " plant with less friction or mass than the model, or torques cut by the plant"
            )
