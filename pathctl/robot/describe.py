"""A robot's card: what one needs to know before following a path with it (:meth:`Robot.describe`,
``pathctl robot NAME_OR_URDF``).

The joints with their type and every limit the model gives (position, velocity, effort; damping and
Coulomb friction), the bodies' masses, the frames of the chain, a suggested guidance frame, the
joints locked at load time and a suggested start posture.

The suggested guidance frame is the tool frame at the end of the kinematic chain, not part of a
finger (:func:`branch_ends`): it is also a robot's default (:func:`default_frame`). A tree with several
branches (two arms, an arm and a head) has no single such frame: the card lists each branch's
(:attr:`RobotCard.candidates`) and loading it without a frame is refused with them. A gripper
alone (every joint a finger's, as finger_edu) is its own chain: its tip is the frame.

The suggested start (:func:`suggested_start`) is one a run can begin from (:func:`check_start`):

- inside the joint limits, away from a singularity of the guidance point (the position
  Jacobian's σ_min / σ_max at least :data:`CONDITION_MIN`);
- holding itself against gravity within :data:`EFFORT_SHARE` of each joint's effort limit;
- clear of self-contact, every pair of links at least its security distance apart (the
  collision damper's, :mod:`pathctl.robot.collision`), when the arm has collision geometry.

The candidates, in order: the neutral configuration (when inside the limits), the middle of
each joint's range (0 for an unbounded joint), then up to :data:`START_SAMPLES` draws around
the middle, each farther out (seeded: the same card every time). The first of the two that
passes is suggested, else the best conditioned of the first :data:`START_CHOICES` draws that
pass; when none does, the middle is, with what it fails. A run without ``[initial] q``
starts there (:func:`default_start`).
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
    start_check: StartCheck | None = None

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
            f"suggested start: q = {[round(x, 4) for x in self.start]},"
            f" manipulability {self.start_manipulability:.3g}"
        )
        if self.start_check is not None:
            lines.append(self.start_check.text())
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
    alone = len(fingers) == model.njoints - 1  # a gripper alone (finger_edu): its own chain
    if alone:
        fingers = set()
    children = {j: 0 for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]] += 1
    kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    frames_of: dict[int, list[str]] = {}
    for frame in model.frames:
        finger = FINGER.search(frame.name) and not alone
        if frame.type in kinds and not finger and frame.name != "universe":
            frames_of.setdefault(int(frame.parentJoint), []).append(frame.name)
    ends = []
    for leaf in (j for j, n in children.items() if n == 0 and j > 0):
        joint = leaf
        while joint > 0 and (joint in fingers or not frames_of.get(joint)):
            joint = model.parents[joint]  # a finger's joint, or no frame: back along the chain
        if frames_of.get(joint):
            ends.append(frames_of[joint][-1])
    return list(dict.fromkeys(ends))


#: A start is singular when its position Jacobian's σ_min / σ_max is under this.
CONDITION_MIN = 0.05

#: A start must hold itself against gravity within this share of every effort limit.
EFFORT_SHARE = 0.8

#: Draws around the middle of the ranges when neither the neutral nor the middle start passes.
START_SAMPLES = 256

#: Passing draws compared for the best conditioned one.
START_CHOICES = 8


@dataclass(frozen=True)
class StartCheck:
    """What :func:`check_start` found at q: the position Jacobian's σ_min / σ_max, the largest
    |g_i(q)| / effort_i, the closest pair's distance beyond its security distance (m; None
    without collision geometry) and that pair, where from (``source``), and what fails."""

    q: list[float]
    condition: float
    effort_share: float
    clearance: float | None
    pair: str
    source: str
    problems: list[str]

    @property
    def ok(self) -> bool:
        """Whether a run can start here."""
        return not self.problems

    def text(self) -> str:
        """One line for the card."""
        clear = (
            "no collision geometry"
            if self.clearance is None
            else f"{self.pair} {self.clearance * 1000:+.1f} mm beyond its security distance"
        )
        facts = (
            f"σ_min/σ_max {self.condition:.3g}, gravity {self.effort_share:.0%} of the effort"
            f" limit at most, {clear}"
        )
        if self.ok:
            return f"  checked ({self.source}): {facts}"
        return f"  no start found that runs; the middle fails: {'; '.join(self.problems)} ({facts})"


def check_start(
    robot: Robot, q: np.ndarray, collisions: Any = None, source: str = ""
) -> StartCheck:
    """Whether a run can start at q (see the module's docstring); ``collisions``: the arm's
    :class:`~pathctl.robot.collision.Collisions` (None: contact not checked)."""
    problems = []
    if robot.limit_violations(q):
        problems.append("outside the joint limits")
    sigma = np.linalg.svd(robot.jacobian(q)[:3], compute_uv=False)
    condition = float(sigma[-1] / sigma[0]) if sigma[0] > 0 else 0.0
    if condition < CONDITION_MIN:
        problems.append(f"singular (σ_min/σ_max {condition:.2g} < {CONDITION_MIN:g})")
    effort = robot.effort_limits
    share = np.abs(robot.gravity(q)) / np.where(effort > 0, effort, np.inf)
    worst = int(np.argmax(share))
    if share[worst] > EFFORT_SHARE:
        name = robot.joint_names[worst]
        problems.append(
            f"{name} needs {share[worst]:.0%} of its effort limit to hold against gravity"
            f" (at most {EFFORT_SHARE:.0%})"
        )
    clearance, pair = None, ""
    if collisions is not None and collisions.pairs:
        beyond = collisions.distances(q) - collisions.margins
        k = int(np.argmin(beyond))
        clearance, pair = float(beyond[k]), collisions.names[k]
        if clearance < -1e-6:  # GJK's tolerance: a pair held at its distance passes
            problems.append(f"{pair} {-clearance * 1000:.1f} mm inside its security distance")
    return StartCheck(
        robot.normalize(q).tolist(),
        condition,
        float(share[worst]),
        clearance,
        pair,
        source,
        problems,
    )


def suggested_start(robot: Robot, collisions: Any = None) -> StartCheck:
    """The card's start: the neutral or the middle configuration when one passes
    :func:`check_start`, else the best conditioned of the first passing draws (see the module's
    docstring), or the middle with its problems."""
    lo, hi = robot.position_bounds()
    candidates = []
    if np.all((lo <= 0.0) & (hi >= 0.0)):
        candidates.append(("the neutral configuration", robot.neutral()))
    middle = middle_start(robot)
    candidates.append(("the middle of each range", middle))
    first = [check_start(robot, q, collisions, source) for source, q in candidates]
    for found in first:
        if found.ok:
            return found
    bounded = np.isfinite(lo) & np.isfinite(hi)
    half = np.where(bounded, 0.5 * (hi - lo), math.pi)
    centre = robot.difference(robot.neutral(), middle)
    rng = np.random.default_rng(0)
    passed: list[StartCheck] = []
    for i in range(START_SAMPLES):
        spread = (i + 1) / START_SAMPLES  # farther out, draw by draw
        x = centre + spread * half * rng.uniform(-1.0, 1.0, robot.nv)
        x = np.where(bounded, np.clip(x, lo + 0.05 * half, hi - 0.05 * half), x)
        q = robot.normalize(robot.integrate(robot.neutral(), x))
        found = check_start(
            robot, q, collisions, f"draw {i + 1} of {START_SAMPLES} near the middle"
        )
        if found.ok:
            passed.append(found)
            if len(passed) == START_CHOICES:
                break
    return max(passed, key=lambda c: c.condition) if passed else first[-1]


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


def describe(robot: Robot, collisions: Any = None) -> RobotCard:
    """The card of ``robot`` (see the module's docstring); ``collisions``: its
    :class:`~pathctl.robot.collision.Collisions` for the start's check (default: the arm's own
    geometry, when it has any)."""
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
    if collisions is None:
        collisions = own_collisions(robot)
    start = suggested_start(robot, collisions)
    q = np.array(start.q)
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
        start_check=start,
    )


def own_collisions(robot: Robot) -> Any:
    """The arm's own collision geometry, no obstacles (None when it has none)."""
    import warnings

    from pathctl.robot.collision import Collisions

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # visuals standing in: the card's check only
        try:
            return Collisions(robot)
        except InvalidParameterError:
            return None


def middle_start(robot: Robot) -> np.ndarray:
    """q at the middle of each joint's position range (0 for an unbounded joint): the card's
    suggested start."""
    lo, hi = robot.position_bounds()
    bounded = np.isfinite(lo) & np.isfinite(hi)
    middle = np.zeros(robot.nv)
    middle[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    return robot.normalize(robot.integrate(robot.neutral(), middle))


def default_start(robot: Robot, collisions: Any = None) -> np.ndarray:
    """Where a run starts when no q is given: :func:`suggested_start`'s q, with contact
    checked against ``collisions`` (its obstacles too) when given. Panda's neutral q4 = 0 lies
    outside [-3.07, -0.07] rad (a scenario without ``[initial] q`` was refused before it ran);
    xarm7's neutral has link2 and link4 17.8 mm apart, inside their 20-mm security distance."""
    return np.array(suggested_start(robot, collisions).q)
