"""The arm as MuJoCo reads it: the URDF rewritten for MuJoCo, and pathctl's collision geometry
added to its spec (what :class:`~pathctl.sim.mujoco_plant.MujocoPlant` simulates).

The rules:

- the URDF's geometry is dropped (MuJoCo can neither open ``package://`` meshes nor read every mesh
  format). Given ``collisions`` (a :class:`~pathctl.robot.collision.Collisions`), the geometry
  pathctl checks is added instead, with contact on: each link's convex piece on its body, each
  obstacle on the world body; links touch the obstacles, and the links touch each other in the
  pairs of interest alone (explicit contact pairs). Geoms add no mass (density 0). Without it
  there are no geoms and no contacts. Playback draws the robot from Pinocchio's visual model;
- joints are matched by name, never by order; joints the robot locked (panda's fingers) become fixed
  joints, their child moved to the locked position; continuous joints are MuJoCo hinges whose angle
  maps to Pinocchio's (cos, sin);
- links fixed to their parent (panda's ``hand_tcp``, a locked finger) are merged into it, inertias
  added and children re-attached, as in Pinocchio's model: MuJoCo would raise each to the plant's
  ``min_mass`` and ``min_inertia`` before fusing it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from pathctl.exceptions import RobotModelError
from pathctl.files import read_xml
from pathctl.robot import Robot

if TYPE_CHECKING:
    import mujoco


def _child(element: ET.Element, tag: str) -> ET.Element:
    """``element``'s ``<tag>``, which a URDF that Pinocchio read must have."""
    found = element.find(tag)
    if found is None:
        raise RobotModelError(f"the URDF's {element.tag} {element.get('name')!r} has no <{tag}>")
    return found


def _attribute(element: ET.Element, key: str) -> str:
    value = element.get(key)
    if value is None:
        raise RobotModelError(f"the URDF's <{element.tag}> has no {key!r} attribute")
    return value


def _origin(element: ET.Element) -> pin.SE3:
    """The placement an element's ``<origin>`` gives (a joint's, an inertial's); identity without."""
    origin = element.find("origin")
    xyz = (
        [0.0, 0.0, 0.0]
        if origin is None
        else [float(x) for x in origin.get("xyz", "0 0 0").split()]
    )
    rpy = (
        [0.0, 0.0, 0.0]
        if origin is None
        else [float(x) for x in origin.get("rpy", "0 0 0").split()]
    )
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def _lock(joint: ET.Element, value: float) -> None:
    """Make ``joint`` fixed at ``value`` (rad or m): its origin composed with the joint's motion."""
    kind = joint.get("type")
    axis_el = joint.find("axis")
    axis = np.array(
        [1.0, 0.0, 0.0]
        if axis_el is None
        else [float(x) for x in _attribute(axis_el, "xyz").split()]
    )
    axis = axis / np.linalg.norm(axis)
    motion = pin.SE3.Identity()
    if kind == "prismatic":
        motion = pin.SE3(np.eye(3), axis * value)
    elif kind in ("revolute", "continuous"):
        motion = pin.SE3(pin.exp3(axis * value), np.zeros(3))
    _set_origin(joint, _origin(joint) * motion)
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
        for el in joint.findall(tag):
            joint.remove(el)


def _set_origin(joint: ET.Element, placement: pin.SE3) -> None:
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", " ".join(f"{x:.17g}" for x in placement.translation))
    origin.set("rpy", " ".join(f"{x:.17g}" for x in pin.rpy.matrixToRpy(placement.rotation)))


_TENSOR = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2), ("izz", 2, 2))


def _inertia(link: ET.Element) -> pin.Inertia:
    """A link's ``<inertial>`` (kg, m, kg·m² about the centre of mass, in the frame its origin
    names) as a Pinocchio inertia in the link's frame; zero when it has none."""
    inertial = link.find("inertial")
    if inertial is None:
        return pin.Inertia.Zero()
    mass = inertial.find("mass")
    tensor = inertial.find("inertia")
    values = np.zeros((3, 3))
    if tensor is not None:
        for key, i, j in _TENSOR:
            values[i, j] = values[j, i] = float(tensor.get(key, "0"))
    at = _origin(inertial)
    return pin.Inertia(
        0.0 if mass is None else float(mass.get("value", "0")),
        at.translation,
        at.rotation @ values @ at.rotation.T,
    )


def _set_inertia(link: ET.Element, inertia: pin.Inertia) -> None:
    for el in link.findall("inertial"):
        link.remove(el)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=" ".join(f"{x:.17g}" for x in inertia.lever), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=f"{inertia.mass:.17g}")
    tensor = inertia.inertia
    ET.SubElement(inertial, "inertia", {key: f"{tensor[i, j]:.17g}" for key, i, j in _TENSOR})


def _fuse_fixed(root: ET.Element) -> None:
    """Merge every link fixed to its parent into the parent, as Pinocchio's model does: the inertias
    added (``pin.Inertia`` algebra), the child's children re-attached to the parent with the origins
    composed (exact: a fixed joint is a constant placement). MuJoCo's compiler fuses such bodies too,
    but raises each one to ``boundmass``/``boundinertia`` first: panda's massless ``link8`` and
    ``hand_tcp`` would add 1e-6 kg each, finger_edu's rod-like lower link 1e-9 kg·m²."""
    links = {link.get("name"): link for link in root.findall("link")}
    while True:
        joints = root.findall("joint")
        fixed = next((j for j in joints if j.get("type") == "fixed"), None)
        if fixed is None:
            return
        name = _attribute(_child(fixed, "child"), "link")
        parent = _attribute(_child(fixed, "parent"), "link")
        placement = _origin(fixed)
        child = links.pop(name)
        _set_inertia(links[parent], _inertia(links[parent]) + placement.act(_inertia(child)))
        for joint in joints:
            if _attribute(_child(joint, "parent"), "link") == name:
                _child(joint, "parent").set("link", parent)
                _set_origin(joint, placement * _origin(joint))
        root.remove(fixed)
        root.remove(child)


def mujoco_urdf(robot: Robot) -> str:
    """The robot's URDF as MuJoCo will read it: no geometry, locked joints fixed at their value."""
    if robot.urdf is None:
        raise RobotModelError(f"{robot.name} was built without a URDF: MuJoCo needs one")
    root = read_xml(robot.urdf)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for el in root.findall("gazebo") + root.findall("transmission"):
        root.remove(el)
    names, q_lock = robot.locked_joints
    by_name = {j.get("name"): j for j in root.iter("joint")}
    for name, value in zip(names, q_lock, strict=True):
        _lock(by_name[name], value)
    _fuse_fixed(root)
    return ET.tostring(root, encoding="unicode")


def _mj_body(spec: mujoco.MjSpec, robot: Robot, joint: int) -> Any:
    """The MuJoCo body that moves with Pinocchio's joint ``joint`` (the world for 0): the body of
    the joint's child link (fixed links were fused into it)."""
    if joint == 0:
        return spec.worldbody
    names = {b.name for b in spec.bodies}
    for frame in robot.model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY and frame.name in names:
            return spec.body(frame.name)
    raise RobotModelError(f"MuJoCo's model has no body for joint {robot.model.names[joint]!r}")


def _add_geom(spec: mujoco.MjSpec, body: Any, name: str, shape: Any, placement: pin.SE3) -> Any:
    """A MuJoCo geom for a coal shape at ``placement`` in ``body``'s frame."""
    import coal
    import mujoco

    geom = body.add_geom()
    geom.name = name
    geom.pos = np.array(placement.translation)
    geom.quat = pin.Quaternion(placement.rotation).coeffs()[[3, 0, 1, 2]]
    geom.density = 0.0
    if isinstance(shape, coal.Box):
        geom.type, geom.size = mujoco.mjtGeom.mjGEOM_BOX, np.array(shape.halfSide)
    elif isinstance(shape, coal.Sphere):
        geom.type, geom.size = mujoco.mjtGeom.mjGEOM_SPHERE, np.array([shape.radius, 0, 0])
    elif isinstance(shape, coal.Cylinder):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = np.array([shape.radius, shape.halfLength, 0])
    elif isinstance(shape, coal.Capsule):
        geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        geom.size = np.array([shape.radius, shape.halfLength, 0])
    else:  # a convex hull: its vertices (MuJoCo collides with their hull too)
        mesh = spec.add_mesh()
        mesh.name = f"{name}_mesh"
        mesh.uservert = np.asarray(shape.points(), dtype=float).ravel().tolist()
        geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, mesh.name
    return geom


def add_geometry(spec: mujoco.MjSpec, robot: Robot, collisions: Any) -> None:
    """The geometry of ``collisions`` added to the spec with contact on (see the module's
    docstring): links (contype 1, conaffinity 2) touch obstacles (2, 1) but not each other except
    in the pairs of interest, which are explicit pairs."""
    names = []
    for i, g in enumerate(collisions.model.geometryObjects):
        obstacle = i >= collisions.n_links
        body = spec.worldbody if obstacle else _mj_body(spec, robot, g.parentJoint)
        name = f"pathctl/{g.name}"
        geom = _add_geom(spec, body, name, g.geometry, g.placement)
        geom.contype, geom.conaffinity = (2, 1) if obstacle else (1, 2)
        names.append(name)
    for a, b in collisions.pairs:
        if b < collisions.n_links:
            pair = spec.add_pair()
            pair.geomname1, pair.geomname2 = names[a], names[b]
