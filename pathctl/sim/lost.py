"""A run whose arm leaves its path ends as "off-path", at the first sign, saying how far and why.

The laws of Section 4 bring the guidance point to the path and keep it there: the distance
|d| = |p − r(s)| (eq. 14) decays from its start. When it grows instead, the arm is not doing what
the laws assume (a plant whose friction the controller does not know, gains the plant cannot
follow, a joint held at a limit), and a run that went on to its duration would end "completed" with
the tool 0.16 m from its path. :class:`PathWatch` ends it: when |d| exceeds both ``path_tolerance``
(:class:`~pathctl.sim.base.RunConfig`) and twice its value at the start, it raises :class:`OffPath`
with the distance, when and where, and what to look at. A run that starts far off and converges is
never stopped (its distance only falls).
"""

from __future__ import annotations

import math
from typing import Any

from pathctl.paths import FloatArray
from pathctl.sim.base import RunConfig, SimulationStop


class OffPath(SimulationStop):
    """The guidance point left its path: status ``"off-path"``."""

    status = "off-path"


class PathWatch:
    """Watches the guidance point's distance to the path over a run (the module's docstring)."""

    def __init__(self, follower: Any, run: RunConfig) -> None:
        self.follower = follower
        self.tolerance = run.path_tolerance
        self.start: float | None = None  #: |d| at the first instant watched (m)

    def update(self, t: float, s: float, d: FloatArray) -> None:
        """The guidance point at t (s) lies at d = Sᵀ(p − r(s)) (m) from the virtual object at s;
        raise :class:`OffPath` once it has strayed (the module's docstring)."""
        distance = math.sqrt(float(d[0]) ** 2 + float(d[1]) ** 2 + float(d[2]) ** 2)
        if self.start is None:
            self.start = distance
        if not self.tolerance or distance <= max(self.tolerance, 2.0 * self.start):
            return
        raise OffPath(
            f"the arm left its path: at t = {t:.4g} s (s = {s:.4g} m) the guidance point is"
            f" {distance * 1e3:.3g} mm from it, beyond path_tolerance = {self.tolerance * 1e3:g} mm"
            f" (it started {self.start * 1e3:.3g} mm off); {self.advice()}"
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
                    " reference; the pinocchio plant's friction = false leaves it out)"
                )
        causes.append("gains the plant cannot follow (Kk, Kd), or a plant unlike the model")
        return "likely causes: " + "; else ".join(causes)


__all__ = ["OffPath", "PathWatch"]
