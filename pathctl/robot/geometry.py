"""The robot's collision geometry, as :class:`~pathctl.robot.collision.Collisions` uses it.

:func:`robot_geometry` loads a URDF's ``<collision>`` elements through Pinocchio (its ``<visual>``
ones when there are none, said once with a :class:`CollisionWarning`) and keeps one convex piece
per link: its meshes and boxes merged into their convex hull, spheres, cylinders and capsules as
they are. :func:`lever_arms` bounds how far a joint's motion can move each piece, which lets the
distances be skipped where they cannot have come near (:class:`~pathctl.robot.collision.Collisions`).
:func:`srdf_beside` finds the SRDF that comes with a URDF.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from pathctl.exceptions import InvalidParameterError, RobotModelError, native_message
from pathctl.robot.hull import convex_hull
from pathctl.robot.native import from_urdf
from pathctl.robot.robot import FloatArray, Robot


class CollisionWarning(UserWarning):
    """Said once per robot: no ``<collision>`` geometry, the visuals stand in."""


def _points(geometry: Any, placement: pin.SE3) -> FloatArray | None:
    """The vertices of a mesh or box in the parent joint's frame (None: a round primitive)."""
    if isinstance(geometry, coal.Box):
        h = np.asarray(geometry.halfSide)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    elif isinstance(geometry, coal.ConvexBase):
        corners = np.array(geometry.points())
    elif isinstance(geometry, coal.BVHModelBase):
        corners = np.array(geometry.vertices())
    else:
        return None
    return corners @ placement.rotation.T + placement.translation


def _merged(model: pin.Model, geoms: pin.GeometryModel) -> pin.GeometryModel:
    """One convex geometry per link: its meshes and boxes merged into a hull, spheres, cylinders
    and capsules kept as they are."""
    out = pin.GeometryModel()
    by_link: dict[tuple[int, int], list[Any]] = {}
    for g in geoms.geometryObjects:
        by_link.setdefault((g.parentJoint, g.parentFrame), []).append(g)
    for (joint, frame), items in by_link.items():
        link = model.frames[frame].name
        clouds = [_points(g.geometry, g.placement) for g in items]
        hulled = [p for p in clouds if p is not None]
        if hulled:
            try:
                hull = convex_hull(np.vstack(hulled))
            except InvalidParameterError as exc:  # flat, or past coal's neighbours
                raise RobotModelError(f"link {link!r}'s collision geometry: {exc}") from exc
            obj = pin.GeometryObject(link, joint, frame, pin.SE3.Identity(), hull)
            out.addGeometryObject(obj)
        for i, (g, p) in enumerate(zip(items, clouds, strict=True)):
            if p is None:
                name = link if not hulled and len(items) == 1 else f"{link}/{i}"
                out.addGeometryObject(
                    pin.GeometryObject(name, joint, frame, g.placement, g.geometry)
                )
    return out


def robot_geometry(robot: Robot) -> pin.GeometryModel:
    """The robot's collision geometry (its URDF's ``<collision>``, else ``<visual>`` with a
    warning), one convex piece per link."""
    if robot.urdf is None:
        raise RobotModelError(f"{robot.name} was built without a URDF: no collision geometry")
    from pathctl.robot.loading import default_package_dirs, distinct_locked_names

    dirs = robot.package_dirs or [str(d) for d in default_package_dirs(Path(robot.urdf))]
    try:
        full, geoms = from_urdf(
            pin.buildModelsFromUrdf, robot.urdf, dirs, geometry_types=pin.GeometryType.COLLISION
        )
    except (ValueError, RuntimeError) as exc:
        raise RobotModelError(
            f"the collision geometry of {robot.urdf} does not load (meshes are looked up in"
            f" {dirs}): {native_message(exc)}"
        ) from exc
    names, values = robot.locked_joints
    if names:
        q = pin.neutral(full)
        for name, value in zip(names, values, strict=True):
            q[full.joints[full.getJointId(name)].idx_q] = value
        full = distinct_locked_names(full, names)
        _, reduced = pin.buildReducedModel(full, [geoms], [full.getJointId(n) for n in names], q)
        geoms = reduced[0]
    if geoms.ngeoms == 0:
        name = Path(robot.urdf).name
        try:
            geoms = robot.visual_model.copy()
        except RobotModelError as exc:  # the visuals do not load either: nothing to check
            warnings.warn(
                f"{name} has no <collision> geometry and its <visual> geometry does not load"
                f" ({str(exc).split(': ')[-1]}): the arm's collisions are not checked",
                CollisionWarning,
                stacklevel=3,
            )
            return pin.GeometryModel()
        warnings.warn(
            f"{name} has no <collision> geometry: its <visual> geometry stands in",
            CollisionWarning,
            stacklevel=3,
        )
    try:
        return _merged(robot.model, geoms)
    except RobotModelError as exc:
        raise RobotModelError(f"{Path(robot.urdf).name}: {exc}") from exc


def srdf_beside(robot: Robot) -> Path | None:
    """The SRDF that comes with the robot's URDF, if one does: ``NAME.srdf`` beside it or in a
    sibling ``srdf`` folder (the ROS description layout), or the one example-robot-data names."""
    if robot.urdf is None:
        return None
    urdf = Path(robot.urdf)
    names = [urdf.stem]
    try:
        from example_robot_data.robots_loader import ROBOTS

        srdf_name = str(getattr(ROBOTS.get(robot.name), "srdf_filename", None) or "")
        if srdf_name:
            names.insert(0, Path(srdf_name).stem)
    except ImportError:  # pragma: no cover - a dependency
        pass
    for name in names:
        for candidate in (
            urdf.with_name(f"{name}.srdf"),
            urdf.parent.parent / "srdf" / f"{name}.srdf",
        ):
            if candidate.is_file():
                return candidate
    return None


def lever_arms(robot: Robot, geoms: pin.GeometryModel) -> FloatArray:
    """(ngeoms, nv): for each geometry and joint, a bound on how far (m) any point of the geometry
    moves per unit of that joint's motion (rad or m), whatever the other joints: 1 for a prismatic
    joint that carries it, for a revolute one the distance from the joint's origin to the
    geometry's joint along the chain (each joint placement's offset, added: the triangle
    inequality) plus the geometry's own reach from its joint; 0 for joints that do not carry it.
    With x the joint coordinates, |d(x) − d(x0)| <= Σ_j (L_aj + L_bj) |x_j − x0_j| for a pair (a, b)."""
    model = robot.model
    out = np.zeros((geoms.ngeoms, robot.nv))
    for g, obj in enumerate(geoms.geometryObjects):
        joint = obj.parentJoint
        if joint == 0:
            continue
        points = _points(obj.geometry, obj.placement)
        if points is not None:
            reach = float(np.linalg.norm(points, axis=1).max())
        else:
            radius = float(getattr(obj.geometry, "radius", 0.0))
            half = float(getattr(obj.geometry, "halfLength", 0.0))
            reach = float(np.linalg.norm(obj.placement.translation)) + radius + half
        along = reach
        while joint != 0:
            j = model.joints[joint]
            prismatic = "Prismatic" in j.shortname()
            out[g, j.idx_v : j.idx_v + j.nv] = 1.0 if prismatic else along
            along += float(np.linalg.norm(model.jointPlacements[joint].translation))
            joint = model.parents[joint]
    return out
