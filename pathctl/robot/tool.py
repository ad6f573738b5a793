"""A tool on the arm: its centre point (TCP) as a fixed offset and rotation from a frame of the
arm, made the guidance frame.

A welding torch 0.22 m past the flange, a pen, a dispensing needle: :class:`ToolConfig` (a
scenario's ``[tool]`` section) gives where its point is in the frame it is mounted on (``frame``,
by default the arm's guidance frame) and how it is turned there (``rpy``, the URDF ``<origin>``
convention: R = Rz(yaw) Ry(pitch) Rx(roll)). :func:`mounted` adds that point to the model as a
frame of its own (Pinocchio's ``OP_FRAME``, on the mounting frame's joint) and guides the arm by
it, so that the controller, the reach and start checks, the recorded guidance point and the
viewer all see the tool's point, not the flange: the TCP is k(q) = T_frame(q) · (R, offset).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pathctl.config import Config, Text, Vector, setting
from pathctl.exceptions import InvalidParameterError, UnknownNameError

if TYPE_CHECKING:
    from pathctl.robot.robot import Robot

#: How far from its mounting frame a tool's point may be, m.
MAX_OFFSET = 2.0


@dataclass(frozen=True)
class ToolConfig(Config):
    """The tool's centre point on the arm (see the module's docstring); the defaults are no
    tool: the guidance frame stays the arm's."""

    what = "the tool"
    offset: list[float] = setting(
        (0.0, 0.0, 0.0),
        unit="m",
        doc="the tool's point in the frame it is mounted on",
        check=Vector(3),
    )
    rpy: list[float] = setting(
        (0.0, 0.0, 0.0),
        unit="rad",
        doc="its rotation there: roll, pitch, yaw about that frame's x, y, z (as a URDF <origin>)",
        check=Vector(3),
    )
    frame: str | None = setting(
        None, doc="the arm's frame it is mounted on (default: the guidance frame)", check=Text()
    )
    name: str = setting("tool", doc="the name of the tool's frame", check=Text())

    def validate(self) -> None:
        """An offset within :data:`MAX_OFFSET` of its frame."""
        reach = float(np.linalg.norm(self.offset))
        if reach > MAX_OFFSET:
            raise InvalidParameterError(
                f"offset = {list(self.offset)} puts the tool {reach:.3g} m from its frame,"
                f" past the {MAX_OFFSET:g} m a tool may reach out (m, not mm?)"
            )

    @property
    def is_none(self) -> bool:
        """Whether these are the defaults: no tool."""
        return self == ToolConfig()

    def placement(self) -> pin.SE3:
        """The tool's pose in its mounting frame."""
        return pin.SE3(pin.rpy.rpyToMatrix(*map(float, self.rpy)), np.array(self.offset, float))


def mounted(robot: Robot, tool: ToolConfig | None) -> Robot:
    """``robot`` guided by ``tool``'s point (a new :class:`~pathctl.robot.Robot` sharing its
    URDF, locks and geometry; its model has one frame more), or ``robot`` itself for no tool."""
    if tool is None or tool.is_none:
        return robot
    model = robot.model.copy()
    base = tool.frame if tool.frame is not None else robot.frame
    if not model.existFrame(base):
        raise UnknownNameError("tool frame", base, [f.name for f in model.frames])
    if model.existFrame(tool.name):
        raise InvalidParameterError(
            f"tool name = {tool.name!r} is a frame of {robot.name} already: give the tool"
            " another name"
        )
    parent = robot.frame_id if base == robot.frame else model.getFrameId(base)
    frame = model.frames[parent]
    placement = frame.placement * tool.placement()  # in the parent joint's frame
    model.addFrame(
        pin.Frame(tool.name, frame.parentJoint, parent, placement, pin.FrameType.OP_FRAME)
    )
    out = copy.copy(robot)
    out.model, out.data = model, model.createData()
    out.frame, out.frame_id = tool.name, model.getFrameId(tool.name)
    return out
