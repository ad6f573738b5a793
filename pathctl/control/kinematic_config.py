"""The settings of the kinematic law (41): :class:`KinematicConfig`
(:class:`~pathctl.control.kinematic.KinematicController` uses them)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pathctl.checks import SettingError
from pathctl.config import (
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Config,
    Gain,
    Matrix,
    Number,
    Vector,
    either,
    setting,
)
from pathctl.control.path_state import FORMULATIONS

#: Where a pose task's tool rotation is held: relative to the path frame (R_d = S(s) R_rel), or
#: fixed in the world (R_d = R_rel: a tool kept pointing down whatever the path's turns).
TOOL_FRAMES = ("path", "world")

#: The tool rotation aligned with the path: x along T, z along −M1 (into the work when M1 is the
#: work plane's normal), leaned by ``tool_lead`` and tilted by ``tool_tilt``.
TANGENT = "tangent"


def tangent_rotation(lead: float, tilt: float) -> np.ndarray:
    """R_rel of ``tool_rotation = "tangent"`` in the path frame's axes: R_lead(M2) R_tilt(T) B,
    with B = [e1 e3 −e2] (tool x = T, y = M2, z = −M1)."""
    import math

    base = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    cl, sl, ct, st = math.cos(lead), math.sin(lead), math.cos(tilt), math.sin(tilt)
    about_m2 = np.array([[cl, -sl, 0.0], [sl, cl, 0.0], [0.0, 0.0, 1.0]])
    about_t = np.array([[1.0, 0.0, 0.0], [0.0, ct, -st], [0.0, st, ct]])
    return about_m2 @ about_t @ base


#: The tool rotation that keeps the tool's orientation at the start relative to the path frame.
HOLD_INITIAL = "initial"


@dataclass(frozen=True)
class KinematicConfig(Config):
    """The settings of the kinematic law (41) (:class:`KinematicController`)."""

    what = "the kinematic controller"
    formulation: str = setting(
        "off-path",
        doc="how the guidance point relates to the path: "
        + ", ".join(f'"{f}"' for f in FORMULATIONS),
        check=Choice(FORMULATIONS),
    )
    Kk: Any = setting(
        0.5, unit="1/s", doc="kinematic gain of eq. (41): scalar, diagonal or 3 x 3", check=Gain()
    )
    q_rest: list[float] | None = setting(
        None,
        unit="rad | m",
        doc="rest posture kept in the null space of a redundant arm (default: the start q)",
        check=Vector(),
    )
    k_null: float = setting(
        1.0, unit="1/s", doc="null-space gain of the rest posture", check=NONNEGATIVE
    )
    k_limits: float = setting(
        0.0,
        unit="rad²/s | m²/s",
        doc="null-space gain of the joint-limit barrier (0: off)",
        check=NONNEGATIVE,
    )
    mu0: float = setting(
        1e-3, unit="SI", doc="manipulability below which J⁺ is damped", check=POSITIVE
    )
    lambda_max: float = setting(
        0.05, unit="SI", doc="the largest damping λ of J⁺", check=NONNEGATIVE
    )
    tool_rotation: Any = setting(
        None,
        unit="rad",
        doc="pose task: the tool's rotation relative to the path frame, or to the world with"
        ' tool_frame = "world" (a rotation vector or a 3 x 3 matrix), or'
        f' "{HOLD_INITIAL}" (the start\'s), or "{TANGENT}" (x along the path\'s tangent, z along'
        " −M1, leaned by tool_lead and tilted by tool_tilt); none: the position task",
        check=either(Vector(3), Matrix(3, 3), Choice((HOLD_INITIAL, TANGENT))),
    )
    tool_axis: Any = setting(
        None,
        doc="axis-only task: the tool's z axis held along this world direction, the rotation about"
        " it free (a 5-D task: a 6-joint arm keeps one redundant degree); instead of tool_rotation",
        check=Vector(3),
    )
    tool_lead: float = setting(
        0.0,
        unit="rad",
        doc='tool_rotation = "tangent": the lead (> 0) or lag angle, about M2 (welding, gluing)',
        check=Number(-3.2, 3.2),
    )
    tool_tilt: float = setting(
        0.0,
        unit="rad",
        doc='tool_rotation = "tangent": the work (side) angle, about the tangent T',
        check=Number(-3.2, 3.2),
    )
    tool_frame: str = setting(
        "path",
        doc='pose task: hold the tool rotation relative to the path frame ("path": R_d = S(s)'
        ' R_rel) or in the world ("world": R_d = R_rel, e.g. tool down)',
        check=Choice(TOOL_FRAMES),
    )
    Ko: float = setting(1.0, unit="1/s", doc="pose task: orientation gain", check=POSITIVE)
    ks: float = setting(
        1.0,
        unit="1/s",
        doc="non-orthogonal formulation: gain of d1 in the law for ṡ",
        check=NONNEGATIVE,
    )

    def validate(self) -> None:
        """A 6-D pose task or a 5-D axis task, not both; a tool axis is a direction."""
        if self.tool_axis is not None and self.tool_rotation is not None:
            raise SettingError(
                "{where}give tool_rotation (a 6-D pose task) or tool_axis (5-D), not both"
            )
        if self.tool_axis is not None and sum(x * x for x in self.tool_axis) < 1e-24:
            raise SettingError("{where}tool_axis must be a non-zero direction")
