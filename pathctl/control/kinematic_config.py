"""The settings of the kinematic law (41): :class:`KinematicConfig`
(:class:`~pathctl.control.kinematic.KinematicController` uses them)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pathctl.config import (
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Config,
    Gain,
    Matrix,
    Vector,
    either,
    setting,
)
from pathctl.control.path_state import FORMULATIONS

#: Where a pose task's tool rotation is held: relative to the path frame (R_d = S(s) R_rel), or
#: fixed in the world (R_d = R_rel: a tool kept pointing down whatever the path's turns).
TOOL_FRAMES = ("path", "world")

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
        f' "{HOLD_INITIAL}" (the start\'s); none: the position task',
        check=either(Vector(3), Matrix(3, 3), Choice((HOLD_INITIAL,))),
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
