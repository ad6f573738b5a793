"""Obstacles in the viewer, and the closest pair marked while it is under the margin.

:func:`add_obstacles` draws a run's obstacles (its metadata's ``collisions.obstacles``) as meshcat
objects at their poses: boxes, spheres, cylinders (meshcat's cylinder runs along its y axis, so it
is turned onto the obstacle's z), meshes as their convex hulls. :func:`closest_marks` gives, per
keyframe, the segment between the witness points of the closest pair when its distance is under
the margin (a red bar in the animation; shrunk to nothing otherwise).
"""

from __future__ import annotations

from typing import Any

import meshcat
import meshcat.geometry as g
import numpy as np

from pathctl.paths import FloatArray
from pathctl.robot.obstacles import Obstacle, obstacles_from

#: Obstacles' colour and opacity, and the closest pair's bar colour.
COLOUR, OPACITY, MARK = 0x8C6D46, 0.6, 0xD62728

_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


def _shape(obstacle: Obstacle) -> tuple[Any, FloatArray]:
    """The meshcat geometry of ``obstacle`` and its transform in the obstacle's frame."""
    size = obstacle.size
    if obstacle.shape == "box":
        return g.Box(list(map(float, size))), np.eye(4)
    if obstacle.shape == "sphere":
        return g.Sphere(float(size if isinstance(size, (int, float)) else size[0])), np.eye(4)
    if obstacle.shape == "cylinder":
        return g.Cylinder(float(size[1]), float(size[0])), _Y_TO_Z
    from scipy.spatial import ConvexHull

    points = np.array(obstacle.geometry().points())
    hull = ConvexHull(points)
    return g.TriangularMeshGeometry(points, hull.simplices), np.eye(4)


def add_obstacles(vis: meshcat.Visualizer, meta: dict[str, Any]) -> list[Obstacle]:
    """Draw the run's obstacles under ``vis["obstacles"]``; returns them."""
    obstacles = obstacles_from((meta.get("collisions") or {}).get("obstacles") or [])
    for obstacle in obstacles:
        shape, local = _shape(obstacle)
        node = vis["obstacles"][obstacle.name]
        node.set_object(shape, g.MeshLambertMaterial(color=COLOUR, opacity=OPACITY))
        node.set_transform(obstacle.placement.homogeneous @ local)
    return obstacles


def closest_marks(
    robot: Any, meta: dict[str, Any], qs: FloatArray
) -> tuple[FloatArray, FloatArray] | None:
    """Per configuration of ``qs``: the witness points (a, b) of the closest pair, both (k, 3),
    equal where its distance is at or over the margin; None when the run had no collision
    checks."""
    info = meta.get("collisions")
    if not info:
        return None
    from pathctl.robot.collision import CollisionConfig, Collisions

    config = CollisionConfig(**{**info["config"], "samples": 0})
    world = Collisions(robot, info.get("obstacles") or [], config)
    keep = [k for k, name in enumerate(world.names) if name in set(info["pairs"])]
    if not keep:
        return None
    a, b = np.zeros((len(qs), 3)), np.zeros((len(qs), 3))
    for i, q in enumerate(qs):
        d = world.distances(q)[keep]
        k = keep[int(np.argmin(d))]
        result = world.data.distanceResults[k]
        a[i] = result.getNearestPoint1()
        b[i] = result.getNearestPoint2() if d.min() < config.margin else a[i]
    return a, b
