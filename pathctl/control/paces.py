"""The pace kinds by name (:data:`PACES`), each with its config: what ``[pace] type`` chooses.

A builder takes (config, robot, path, s0, q0) and returns (pace, report): the :class:`Pace` starting
at s0 (m) and a small dict for the run's metadata. ``make_pace("trapezoid", robot, path, s0, q0,
length=1.0, v_max=0.2, a_max=0.5)`` builds one in Python with the same defaults and checks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pathctl.config import Registry
from pathctl.control.feed_pace import FeedsConfig, feed_profile, piece_speeds, runs
from pathctl.control.pace import (
    ConstantConfig,
    ConstantPace,
    Pace,
    SCurvePace,
    StopsPace,
    TrapezoidConfig,
    TrapezoidPace,
)
from pathctl.control.toppra_pace import ToppraConfig, time_optimal_pace
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import Curve
from pathctl.robot import Robot

#: Pace kinds by name; builders take (config, robot, path, s0, q0) -> (pace, report).
PACES: Registry[tuple[Pace, dict[str, Any]]] = Registry("pace type", "type", "constant")


def make_pace(kind: str, robot: Robot, path: Curve, s0: float, q0: Any, **settings: Any) -> Pace:
    """The pace ``kind`` of :data:`PACES` from its settings, starting at s0 (m) with the arm at q0."""
    return PACES.build(kind, robot, path, s0, np.asarray(q0, dtype=float), **settings)[0]


def _end(length: float | None, path: Curve, s0: float, laps: int | None = None) -> float:
    """Where a rest-to-rest pace from s0 ends: ``length`` on, ``laps`` laps of a closed path, or
    (neither given) an open path's end."""
    if laps is not None:
        if length is not None:
            raise InvalidParameterError("give the pace a length or laps, not both")
        if path.period is None:
            raise InvalidParameterError(
                f"laps = {laps} is for a closed path (a circle, a closed waypoint list); {path!r}"
                " is open: give length"
            )
        return s0 + laps * float(path.period)
    if length is None:
        if not math.isfinite(path.s_max):
            raise InvalidParameterError(
                f"{path!r} has no end: give the pace a length (m)"
                + (" or laps" if path.period is not None else "")
            )
        return float(path.s_max)
    s_end = s0 + float(length)
    if s_end > path.s_max:
        raise InvalidParameterError(
            f"length = {length:g} m takes s to {s_end:.4g} m, past the path's end at"
            f" {path.s_max:.4g} m"
        )
    return s_end


@PACES.register("constant", "s_d = s(0) + ṡ_d t (eq. 58)", ConstantConfig)
def _constant(
    c: ConstantConfig, robot: Robot, path: Curve, s0: float, q0: Any
) -> tuple[Pace, dict]:
    return ConstantPace(float(c.sdot), s0), {"type": "constant"}


@PACES.register(
    "trapezoid",
    "rest to rest with a trapezoidal speed profile (jerk-limited S-curve with jerk)",
    TrapezoidConfig,
)
def _trapezoid(
    c: TrapezoidConfig, robot: Robot, path: Curve, s0: float, q0: Any
) -> tuple[Pace, dict]:
    s_end = _end(c.length, path, s0, c.laps)
    corners = [s for s, level, _, _ in path.continuity() if level == 0 and s0 < s < s_end]
    pace: Pace = TrapezoidPace(
        s0, s_end, float(c.v_max), float(c.a_max), float(c.dwell), bool(c.back)
    )
    if corners:  # an exact stop at each corner on the way
        if c.back or c.jerk is not None:
            raise InvalidParameterError(
                "a trapezoid pace that stops at the path's corners takes no back or jerk"
            )
        ends = [s0, *corners, s_end]
        moves = tuple(
            TrapezoidPace(a, b, float(c.v_max), float(c.a_max))
            for a, b in zip(ends[:-1], ends[1:], strict=True)
        )
        return StopsPace(moves), {"type": "trapezoid", "stops": corners}
    if c.jerk is not None:
        pace = SCurvePace(pace, float(c.jerk))  # type: ignore[arg-type]
    label = "trapezoid" if c.jerk is None else "s-curve"
    return pace, {"type": label, "maneuver_time": pace.duration}  # type: ignore[attr-defined]


@PACES.register(
    "feeds", "the tool path's own feeds (G-code F per move), rapids at a rapid speed", FeedsConfig
)
def _feeds(c: FeedsConfig, robot: Robot, path: Curve, s0: float, q0: Any) -> tuple[Pace, dict]:
    s_end = _end(None, path, s0)
    pieces = piece_speeds(path, c)
    corners = [s for s, level, _, _ in path.continuity() if level == 0 and s0 < s < s_end]
    pace = feed_profile(pieces, s0, s_end, float(c.a_max), corners)
    report = {"type": "feeds", "a_max": float(c.a_max), "feeds": runs(pieces)}
    return pace, {**report, "maneuver_time": pace.duration, "stops": list(pace.stops)}


@PACES.register(
    "toppra", "time-optimal under the URDF's velocity and effort limits (toppra)", ToppraConfig
)
def _toppra(c: ToppraConfig, robot: Robot, path: Curve, s0: float, q0: Any) -> tuple[Pace, dict]:

    s_end = _end(c.length, path, s0)
    pace, report = time_optimal_pace(robot, path, s0, s_end, q0, factor=float(c.factor))
    return pace, {"type": "toppra", **report}
