"""Where a robot comes from: the URDFs pathctl ships, example-robot-data's arms, a user's URDF with
its ``package://`` meshes, and the joints locked at load time; :class:`RobotConfig` is what a
scenario's ``[robot]`` section gives :func:`load_robot`."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.arrays import FloatArray
from pathctl.config import Config, Text, Texts, Vector, setting
from pathctl.exceptions import InvalidParameterError, RobotModelError, UnknownNameError
from pathctl.files import read_xml

if TYPE_CHECKING:
    from pathctl.robot.robot import Robot


#: Joints locked by default when an example-robot-data arm is loaded by name, beyond its
#: :func:`gripper_joints` (none today: panda's fingers are found by the rule).
DEFAULT_LOCKED: dict[str, tuple[str, ...]] = {}

#: Guidance frames used by default where the model's last frame is not the tool.
DEFAULT_FRAME = {"kinova": "j2s6s200_end_effector"}

#: Arms bolted to a table whose example-robot-data loader mounts them on a free-flyer joint all
#: the same (its flags copied from a humanoid's: ``ref_posture = "half_sitting"``); pathctl loads
#: them fixed to the world, as their URDFs describe them.
FIXED_BASE = frozenset({"so100", "so101"})


def robots_dir() -> Path:
    """The folder of URDFs shipped with pathctl: ``pathctl/robots`` in an installed package (the
    top-level ``robots/`` of the source tree is installed there), else that source folder."""
    package = Path(__file__).resolve().parent.parent
    installed = package / "robots"
    return installed if installed.is_dir() else package.parent / "robots"


def shipped_robots() -> list[str]:
    """Names of the robots shipped in ``robots/`` (each ``robots/NAME/NAME.urdf``)."""
    return sorted(p.parent.name for p in robots_dir().glob("*/*.urdf") if p.stem == p.parent.name)


def shipped_urdf(name: str) -> Path:
    """Path of the shipped URDF ``robots/NAME/NAME.urdf``."""
    path = robots_dir() / name / f"{name}.urdf"
    if not path.is_file():
        raise UnknownNameError("shipped robot", name, shipped_robots())
    return path


def default_package_dirs(urdf: Path) -> list[Path]:
    """Where ``package://NAME/...`` meshes are looked for by default: the URDF's folder and its two
    parents (the usual ``NAME/urdf/robot.urdf`` layout), example-robot-data's ``share`` folder
    (its URDFs name ``package://example-robot-data/...``), and each entry of ``ROS_PACKAGE_PATH``
    with its parent (an entry may be a package or a folder of packages)."""
    urdf = Path(urdf).resolve()
    dirs = [urdf.parent, *list(urdf.parents)[1:3]]
    try:
        import example_robot_data

        # .../cmeel.prefix/lib/pythonX.Y/site-packages/example_robot_data/__init__.py
        share = Path(example_robot_data.__file__).resolve().parents[4] / "share"
        if share.is_dir():
            dirs.append(share)
    except ImportError:  # pragma: no cover - a dependency, present in every install
        pass
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            dirs += [Path(entry), Path(entry).parent]
    unique: list[Path] = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique


def example_robot_names(fixed_base: bool = False) -> list[str]:
    """Names that example-robot-data's loaders know; with ``fixed_base`` only those its loaders
    do not mount on a free-flyer joint (the candidates for pathctl, which refuses floating bases)."""
    from example_robot_data.robots_loader import ROBOTS

    if fixed_base:
        return sorted(
            n
            for n, loader in ROBOTS.items()
            if n in FIXED_BASE or not getattr(loader, "free_flyer", False)
        )
    return sorted(ROBOTS)


def example_robot_wrapper(name: str) -> Any:
    """example-robot-data's RobotWrapper of ``name``, fixed to the world where
    :data:`FIXED_BASE` says its loader's free flyer is wrong."""
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS[name]
    if name in FIXED_BASE:
        loader = type(f"Fixed{loader.__name__}", (loader,), {"free_flyer": False})
    return loader().robot


@dataclass(frozen=True)
class RobotConfig(Config):
    """Which arm, its guidance frame and the joints locked at load time (:func:`load_robot`)."""

    what = "the robot"
    name: str = setting(
        "rtr", doc="a shipped robot, an example-robot-data name, or a URDF path", check=Text()
    )
    frame: str | None = setting(
        None,
        doc="the guidance frame (default: the tool frame at the end of the chain; a model that"
        " branches needs one)",
        check=Text(),
    )
    lock: list[str] | None = setting(
        None,
        doc="joints locked at q_lock (removed from the model); default: the gripper's joints"
        " (names with finger or gripper), [] locks none",
        check=Texts(),
    )
    q_lock: list[float] | None = setting(
        None,
        unit="rad | m",
        doc="the locked joints' positions (the full model's q)",
        check=Vector(),
    )
    package_dirs: list[str] | None = setting(
        None, doc="folders searched for package:// meshes (before the defaults)", check=Texts()
    )

    def validate(self) -> None:
        """Checks that span settings: ``q_lock`` needs joints to lock."""
        if self.package_dirs is not None and is_example_robot_data(self.name):
            raise InvalidParameterError(
                "package_dirs applies to a URDF path; example-robot-data robots by name find"
                " their meshes themselves"
            )


def is_example_robot_data(name: str | Path) -> bool:
    """True when ``name`` is loaded from example-robot-data by :func:`load_robot` (not a file)."""
    text = str(name)
    return (
        text not in shipped_robots()
        and not (text.endswith(".urdf") or Path(text).is_file())
        and text in example_robot_names()
    )


def load_robot(config: RobotConfig | str | Path | None = None, **settings) -> Robot:
    """The robot ``config`` (or its settings by keyword) names: a URDF path, a shipped name
    (``rtr``), or an example-robot-data name; a bare name or path is ``RobotConfig(name=...)``."""
    from pathctl.robot.robot import Robot

    if isinstance(config, (str, Path)):
        config = RobotConfig.from_mapping({**settings, "name": str(config)})
    elif config is not None and not isinstance(config, RobotConfig):
        raise InvalidParameterError(
            f"load_robot takes a RobotConfig, a robot's name or a URDF path; got {config!r}"
        )
    c = config if config is not None else RobotConfig.from_mapping(settings)
    kwargs: dict = {}
    if c.lock is not None:
        kwargs["lock"] = list(c.lock)
    if c.q_lock is not None:
        kwargs["q_lock"] = c.q_lock
    text = str(c.name)
    if text in shipped_robots():
        return Robot.from_urdf(shipped_urdf(text), c.frame, package_dirs=c.package_dirs, **kwargs)
    if text.endswith(".urdf") or Path(text).is_file():
        return Robot.from_urdf(text, c.frame, package_dirs=c.package_dirs, **kwargs)
    if text in example_robot_names():
        return Robot.from_example_robot_data(text, c.frame, **kwargs)
    raise UnknownNameError(
        "robot (a URDF path, a shipped robot or a fixed-base example-robot-data name)",
        text,
        shipped_robots() + example_robot_names(fixed_base=True),
    )


def vector_of(value: ArrayLike, size: int, name: str) -> FloatArray:
    """``value`` as ``size`` floats, or a one-line refusal naming ``name``."""
    v = np.asarray(value, dtype=float)
    if v.shape != (size,):
        raise InvalidParameterError(f"{name} must have shape ({size},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidParameterError(f"{name} must be finite, got {v}")
    return v


def mimic_joints(path: Path) -> list[str]:
    """Names of the joints of a URDF that carry a <mimic> tag."""
    try:
        root = read_xml(path)
    except ET.ParseError as exc:
        raise RobotModelError(f"{path} is not well-formed XML: {exc}") from exc
    if root.tag != "robot":
        raise RobotModelError(
            f"{path} is not a URDF: its root element is <{root.tag}>, not <robot>"
        )
    return [j.get("name", "?") for j in root.iter("joint") if j.find("mimic") is not None]


#: Words that name a gripper's joint (in the joint's name or its child link's, any case).
GRIPPER_WORDS = ("finger", "gripper")


def gripper_joints(model: pin.Model) -> list[str]:
    """The joints of ``model`` that move a gripper's fingers, locked by default at load (a
    gripper's joint moves no tool point a path follower should steer, and its light, often
    massless or mimicked links make the arm's dynamics singular or stiff): the one-degree-of-freedom
    joints whose name or child link's name holds a word of :data:`GRIPPER_WORDS`. z1's
    ``jointGripper``, talos_arm's ``gripper_left_joint``, bravo7's ``bravo_finger1_joint``.
    None when fewer than 3 joints would be left: then the "fingers" are the robot (finger_edu)."""
    out = []
    for j in range(1, model.njoints):
        name = model.names[j]
        child = next((f.name for f in model.frames if f.parentJoint == j), "")
        words = f"{name} {child}".lower()
        if model.joints[j].nq == 1 and any(w in words for w in GRIPPER_WORDS):
            out.append(name)
    return out if model.nv - len(out) >= 3 else []


def lock_values(
    model: pin.Model, lock: Sequence[str], q_lock: ArrayLike | None
) -> list[tuple[str, float]]:
    """(name, position) of each locked joint, from the full model's q_lock (default neutral)."""
    if not lock:
        return []
    names = list(model.names)[1:]
    unknown = [j for j in lock if j not in names]
    if unknown:
        raise UnknownNameError("joint", unknown[0], names)
    q_ref = pin.neutral(model) if q_lock is None else vector_of(q_lock, model.nq, "q_lock")
    out = []
    for name in lock:
        joint = model.joints[model.getJointId(name)]
        if joint.nq != 1:
            raise RobotModelError(f"locking the continuous joint {name} is not supported")
        out.append((name, float(q_ref[joint.idx_q])))
    return out


def locked_model(
    model: pin.Model,
    visual: pin.GeometryModel | None,
    lock: Sequence[str],
    q_lock: ArrayLike | None,
) -> tuple[pin.Model, pin.GeometryModel | None]:
    """The model with the joints ``lock`` fixed at ``q_lock`` (full nq; default neutral)."""
    if not lock:
        return model, visual
    names = list(model.names)[1:]
    unknown = [j for j in lock if j not in names]
    if unknown:
        raise UnknownNameError("joint", unknown[0], names)
    q_ref = pin.neutral(model) if q_lock is None else vector_of(q_lock, model.nq, "q_lock")
    ids = [model.getJointId(j) for j in lock]
    model = distinct_locked_names(model, lock)
    if visual is None:
        return pin.buildReducedModel(model, ids, q_ref), None
    reduced, geoms = pin.buildReducedModel(model, [visual], ids, q_ref)
    return reduced, geoms[0]


def distinct_locked_names(model: pin.Model, lock: Sequence[str]) -> pin.Model:
    """``model``, or a copy in which each link that shares a locked joint's name is renamed
    ``NAME_link``: Pinocchio's reduction looks the joint's frame up by name and refuses a name
    two frames share (so100's gripper joint and its gripper link)."""
    clashes = [
        i
        for i, frame in enumerate(model.frames)
        if frame.name in lock and frame.type != pin.FrameType.JOINT
    ]
    if not clashes:
        return model
    model = model.copy()
    for i in clashes:
        frame = model.frames[i]
        frame.name = f"{frame.name}_link"
        model.frames[i] = frame
    return model
