"""A robot's card: what one needs to know before following a path with it (:meth:`Robot.describe`,
``pathctl robot NAME_OR_URDF``).

The joints with their type and every limit the model gives (position, velocity, effort; damping and
Coulomb friction), the bodies' masses, the frames of the chain, a suggested guidance frame, the
joints locked at load time and a suggested start posture.

The suggested guidance frame is the tool frame at the end of the kinematic chain, not part of a
finger (:func:`branch_ends`): it is also a robot's default (:func:`default_frame`). A tree with several
branches (two arms, an arm and a head) has no single such frame: the card lists each branch's
(:attr:`RobotCard.candidates`) and loading it without a frame is refused with them. The suggested
start is the middle of each joint's position range (0 for an unbounded joint), with the arm's
manipulability there.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from pathctl.exceptions import InvalidParameterError

if TYPE_CHECKING:
    from pathctl.robot.robot import Robot

#: Frame and joint names that belong to a gripper's fingers, never a guidance frame.
FINGER = re.compile(r"finger|knuckle|thumb|jaw", re.IGNORECASE)


@dataclass(frozen=True)
class JointCard:
    """One joint: its type and limits (SI units: rad or m, rad/s or m/s, N·m or N)."""

    name: str
    type: str
    lower: float
    upper: float
    velocity: float
    effort: float
    damping: float
    friction: float
    unit: str


@dataclass(frozen=True)
class RobotCard:
    """What :meth:`Robot.describe` tells about an arm (see the module's docstring)."""

    name: str
    urdf: str | None
    nq: int
    nv: int
    mass: float
    joints: list[JointCard]
    masses: dict[str, float]
    frames: list[str]
    frame: str
    suggested_frame: str | None
    candidates: list[str]
    locked: dict[str, float]
    start: list[float]
    start_manipulability: float

    def as_dict(self) -> dict[str, Any]:
        """The card as plain data (JSON-ready; an infinite limit as None)."""
        out = asdict(self)
        for joint in out["joints"]:
            for key, value in joint.items():
                if isinstance(value, float) and not math.isfinite(value):
                    joint[key] = None
        return out

    def text(self) -> str:
        """The card as a few plain-text tables."""

        def num(x: float) -> str:
            return "—" if not math.isfinite(x) else f"{x:.4g}"

        lines = [
            f"{self.name}: {len(self.joints)} joints (nq = {self.nq}, nv = {self.nv}),"
            f" {self.mass:.3f} kg in all",
        ]
        if self.urdf:
            lines.append(f"URDF: {self.urdf}")
        lines += ["", "joint            type        lower      upper      velocity   effort"
                  "     damping  friction  (rad or m, /s, N·m or N)"]  # fmt: skip
        for j in self.joints:
            lines.append(
                f"{j.name:<16} {j.type:<11} {num(j.lower):>9}  {num(j.upper):>9}  "
                f"{num(j.velocity):>9}  {num(j.effort):>8}  {num(j.damping):>8}  {num(j.friction):>8}"
            )
        lines.append(
            "acceleration limits: a URDF gives none (the limits' acceleration setting adds them)"
        )
        lines += [
            "",
            "masses (kg), the fixed base's and each joint's body: "
            + ", ".join(f"{k} {v:.3g}" for k, v in self.masses.items()),
        ]
        if self.locked:
            lines.append(
                "locked at load: "
                + ", ".join(f"{k} = {v:.4g}" for k, v in self.locked.items())
                + " (removed from the model)"
            )
        lines += ["", "frames of the chain: " + ", ".join(self.frames)]
        if self.suggested_frame is not None:
            lines.append(f"guidance frame: {self.frame} (suggested: {self.suggested_frame})")
        else:
            lines.append(
                "guidance frame: none implied, the model branches: choose one of"
                f" {', '.join(self.candidates)}"
            )
        lines.append(
            f"suggested start (the middle of each joint's range): q = "
            f"{[round(x, 4) for x in self.start]}, manipulability {self.start_manipulability:.3g}"
        )
        return "\n".join(lines)


def _kind(joint: Any) -> str:
    """revolute, continuous, prismatic, or Pinocchio's own name for another joint model."""
    name = joint.shortname().removeprefix("JointModel")
    if joint.nq == 2 and joint.nv == 1:  # (cos, sin): an unbounded revolute joint
        return "continuous"
    if name.startswith(("RevoluteUnaligned", "RX", "RY", "RZ")):
        return "revolute"
    if name.startswith(("PrismaticUnaligned", "PX", "PY", "PZ")):
        return "prismatic"
    return name


def _finger_joints(model: pin.Model) -> set[int]:
    """The movable joints of a gripper's mechanism (a finger's, or a name with ``gripper``)."""
    return {
        j
        for j in range(1, model.njoints)
        if FINGER.search(model.names[j]) or "gripper" in model.names[j]
    }


def branch_ends(model: pin.Model) -> list[str]:
    """Per branch of the kinematic tree (one for a chain), its tool frame: the last link or
    operational frame on the branch's last joint that is not a finger's."""
    fingers = _finger_joints(model)
    children = {j: 0 for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]] += 1
    kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    frames_of: dict[int, list[str]] = {}
    for frame in model.frames:
        if frame.type in kinds and not FINGER.search(frame.name) and frame.name != "universe":
            frames_of.setdefault(int(frame.parentJoint), []).append(frame.name)
    ends = []
    for leaf in (j for j, n in children.items() if n == 0 and j > 0):
        joint = leaf
        while joint > 0 and (joint in fingers or not frames_of.get(joint)):
            joint = model.parents[joint]  # a finger's joint, or no frame: back along the chain
        if frames_of.get(joint):
            ends.append(frames_of[joint][-1])
    return list(dict.fromkeys(ends))


class BranchingModelError(InvalidParameterError):
    """A robot loaded without a guidance frame whose model branches: no frame is implied."""


def default_frame(model: pin.Model, name: str) -> str:
    """The guidance frame a robot gets when none is given: its one branch's tool frame
    (:func:`branch_ends`), or the model's last frame when it has no link frame; a model that
    branches (two arms, an arm and a head) is refused with the candidates."""
    ends = branch_ends(model)
    if len(ends) > 1:
        raise BranchingModelError(
            f"{name} branches into {len(ends)} chains, so its guidance frame is not implied:"
            f" name it (frame), one of {', '.join(ends)}"
        )
    return ends[0] if ends else model.frames[len(model.frames) - 1].name


def describe(robot: Robot) -> RobotCard:
    """The card of ``robot`` (see the module's docstring)."""
    model = robot.model
    joints = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        kind = _kind(jm)
        v = jm.idx_v
        lower, upper = (
            (-math.inf, math.inf)
            if kind == "continuous"
            else (
                float(model.lowerPositionLimit[jm.idx_q]),
                float(model.upperPositionLimit[jm.idx_q]),
            )
        )
        joints.append(
            JointCard(
                name=model.names[j],
                type=kind,
                lower=lower,
                upper=upper,
                velocity=float(model.velocityLimit[v]),
                effort=float(model.effortLimit[v]),
                damping=float(model.damping[v]),
                friction=float(model.friction[v]),
                unit="m" if kind == "prismatic" else "rad",
            )
        )
    # per joint, the mass it moves (its body, fixed links merged); the fixed base's under "base"
    masses = {"base": float(model.inertias[0].mass)} if model.inertias[0].mass > 0 else {}
    masses.update({model.names[j]: float(model.inertias[j].mass) for j in range(1, model.njoints)})
    ends = branch_ends(model)
    kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    chain = [f.name for f in model.frames if f.type in kinds and f.name != "universe"]
    q = middle_start(robot)
    names, values = robot.locked_joints
    return RobotCard(
        name=robot.name,
        urdf=None if robot.urdf is None else str(robot.urdf),
        nq=robot.nq,
        nv=robot.nv,
        mass=float(sum(masses.values())),
        joints=joints,
        masses=masses,
        frames=chain,
        frame=robot.frame,
        suggested_frame=ends[0] if len(ends) == 1 else None,
        candidates=ends,
        locked=dict(zip(names, values, strict=True)),
        start=q.tolist(),
        start_manipulability=float(robot.manipulability(q)),
    )


def middle_start(robot: Robot) -> np.ndarray:
    """q at the middle of each joint's position range (0 for an unbounded joint): the card's
    suggested start."""
    lo, hi = robot.position_bounds()
    bounded = np.isfinite(lo) & np.isfinite(hi)
    middle = np.zeros(robot.nv)
    middle[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    return robot.normalize(robot.integrate(robot.neutral(), middle))


def default_start(robot: Robot) -> np.ndarray:
    """Where a run starts when no q is given: the neutral configuration when it lies inside the
    joint limits, else :func:`middle_start`. Panda's neutral q4 = 0 lies outside [-3.07, -0.07]
    rad: a scenario without ``[initial] q`` was refused before it ran."""
    lo, hi = robot.position_bounds()
    if np.all((lo <= 0.0) & (hi >= 0.0)):  # the neutral configuration is x = 0
        return robot.neutral()
    return middle_start(robot)
