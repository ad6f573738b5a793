"""A run whose pace is held at rest ends as "stalled", saying what holds it.

The limits (:mod:`pathctl.control.time_scaling`) and the singularity guard keep the arm safe by
slowing the pace: the time scale α φ (1: the nominal pace) can fall to 0 and stay there, when a
collision pair sits at its margin, a joint at its limit, or gravity beyond an effort limit. The arm
then stands still, and a run that went on to its duration would say "completed" of an arm that
never followed its path. :class:`StallWatch` ends such a run: when α φ stays under
``stall_scale`` for ``stall_time`` seconds (:class:`~pathctl.sim.base.RunConfig`) it raises
:class:`Stalled` with what held the pace (the pair and its distance, or the joint and its limit),
from when and where (t, s), and what to change.
"""

from __future__ import annotations

import math
from typing import Any

from pathctl.paths import FloatArray
from pathctl.sim.base import RunConfig, SimulationStop


class Stalled(SimulationStop):
    """The pace was held at rest for the run's ``stall_time``: status ``"stalled"``."""

    status = "stalled"


class StallWatch:
    """Watches the pace's time scale over a run (see the module's docstring)."""

    def __init__(self, follower: Any, run: RunConfig) -> None:
        self.follower = follower
        self.time, self.scale = run.stall_time, run.stall_scale
        self.since: tuple[float, float, str] | None = None  # (t, s, binding) when it was held

    def update(self, t: float, s: float, scale: float, binding: str, q: FloatArray) -> None:
        """The pace at t (s) ran at ``scale`` = α φ of nominal, held by ``binding`` (the
        limiter's name for it); raise :class:`Stalled` once held long enough."""
        if not self.time or scale >= self.scale:
            self.since = None
            return
        if self.since is None:
            self.since = (t, s, binding)
        t0, s0, first = self.since
        if t - t0 >= self.time:
            raise Stalled(self.message(t0, s0, binding or first, q))

    def message(self, t0: float, s0: float, binding: str, q: FloatArray) -> str:
        """What held the pace from (t0, s0), and what to change."""
        held, advice = self.cause(binding, q)
        return (
            f"the arm stalled: from t = {t0:.4g} s (s = {s0:.4g} m) the pace was held under"
            f" {self.scale:g} of nominal for {self.time:g} s by {held}; {advice}"
        )

    def cause(self, binding: str, q: FloatArray) -> tuple[str, str]:
        """(what holds the pace, what to change), from the limiter's binding name."""
        kind, _, name = binding.partition(" ")
        if kind == "collision":
            return self._collision(name, q)
        limits = getattr(self.follower, "limits", None)
        if kind in ("position", "velocity", "acceleration", "effort") and limits is not None:
            if name in limits.names:
                return self._joint(kind, name, q)
        if binding == "saturated":
            return (
                "a limit that even a standing pace breaks (the command saturated)",
                "an effort limit under what holding the arm against gravity takes, or a start"
                " moving faster than its limits: check the arm's limits and its start",
            )
        if binding:
            return binding, "relax that limit, or move the path or the start"
        if getattr(self.follower.config, "guard_margin", 0.0):
            return (
                "the singularity guard (the margin to the orthogonal singularity under"
                f" guard_margin = {self.follower.config.guard_margin:g})",
                "keep the path's curvature radius larger than the arm's distance to it",
            )
        return "the pace's own time scale", "check the pace"

    def _collision(self, pair: str, q: FloatArray) -> tuple[str, str]:
        collisions = self.follower.collisions
        where, margin = "", math.nan
        if collisions is not None:
            margin = collisions.config.margin
            if pair in collisions.names:
                d = float(collisions.distances(q)[collisions.names.index(pair)])
                where = f" at {d * 1e3:.3g} mm"
        return (
            f"the pair {pair}{where} (margin {margin * 1e3:.3g} mm)",
            "start farther from it, move the path or the obstacle, or lower the collisions' margin",
        )

    def _joint(self, kind: str, name: str, q: FloatArray) -> tuple[str, str]:
        limits = self.follower.limits
        i = limits.names.index(name)
        if kind == "position":
            x = self.follower.robot.difference(self.follower.robot.neutral(), q)[i]
            lo, hi = limits.lower[i], limits.upper[i]
            return (
                f"joint {name} at its position limit (at {x:.4g}, limits [{lo:.4g}, {hi:.4g}])",
                "move the path or the start so that the joint need not pass its limit, or (a"
                " redundant arm) raise k_limits to keep it away",
            )
        value = {"velocity": limits.velocity, "acceleration": limits.acceleration}.get(
            kind, limits.effort
        )[i]
        return (
            f"joint {name}'s {kind} limit ({value:.4g})",
            "the path asks more of this joint than its limit gives even at the slowest pace:"
            " move the path or the start, or raise the limit",
        )


__all__ = ["StallWatch", "Stalled"]
