"""The arm's limits in one place: position, velocity, acceleration and effort, per joint.

:class:`LimitsConfig` says where they come from (the URDF's, scaled by a factor, or per-joint
values) and whether the loop respects them; :class:`JointLimits` holds the numbers (nv each; rad or
m, rad/s or m/s, rad/s² or m/s², N·m or N; ``inf`` where there is none) and finds what a record
breaks. The URDF's ``<limit>`` gives position, velocity and effort; acceleration is never in a
URDF, so it is bounded only when a scenario or a user gives it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from pathctl.config import POSITIVE, Config, Flag, Number, Vector, either, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray

#: Limit values at or above this are "none given" (urdfdom and Pinocchio fill a missing one with
#: the largest double).
NO_LIMIT = 1e30

#: The kinds of limit, in the order the tables list them.
KINDS = ("position", "velocity", "acceleration", "effort")

_PER_JOINT = either(POSITIVE, Vector(positive=True))


class LimitsWarning(UserWarning):
    """A joint without a velocity or effort limit in its URDF (said once, at load)."""


@dataclass(frozen=True)
class LimitsConfig(Config):
    """Where the arm's limits come from, and whether the loop keeps to them.

    With ``enabled`` (the default, as on a real arm) the follower slows the pace, and scales the
    correction with it, so that its references and commands stay within the velocity,
    acceleration and effort limits (:mod:`pathctl.control.time_scaling`).
    """

    what = "the limits"
    enabled: bool = setting(
        True, doc="keep the commands within the limits (slowing the pace)", check=Flag()
    )
    velocity_factor: float = setting(
        1.0, doc="the URDF's velocity limits times this", check=Number(0, 1e6, open_lo=True)
    )
    effort_factor: float = setting(
        1.0, doc="the URDF's effort limits times this", check=Number(0, 1e6, open_lo=True)
    )
    velocity: Any = setting(
        None,
        unit="rad/s or m/s",
        doc="per-joint velocity limits (one number for all, or nv values) instead of the URDF's",
        check=_PER_JOINT,
    )
    effort: Any = setting(
        None,
        unit="N·m or N",
        doc="per-joint effort limits (one number for all, or nv values) instead of the URDF's",
        check=_PER_JOINT,
    )
    acceleration: Any = setting(
        None,
        unit="rad/s² or m/s²",
        doc="bound on the reference acceleration q̈_ref (one number or nv values; none: unbounded)",
        check=_PER_JOINT,
    )
    recovery: float = setting(
        2.0,
        unit="1/s",
        doc="how fast the pace's scale may grow back to 1 once a limit no longer binds",
        check=POSITIVE,
    )
    recovery_acceleration: float = setting(
        8.0,
        unit="1/s²",
        doc="the largest rate of change of that growth (the pace comes back jerk-limited)",
        check=POSITIVE,
    )
    recovery_jerk: float = setting(
        64.0,
        unit="1/s³",
        doc="the largest jerk of the pace's scale on its way back",
        check=POSITIVE,
    )
    lookahead: float = setting(
        0.05,
        unit="s",
        doc="keep q̇_ref + lookahead·q̈_ref within the velocity limits as well: the pace yields"
        " before a velocity limit binds, at a rate the arm can follow (0: off)",
        check=Number(0, 10.0),
    )
    position_gain: float = setting(
        10.0,
        unit="1/s",
        doc="velocity damper near a position limit: |q̇| toward it at most this times the distance"
        " left (0: position limits only watched)",
        check=Number(0, 1e6),
    )
    settle: float = setting(
        0.01,
        unit="s",
        doc="in a continuous run, the time constant with which the pace's scale follows what the"
        " limits allow",
        check=POSITIVE,
    )
    margin: float = setting(
        0.02,
        doc="keep the references and commands this fraction below each velocity, acceleration"
        " and effort limit (room for the arm's tracking error)",
        check=Number(0, 0.5),
    )
    redundancy: bool = setting(
        True,
        doc="a redundant arm keeps its joint velocity bounds by a QP in the null space, the task"
        " kept, before the pace yields",
        check=Flag(),
    )

    def joint_limits(self, robot: Any) -> JointLimits:
        """The numbers for ``robot``: the URDF's (warning once for joints without any), scaled or
        replaced as this config says."""
        nv = robot.nv
        names = list(robot.joint_names)
        lo, hi = robot.position_bounds()
        v_urdf = np.array(robot.velocity_limits, dtype=float)
        u_urdf = np.array(robot.effort_limits, dtype=float)
        missing = {
            kind: [n for n, x in zip(names, values, strict=True) if not 0 < x < NO_LIMIT]
            for kind, values in (("velocity", v_urdf), ("effort", u_urdf))
        }
        v_urdf = np.where((v_urdf > 0) & (v_urdf < NO_LIMIT), v_urdf, np.inf)
        u_urdf = np.where((u_urdf > 0) & (u_urdf < NO_LIMIT), u_urdf, np.inf)
        given = {"velocity": self.velocity is not None, "effort": self.effort is not None}
        for kind, joints in missing.items():
            if joints and not given[kind]:
                warnings.warn(
                    f"{robot.name}: no {kind} limit in the URDF for {', '.join(joints)};"
                    f" give the limits' {kind} to bound {'them' if len(joints) > 1 else 'it'}",
                    LimitsWarning,
                    stacklevel=2,
                )
        v = (
            _per_joint(self.velocity, nv, "velocity")
            if given["velocity"]
            else v_urdf * self.velocity_factor
        )
        u = (
            _per_joint(self.effort, nv, "effort")
            if given["effort"]
            else u_urdf * self.effort_factor
        )
        a = (
            _per_joint(self.acceleration, nv, "acceleration")
            if self.acceleration is not None
            else np.full(nv, np.inf)
        )
        return JointLimits(tuple(names), lo, hi, v, a, u)


def _per_joint(value: Any, nv: int, what: str) -> FloatArray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.size == 1 and arr[0] > 0:  # (a frozen arm is no limit: 0, negative or NaN refused)
        return np.full(nv, float(arr[0]))
    if arr.size != nv or not np.all(arr > 0):
        raise InvalidParameterError(
            f"{what} must be one positive number or {nv} positive values, got {value!r}"
        )
    return arr


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of an arm (nv each; ``inf``: none), and what a record breaks."""

    names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    effort: FloatArray

    def scaled(self, factor: float) -> JointLimits:
        """These limits with velocity, acceleration and effort times ``factor`` (positions kept)."""
        return JointLimits(
            self.names,
            self.lower,
            self.upper,
            self.velocity * factor,
            self.acceleration * factor,
            self.effort * factor,
        )

    def as_dict(self) -> dict[str, Any]:
        """The limits as lists (``None`` for none), for a run's metadata."""

        def listed(x: FloatArray) -> list[float | None]:
            return [float(v) if math.isfinite(v) else None for v in x]

        return {
            "names": list(self.names),
            "lower": listed(self.lower),
            "upper": listed(self.upper),
            "velocity": listed(self.velocity),
            "acceleration": listed(self.acceleration),
            "effort": listed(self.effort),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> JointLimits:
        """The inverse of :meth:`as_dict`."""

        def arr(key: str, none: float) -> FloatArray:
            return np.array([none if x is None else x for x in d[key]], dtype=float)

        return cls(
            tuple(d["names"]),
            arr("lower", -np.inf),
            arr("upper", np.inf),
            arr("velocity", np.inf),
            arr("acceleration", np.inf),
            arr("effort", np.inf),
        )

    def violations(
        self, t: FloatArray, signals: dict[str, FloatArray], rtol: float = 1e-6
    ) -> dict[str, dict[str, dict[str, float]]]:
        """What a record breaks: kind -> joint -> the limit, the worst value, by how much, and the
        first time (s) it was outside. ``signals`` maps "position", "velocity", "acceleration",
        "effort" to (n, nv) arrays (any may be missing); ``rtol``: relative slack on each limit."""
        out: dict[str, dict[str, dict[str, float]]] = {}
        bounds = {
            "position": (self.lower, self.upper),
            "velocity": (-self.velocity, self.velocity),
            "acceleration": (-self.acceleration, self.acceleration),
            "effort": (-self.effort, self.effort),
        }
        for kind in KINDS:
            x = signals.get(kind)
            if x is None or len(x) == 0:
                continue
            lo, hi = bounds[kind]
            slack = rtol * np.maximum(np.abs(np.where(np.isfinite(hi), hi, 0.0)), 1e-9)
            slack = np.maximum(slack, 1e-9) if kind == "position" else slack
            excess = np.maximum(lo - slack - x, x - hi - slack)
            found = {}
            for i in np.flatnonzero((excess > 0).any(axis=0)):
                k = int(np.argmax(excess[:, i]))
                found[self.names[i]] = {
                    "limit": float(lo[i] if x[k, i] < lo[i] else hi[i]),
                    "worst": float(x[k, i]),
                    "excess": float(excess[k, i] + slack[i]),
                    "first_t": float(t[int(np.argmax(excess[:, i] > 0))]),
                }
            if found:
                out[kind] = found
        return out


__all__ = ["KINDS", "JointLimits", "LimitsConfig", "LimitsWarning"]
