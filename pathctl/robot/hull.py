"""Convex hulls of point clouds as coal shapes: what a mesh or a link's geometry is checked as.

qhull (through scipy) finds the hull; coal stores it as a :class:`coal.Convex`, whose vertices
each keep at most :data:`MAX_NEIGHBOURS` neighbours. qhull triangulates a flat facet as a fan,
so the flat end of a cylinder of 300 sides gave one vertex 300 neighbours and coal refused the
shape; each flat facet is therefore triangulated again as a strip (at most four neighbours a
vertex within it). A vertex where that many facets truly meet (a cone's tip, a UV sphere's pole)
is refused with what to change.
"""

from __future__ import annotations

import coal
import numpy as np

from pathctl.exceptions import InvalidParameterError

#: Neighbours a vertex of a coal Convex may have (coal counts them in an unsigned char).
MAX_NEIGHBOURS = 255


class FlatHullError(InvalidParameterError):
    """The points span no volume (all on a plane or a line, or fewer than four)."""


def _facets(points: np.ndarray, simplices: np.ndarray, equations: np.ndarray) -> np.ndarray:
    """qhull's triangles, those of each flat facet (they share its plane) made a strip."""
    scale = max(float(np.ptp(points, axis=0).max()), 1e-300)
    planes = np.round(equations / np.array([1.0, 1.0, 1.0, scale]), 9)
    _, group, counts = np.unique(planes, axis=0, return_inverse=True, return_counts=True)
    group = group.ravel()
    flat = counts[group] > 2  # triangles of a facet qhull cut into three or more
    out = [simplices[~flat]]
    order = np.argsort(group[flat], kind="stable")
    members, first = np.unique(group[flat][order], return_index=True)
    for mine in np.split(simplices[flat][order], first[1:]) if len(members) else []:
        corners = np.unique(mine)
        normal = np.cross(*(points[mine[0, 1:]] - points[mine[0, 0]]))
        normal /= np.linalg.norm(normal)
        centre = points[corners].mean(axis=0)
        e1 = points[corners[0]] - centre
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(normal, e1)
        d = points[corners] - centre
        ring = corners[np.argsort(np.arctan2(d @ e2, d @ e1))]  # in turn about the normal
        i, j, strip = 0, len(ring) - 1, []
        while j - i >= 2:  # a zig-zag strip across the convex polygon
            strip.append((ring[i], ring[i + 1], ring[j]))
            i += 1
            if j - i >= 2:
                strip.append((ring[i], ring[j - 1], ring[j]))
                j -= 1
        out.append(np.array(strip, dtype=simplices.dtype))
    return np.concatenate(out)


def convex_hull(points: np.ndarray) -> coal.Convex:
    """The convex hull of ``points`` (k, 3), m, as a coal shape: its vertices and triangles (GJK's
    support search then visits the hull's vertices only). Raises :class:`FlatHullError` for points
    that span no volume, :class:`~pathctl.exceptions.InvalidParameterError` for a vertex past
    :data:`MAX_NEIGHBOURS` (both say what, not which mesh: the caller names it)."""
    from scipy.spatial import ConvexHull, QhullError

    points = np.asarray(points, dtype=float)
    try:
        if len(points) < 4 or not np.all(np.isfinite(points)):
            raise QhullError("fewer than four finite points")
        hull = ConvexHull(points)
    except QhullError as exc:
        raise FlatHullError(
            "its points span no volume (all on a plane or a line): give it a thickness"
        ) from exc
    vertices = points[hull.vertices]
    index = np.empty(len(points), dtype=np.int64)  # a point's row among the hull's vertices
    index[hull.vertices] = np.arange(len(hull.vertices))
    triangles = index[_facets(points, hull.simplices, hull.equations)]
    edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    degree = np.bincount(np.unique(edges, axis=0).ravel(), minlength=len(vertices))
    if degree.max() > MAX_NEIGHBOURS:
        at = vertices[int(degree.argmax())]
        raise InvalidParameterError(
            f"its convex hull has a vertex, at ({at[0]:.4g}, {at[1]:.4g}, {at[2]:.4g}) m, where"
            f" {int(degree.max())} facets meet, past the {MAX_NEIGHBOURS} coal holds (a cone's tip"
            " or a UV sphere's pole): give that point fewer faces, or use a primitive shape"
        )
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(triangles), len(vertices))
    bvh.addVertices(np.ascontiguousarray(vertices))
    bvh.addTriangles(np.ascontiguousarray(triangles))
    bvh.endModel()
    bvh.buildConvexRepresentation(False)
    return bvh.convex
