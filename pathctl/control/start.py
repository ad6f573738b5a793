"""Where a :class:`~pathctl.control.PathFollower` starts: the start rule for s (projection, nearest
point, or a number) and the window it searches, the checks of the start (joint limits, contact,
margin), the frame's table span for a run, and the checks of a run's pace against the path (its
ends, its corners). The follower's settings of these are its
:class:`~pathctl.control.FollowerConfig`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pathctl.control.pace import Pace, time_off_path
from pathctl.control.path_state import PathState
from pathctl.exceptions import InvalidParameterError, ProjectionError
from pathctl.paths import Curve, FloatArray
from pathctl.robot import Robot

#: Rules for the start s when :meth:`PathFollower.reset` is not given one.
START_RULES = ("projection", "nearest")


def frame_span(curve: Curve, s0: float, pace: Pace, duration: float) -> tuple[float, float]:
    """The s-range (m) a frame's table must cover for a run of ``duration`` s from s0: the pace's
    span, widened by half its length (at least 2 m) for the virtual object's transient, within the
    curve's domain."""
    lo, hi = pace.span(duration)
    margin = max(2.0, 0.5 * (hi - lo))
    return (max(curve.s_min, min(lo, s0) - margin), min(curve.s_max, max(hi, s0) + margin))


def check_start_limits(robot: Robot, q: FloatArray) -> None:
    """Refuse a start configuration outside the joint limits, naming the joints."""
    outside = robot.limit_violations(q)
    if outside:
        raise InvalidParameterError(
            "the arm starts outside its joint limits: "
            + ", ".join(f"{name} = {v:.4g} (limit {lim:.4g})" for name, v, lim in outside)
            + "; start from a configuration q inside them"
        )


def check_corners(pace: Pace, curve: Curve, duration: float) -> None:
    """Refuse a run whose pace takes the virtual object through a corner of the path (a G0 join:
    the tangent turns at once) without coming to rest there: no frame can turn at speed. A pace
    stops at a corner when its ``stops`` include it (:class:`~pathctl.control.pace.StopsPace`)."""
    lo, hi = pace.span(duration)
    corners = [s for s, level, _, _ in curve.continuity() if level == 0 and lo < s < hi]
    stops = getattr(pace, "stops", ())
    missed = [s for s in corners if not any(abs(s - x) <= 1e-9 for x in stops)]
    if missed:
        raise InvalidParameterError(
            f"the path turns at a corner at s = {missed[0]:.6g} m (G0) and the pace goes through it:"
            ' blend the corners (corner_radius), or stop at them (a "trapezoid" pace stops at'
            " every corner on its way)"
        )


def check_start_clear(collisions: Any, q: FloatArray) -> None:
    """Refuse a start configuration in contact (with itself or an obstacle), naming the pair and
    the depth (m); ``collisions`` a :class:`~pathctl.robot.collision.Collisions` or None."""
    hit = None if collisions is None else collisions.first_contact(q[None, :])
    if hit is not None:
        _, contact = hit
        raise InvalidParameterError(
            f"the arm starts in contact: {contact.pair} overlap by {-contact.distance:.3g} m at"
            f" q0 = {np.round(q, 4).tolist()}; start from a configuration clear of it"
        )


def start_arc_length(
    curve: Curve, p: FloatArray, rule: str | float, window: tuple[float, float]
) -> float:
    """The start s (m) for the guidance point p by ``rule``: "projection" (the orthogonal projection
    nearest the start of ``window``), "nearest" (the nearest point of the window, orthogonal or an
    end of it), or a number."""
    lo, hi = window
    if rule == "projection":
        try:
            return curve.project(p, window=(lo, hi))
        except ProjectionError as exc:
            raise ProjectionError(
                f"{exc}; widen the window, or start from the nearest point (start ="
                ' "nearest") with formulation = "non-orthogonal", which needs no orthogonal'
                " projection"
            ) from exc
    if rule == "nearest":
        grid = np.linspace(lo, hi, 20001)
        return float(grid[np.argmin(np.linalg.norm(curve(grid) - p, axis=1))])
    return float(rule)


def search_window(path: Curve, window: Sequence[float] | None) -> tuple[float, float]:
    """The finite s-range (m) where a start rule searches: ``window`` clipped to the path's domain,
    or by default the bounded domain (5 m from its start if unbounded)."""
    if window is None:
        lo = path.s_min if math.isfinite(path.s_min) else 0.0
        hi = path.s_max if math.isfinite(path.s_max) else lo + 5.0
        return lo, hi
    try:
        lo, hi = (float(x) for x in window)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"window must be two arc lengths (s_lo, s_hi) in m, got {window!r}"
        ) from None
    lo, hi = max(lo, path.s_min), min(hi, path.s_max)
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise InvalidParameterError(
            f"window must be a finite range s_lo < s_hi inside the path's domain"
            f" [{path.s_min}, {path.s_max}], got {window!r}"
        )
    return lo, hi


def check_start_margin(frame: Any, p: FloatArray, formulation: str, margin_start: float) -> None:
    """Refuse a start at (or within ``margin_start`` of) the orthogonal singularity of the
    formulation, at the frame sample ``frame`` (the path at the start s) and the point p (m)."""
    if formulation == "non-orthogonal":
        return
    state = PathState.relate(frame, p, formulation)
    if not state.margin >= margin_start:
        hint = (
            " The on-path formulation is singular on the path itself (δ = 0): use formulation"
            ' = "off-path", or "non-orthogonal", which has no orthogonal singularity.'
            if formulation == "on-path"
            else ' Start elsewhere, or use formulation = "non-orthogonal", which drops the'
            " orthogonality constraint and with it this singularity."
        )
        raise InvalidParameterError(
            f"the start is at the orthogonal singularity: margin {state.margin:.3g} <"
            f" {margin_start:g} (<dT/ds, p - r> = {state.delta:.6g}).{hint}"
        )


def check_run_on_path(pace: Pace, path: Curve, s_start: float, duration: float) -> None:
    """Refuse a run of ``duration`` s whose pace (already moved to start at ``s_start``) takes s_d
    off an open path, saying when and what to do instead."""
    t_off = time_off_path(pace, path.s_min, path.s_max, duration)
    if t_off is None:
        return
    end = "end" if pace(t_off)[0] > path.s_max else "start"
    bound = path.s_max if end == "end" else path.s_min
    raise InvalidParameterError(
        f"the pace takes s_d past the path's {end} (s = {bound:.4g} m) at t = {t_off:.4g} s of"
        f' the {duration:g} s run; use a pace that stops there (a "trapezoid" or'
        f' "toppra" pace with length <= {abs(bound - s_start):.4g} m), or a duration of at'
        f" most {t_off:.4g} s"
    )
