"""Things around the arm: boxes, spheres, cylinders and meshes, each at a pose in the world.

An :class:`Obstacle` is a typed config (the same fields as a scenario's ``[[obstacles]]`` table)
that makes a coal shape fixed in the world (:meth:`Obstacle.geometry`). Sizes are in metres: a
box's ``size`` is its three side lengths, a sphere's its radius, a cylinder's its radius and
length (axis along its own z); a mesh is read from ``mesh`` (STL, OBJ, DAE: what coal's loader
reads), scaled by ``scale``, and used as its convex hull. The pose is ``position`` (m) and ``rpy``
(rad, roll-pitch-yaw about the fixed x, y, z axes, as a URDF's ``<origin>``). Every error names the
obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from pathctl.config import REQUIRED, Choice, Config, Number, Text, Texts, Vector, either, setting
from pathctl.exceptions import InvalidParameterError, native_message
from pathctl.files import check_input_size
from pathctl.robot.hull import convex_hull

#: Meshes' hulls by (file, its mtime and size, scale): a scene asks for an obstacle's shape many
#: times (a run with a mesh obstacle read its file 42 times).
_HULLS: dict[tuple[str, int, int, float], coal.Convex] = {}

#: The shapes an obstacle can have, and what its ``size`` is for each.
SHAPES = {
    "box": "[x, y, z] side lengths, m",
    "sphere": "the radius, m (one number)",
    "cylinder": "[radius, length], m (axis along the cylinder's z)",
    "mesh": "none: give mesh (a file) and scale",
}


@dataclass(frozen=True)
class Obstacle(Config):
    """A fixed obstacle in the world (see the module's docstring)."""

    what = "an obstacle"
    name: str = setting(REQUIRED, doc="its name, used in messages and the viewer", check=Text())
    shape: str = setting("box", doc="box, sphere, cylinder or mesh", check=Choice(tuple(SHAPES)))
    size: Any = setting(
        None,
        unit="m",
        doc="box: [x, y, z] side lengths; sphere: radius; cylinder: [radius, length]",
        check=either(Number(0, 1e3, open_lo=True), Vector()),
    )
    position: list[float] = setting(
        (0.0, 0.0, 0.0), unit="m", doc="its centre in the world frame", check=Vector(3)
    )
    rpy: list[float] = setting(
        (0.0, 0.0, 0.0),
        unit="rad",
        doc="its rotation: roll, pitch, yaw about the world's x, y, z (as a URDF <origin>)",
        check=Vector(3),
    )
    mesh: str | None = setting(
        None, doc="a mesh file (shape = mesh; relative to the scenario's folder)", check=Text()
    )
    scale: float = setting(
        1.0,
        doc="the mesh's coordinates times this (0.001 for millimetres)",
        check=Number(0, 1e6, open_lo=True),
    )
    touches: list[str] | None = setting(
        None,
        doc="the arm's links that may touch it (the tool and the part it works on): their pairs"
        " with it are not checked; the rest of the arm is kept clear",
        check=Texts(),
    )

    def _fail(self, problem: str) -> None:
        raise InvalidParameterError(f"obstacle {self.name!r}: {problem}")

    def validate(self) -> None:
        """The size fits the shape; a mesh has a file."""
        size = self.size
        expected = SHAPES[self.shape]
        if self.shape == "mesh":
            if self.mesh is None:
                self._fail("shape = 'mesh' needs mesh = a file (STL, OBJ or DAE)")
            if size is not None:
                self._fail("a mesh takes no size (its file gives it; scale it with scale)")
            return
        if self.mesh is not None:
            self._fail(f"mesh is for shape = 'mesh', not {self.shape!r}")
        values = [size] if isinstance(size, (int, float)) else size
        count = {"box": 3, "sphere": 1, "cylinder": 2}[self.shape]
        if values is None or len(values) != count or not all(v > 0 for v in values):
            self._fail(f"size = {size!r} is not valid for a {self.shape}: give {expected}")
        if max(abs(v) for v in self.position) > 1e3:
            self._fail(f"position = {self.position} is more than 1 km away")

    @property
    def placement(self) -> pin.SE3:
        """Its pose in the world."""
        rotation = pin.rpy.rpyToMatrix(*self.rpy)
        return pin.SE3(rotation, np.array(self.position, dtype=float))

    def geometry(self) -> coal.CollisionGeometry:
        """Its coal shape, in its own frame."""
        size = self.size
        if self.shape == "box":
            return coal.Box(*map(float, size))
        if self.shape == "sphere":
            return coal.Sphere(float(size if isinstance(size, (int, float)) else size[0]))
        if self.shape == "cylinder":
            return coal.Cylinder(float(size[0]), float(size[1]))
        path = Path(str(self.mesh)).expanduser()
        if not path.is_file():
            self._fail(f"no mesh file at {path.resolve()}")
        stat = path.stat()
        key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size, float(self.scale))
        if key not in _HULLS:
            if len(_HULLS) >= 32:
                _HULLS.pop(next(iter(_HULLS)))
            _HULLS[key] = self._mesh_hull(path)
        return _HULLS[key]

    def _mesh_hull(self, path: Path) -> coal.Convex:
        """The convex hull of the mesh file ``path``, scaled (read and hulled once a file)."""
        try:
            check_input_size(path, f"obstacle {self.name!r}'s mesh")
            bvh = coal.MeshLoader().load(str(path), np.full(3, float(self.scale)))
        except InvalidParameterError:
            raise
        except Exception as exc:  # coal raises a bare ValueError or RuntimeError
            self._fail(
                f"the mesh {path} does not load ({native_message(exc)}); give an STL, OBJ or DAE"
                " file"
            )
        try:
            return convex_hull(np.array(bvh.vertices()))
        except InvalidParameterError as exc:  # flat, or a vertex past coal's neighbours
            self._fail(f"the mesh {path}: {exc}")
        raise AssertionError  # pragma: no cover

    def extent(self) -> float:
        """The radius of a sphere about its centre that holds it, m (for the viewer's framing)."""
        if self.shape == "box":
            return 0.5 * math.sqrt(sum(v * v for v in self.size))
        if self.shape == "sphere":
            return float(self.size if isinstance(self.size, (int, float)) else self.size[0])
        if self.shape == "cylinder":
            return math.hypot(self.size[0], 0.5 * self.size[1])
        return float(np.abs(np.array(self.geometry().points())).max()) * math.sqrt(3)


def obstacles_from(values: Any, where: str = "[[obstacles]]") -> list[Obstacle]:
    """Obstacles from a list of tables (a scenario's ``[[obstacles]]``) or of :class:`Obstacle`;
    names must be distinct."""
    if values is None:
        return []
    if not isinstance(values, (list, tuple)):
        raise InvalidParameterError(
            f"{where} must be a list of tables, got {type(values).__name__}"
        )
    out = []
    for i, value in enumerate(values):
        if isinstance(value, Obstacle):
            out.append(value)
            continue
        if not isinstance(value, dict):
            raise InvalidParameterError(f"{where} entry {i + 1} must be a table")
        label = f"{where} {value.get('name', i + 1)!r}"
        out.append(Obstacle.from_mapping(value, label))
    names = [o.name for o in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InvalidParameterError(
            f"{where}: two obstacles are named {twice[0]!r}; names must differ"
        )
    return out
