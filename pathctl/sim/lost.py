"""A run whose arm leaves its path ends as "off-path", at the first sign, saying how far and why.

The laws of Section 4 bring the guidance point to the path and keep it there: the distance
|d| = |p − r(s)| (eq. 14) decays from its start. When it grows instead, the arm is not doing what
the laws assume (a plant whose friction the controller does not know, gains the plant cannot
follow, a joint held at a limit), and a run that went on to its duration ended "completed" with
the tool 0.16 m from its path (xarm7 on the Pinocchio plant, its URDF's friction uncompensated).
:class:`PathWatch` ends it "off-path": at once when |d| exceeds both :data:`LOST` times
``path_tolerance`` (:class:`~pathctl.sim.base.RunConfig`) and twice its start's distance, and at
the end when the last instant is still beyond ``path_tolerance`` and twice the start. A transient
that recovers passes (the RTR caught up with a pace that jumps to 0.2 m/s from rest 33 mm off its
line, and came back), and so does a run that starts far off and converges.
"""

from __future__ import annotations

import math
from typing import Any

from pathctl.paths import FloatArray
from pathctl.sim.base import RunConfig, SimulationStop

#: How many ``path_tolerance`` away a run ends at once (beyond it, at its last instant only).
LOST = 5.0


class OffPath(SimulationStop):
    """The guidance point left its path: status ``"off-path"``."""

    status = "off-path"


class PathWatch:
    """Watches the guidance point's distance to the path over a run (the module's docstring)."""

    def __init__(self, follower: Any, run: RunConfig) -> None:
        self.follower = follower
        self.tolerance = run.path_tolerance
        self.start: float | None = None  #: |d| at the first instant watched (m)

    def update(self, t: float, s: float, d: FloatArray, last: bool = False) -> None:
        """The guidance point at t (s) lies at d = Sᵀ(p − r(s)) (m) from the virtual object at s
        (``last``: the run's last instant); raise :class:`OffPath` once it has strayed (the
        module's docstring)."""
        distance = math.sqrt(float(d[0]) ** 2 + float(d[1]) ** 2 + float(d[2]) ** 2)
        if self.start is None:
            self.start = distance
        if not self.tolerance:
            return
        bound = (1.0 if last else LOST) * self.tolerance
        if distance <= max(bound, 2.0 * self.start):
            return
        raise OffPath(
            f"the arm left its path: at t = {t:.4g} s (s = {s:.4g} m) the guidance point is"
            f" {distance * 1e3:.3g} mm from it, beyond {'' if last else f'{LOST:g} x '}"
            f"path_tolerance = {self.tolerance * 1e3:g} mm (it started {self.start * 1e3:.3g} mm"
            f" off){' at the end of the run' if last else ''}; {self.advice()}"
        )

    def advice(self) -> str:
        """What commonly makes an arm lag its references, for this follower."""
        model = getattr(getattr(self.follower, "robot", None), "model", None)
        law = getattr(getattr(self.follower, "dynamic", None), "config", None)
        causes = []
        if model is not None and (any(model.damping) or any(model.friction)):
            if not getattr(law, "friction", True):
                causes.append(
                    "the URDF's joint friction, which a plant may apply and the controller does"
                    " not compensate (the dynamic law's friction = true adds it along the"
                    " reference)"
                )
        causes.append("gains the plant cannot follow (Kk, Kd), or a plant unlike the model")
        return "likely causes: " + "; else ".join(causes)


__all__ = ["OffPath", "PathWatch"]
