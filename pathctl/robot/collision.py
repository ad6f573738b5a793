"""The arm's collision geometry and the things around it: distances, contacts, and their rates.

:class:`Collisions` holds the robot's collision geometry from its URDF (``<collision>``; its
``<visual>`` when there is none, said once), the :class:`~pathctl.robot.obstacles.Obstacle` s fixed in
the world, and the *pairs of interest* with each one's security distance
(:func:`~pathctl.robot.pairs.pairs_of_interest`: every link against every obstacle, the link pairs
an SRDF or a sampling leaves, a quarter of the margin for the link pairs close by construction).

Meshes are used as their convex hulls, and a link's meshes and boxes merged into one hull (a
conservative bound: GJK on a hull costs a microsecond, on the triangles far more). Distances are
signed (negative: the depth of a penetration, m) and come from coal's GJK/EPA through Pinocchio.

For a pair at distance d with witness points p_a on body a and p_b on body b and the unit normal n
(from a to b), the distance changes as ḋ = nᵀ (J_b(p_b) − J_a(p_a)) q̇, J_x(p) the world-frame
velocity Jacobian of the point p fixed to x (zero for an obstacle). :meth:`Collisions.damper`
turns each pair closer than ``influence`` into the velocity damper

    ḋ >= −k (d − d_s),   k = ``gain`` (1/s), d_s = ``margin`` (m),

as the rows G q̇ <= h of a linear constraint (Faverjon and Tournassoud's damper, the form of mink's
collision avoidance limit), which the loop keeps (:mod:`pathctl.control.time_scaling`). d_s is the
security distance, ``influence`` the distance where the damper starts to act. A pair closer than
d_s (one that starts there) keeps ḋ >= 0: it may not come closer, and is not forced apart. Pairs of
links nearer than the margin in most of the arm's configurations (UR's forearm and wrist_2, its
base and upper arm: 19 mm apart wherever the arm is) are found by sampling and keep a quarter of
the margin (:attr:`Collisions.close_pairs`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.config import POSITIVE, Config, Flag, Number, SettingError, Text, setting
from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.robot.geometry import lever_arms, robot_geometry
from pathctl.robot.obstacles import obstacles_from
from pathctl.robot.pairs import label, pairs_of_interest
from pathctl.robot.robot import FloatArray, Robot

#: What two GJK runs on the same pair may differ by (m): a bound is lowered by it.
GJK_TOL = 1e-6

#: The step along the joint velocity (rad of joint motion) over which the damper rows' rate of
#: turn is taken by a difference: large against GJK's tolerance on the witness points, small
#: against the curvature of the distance.
TURN_STEP = 1e-5

#: The forward and backward differences of a damper row's turn agree to this fraction, or the
#: row's nearest features changed within the step.
TURN_AGREE = 0.01


@dataclass(frozen=True)
class CollisionConfig(Config):
    """What pathctl checks and keeps about contact (see the module's docstring)."""

    what = "the collision checks"
    enabled: bool = setting(
        True,
        doc="check the path before the run and record the distances during it",
        check=Flag(),
    )
    check_path: bool = setting(
        True,
        doc="refuse a path whose reach-check configurations touch (before the run)",
        check=Flag(),
    )
    self_collision: bool = setting(True, doc="check the links against each other", check=Flag())
    margin: float = setting(
        0.02,
        unit="m",
        doc="the distance kept between the arm and anything else",
        check=Number(0, 1),
    )
    influence: float = setting(
        0.08,
        unit="m",
        doc="the velocity damper acts on pairs closer than this (> margin)",
        check=Number(0, 10, open_lo=True),
    )
    gain: float = setting(
        5.0, unit="1/s", doc="the damper: ḋ >= −gain (d − margin)", check=POSITIVE
    )
    avoid: bool = setting(
        True,
        doc="keep the margin in the loop (redundant arms move their null space, then the pace"
        " yields)",
        check=Flag(),
    )
    srdf: str | None = setting(
        None, doc="an SRDF whose <disable_collisions> pairs are left out", check=Text()
    )
    samples: int = setting(
        2000,
        doc="random configurations that find the pairs that never touch (no SRDF)",
        check=Number(0, 1e6, integer=True),
    )

    def validate(self) -> None:
        """The influence distance must exceed the margin."""
        if self.influence <= self.margin:
            raise SettingError(
                f"{{where}}influence = {self.influence} m must exceed margin = {self.margin} m"
            )


class Contact(NamedTuple):
    """The closest pair at one configuration (:meth:`Collisions.closest`)."""

    distance: float  #: signed, m (negative: penetration depth)
    pair: str  #: "body_a – body_b"
    point: FloatArray  #: the witness point on body a, m


class Collisions:
    """The robot's geometry, its obstacles and the pairs of interest (see the module docstring).

    Args:
        robot: the arm.
        obstacles: :class:`~pathctl.robot.obstacles.Obstacle` s (or tables with their fields).
        config: a :class:`CollisionConfig` (default: its defaults).
        cache: a folder for the never-touching pairs' cache (default: none, computed each time).
    """

    def __init__(
        self,
        robot: Robot,
        obstacles: Sequence[Any] = (),
        config: CollisionConfig | None = None,
        cache: str | Path | None = None,
    ) -> None:
        self.robot = robot
        self.config = config or CollisionConfig()
        self.obstacles = obstacles_from(list(obstacles), "obstacles")
        self.model = robot_geometry(robot)
        self.n_links = self.model.ngeoms
        links = [g.name for g in self.model.geometryObjects]
        for obstacle in self.obstacles:
            if obstacle.name in links:
                raise InvalidParameterError(
                    f"obstacle {obstacle.name!r}: the robot has a link of that name; rename it"
                )
            obj = pin.GeometryObject(obstacle.name, 0, 0, obstacle.placement, obstacle.geometry())
            self.model.addGeometryObject(obj)
        chosen = pairs_of_interest(robot, self.model, self.n_links, self.config, cache)
        allowed = self._allowed(chosen.pairs)
        keep = [k for k, p in enumerate(chosen.pairs) if p not in allowed]
        pairs = [chosen.pairs[k] for k in keep]
        #: the pairs an obstacle's ``touches`` lets touch, by name: not checked
        self.allowed = [self.label(a, b) for a, b in allowed]
        self.model.removeAllCollisionPairs()
        for a, b in pairs:
            self.model.addCollisionPair(pin.CollisionPair(a, b))
        self.pairs = pairs
        self.names = [self.label(a, b) for a, b in pairs]
        self.srdf = chosen.srdf
        self._neutral = robot.neutral()
        #: each pair's security distance (m): the margin, or a fraction of it for the pairs of
        #: links that sit closer than the margin in most of the arm's configurations
        self.margins = chosen.margins[keep]
        #: the pairs close by construction, by name, and the security distance each keeps (m)
        self.close_pairs = chosen.close
        levers = lever_arms(robot, self.model)
        #: per pair, a bound on |∂d/∂x_j| (m per rad or m): the lever arms of its two bodies
        self._lipschitz = np.array([levers[a] + levers[b] for a, b in pairs]).reshape(-1, robot.nv)
        self.reset()

    def _allowed(self, pairs: list[tuple[int, int]]) -> list[tuple[int, int]]:
        """The (link, obstacle) pairs among ``pairs`` whose obstacle's ``touches`` names the link;
        a name that is no link of the arm is refused with the links it has."""
        objects = self.model.geometryObjects
        links = sorted({objects[k].name.split("/")[0] for k in range(self.n_links)})
        out = []
        for k, obstacle in enumerate(self.obstacles):
            for name in obstacle.touches or []:
                if name not in links:
                    raise UnknownNameError(
                        f"link in obstacle {obstacle.name!r}'s touches", name, links
                    )
            index = self.n_links + k
            out += [
                (a, b) for a, b in pairs
                if b == index and objects[a].name.split("/")[0] in (obstacle.touches or [])
            ]  # fmt: skip
        return out

    def reset(self) -> None:
        """Forget every query made so far: fresh Pinocchio and coal data (whose GJK starts from
        the last witness points, so that a result's last digits depend on the queries before it)
        and no distance known. A run that reuses this object then computes what a new one
        would."""
        self.data = pin.GeometryData(self.model)
        for request in self.data.distanceRequests:
            request.enable_signed_distance = True
        # the results, once: each is a view of coal's, updated in place by every query (reading
        # them through data.distanceResults builds the list's wrappers again, 7 µs for one pair)
        self._results = list(self.data.distanceResults)
        self._kin = self.robot.model.createData()
        #: each pair's two bodies' joints, and each joint's support: the joint velocities that
        #: move it (a row of 0/1 over nv; the world's all 0)
        self._joint_of = np.array(
            [[self.model.geometryObjects[g].parentJoint for g in pair] for pair in self.pairs],
            dtype=int,
        ).reshape(-1, 2)
        self._support = _supports(self.robot.model)
        self._key = b""
        self._d0 = np.full(len(self.pairs), -np.inf)  # each pair's distance where last computed
        self._x0 = np.zeros((len(self.pairs), self.robot.nv))  # ... and the joint coordinates there

    # -- which pairs -----------------------------------------------------------------------------

    def label(self, a: int, b: int) -> str:
        """The pair's name, "body_a – body_b"."""
        return label(self.model, (a, b))

    # -- queries ---------------------------------------------------------------------------------

    def _update(self, q: FloatArray) -> None:
        key = q.tobytes()
        if key != self._key:
            pin.computeDistances(self.robot.model, self._kin, self.model, self.data, q)
            self._key = key
            self._d0 = np.array([r.min_distance for r in self._results])
            self._x0[:] = pin.difference(self.robot.model, self._neutral, q)

    def _within(self, q: FloatArray, reach: float) -> tuple[list[int], FloatArray]:
        """The pairs closer than ``reach`` (m) at q and all pairs' distances where known (the
        others' lower bounds). A pair is computed again only where its bound allows it to be that
        close: d(x) >= d(x0) − Σ_j L_j |x_j − x0_j| from where it was last computed (L: the lever
        arms of :func:`~pathctl.robot.geometry.lever_arms`), so pairs far apart cost a few
        multiply-adds, not a GJK call and the reading of its result."""
        x = np.asarray(pin.difference(self.robot.model, self._neutral, q))
        bound = self._d0 - np.einsum("ij,ij->i", np.abs(self._x0 - x), self._lipschitz)
        redo = (bound < reach + GJK_TOL).nonzero()[0].tolist()
        if redo:
            pin.updateGeometryPlacements(self.robot.model, self._kin, self.model, self.data, q)
            for k in redo:
                bound[k] = pin.computeDistance(self.model, self.data, k).min_distance
            self._d0[redo] = bound[redo]
            self._x0[redo] = x
            self._key = b""  # the full record of :meth:`distances` is stale now
        return [k for k in redo if bound[k] < reach], bound

    def near(self, q: ArrayLike) -> bool:
        """Whether some pair is closer than ``influence`` at q."""
        if not self.pairs:
            return False
        return bool(self._within(np.asarray(q, dtype=float), self.config.influence)[0])

    def distances(self, q: ArrayLike) -> FloatArray:
        """The signed distance of each pair of :attr:`names` at q, m."""
        if not self.pairs:
            return np.zeros(0)
        self._update(np.asarray(q, dtype=float))
        return self._d0.copy()

    def closest(self, q: ArrayLike) -> Contact | None:
        """The closest pair at q (None when there are no pairs)."""
        d = self.distances(q)
        if not len(d):
            return None
        k = int(np.argmin(d))
        point = np.array(self._results[k].getNearestPoint1())
        return Contact(float(d[k]), self.names[k], point)

    def first_contact(self, qs: ArrayLike, clearance: float = 0.0) -> tuple[int, Contact] | None:
        """The first of the configurations ``qs`` (k, nq) where a pair is closer than
        ``clearance`` (m; 0: in contact), with that pair, or None."""
        for i, q in enumerate(np.atleast_2d(np.asarray(qs, dtype=float))):
            hit = self.closest(q)
            if hit is not None and hit.distance < clearance:
                return i, hit
        return None

    def nearby(self, q: ArrayLike, reach: float) -> tuple[list[int], FloatArray, FloatArray]:
        """The pairs closer than ``reach`` (m) at q, their signed distances (m) and their
        gradients ∂d/∂q (k x nv, m per rad or per m)."""
        if not self.pairs:
            return [], np.zeros(0), np.zeros((0, self.robot.nv))
        q = np.asarray(q, dtype=float)
        close, d = self._within(q, reach)
        return close, d[close], -self._gradients(q, close)

    def damper(self, q: FloatArray) -> tuple[FloatArray, FloatArray, list[int]]:
        """The velocity damper's rows G q̇ <= h (G: k x nv, h: k, 1/s·m and m/s) for the pairs
        closer than ``influence``, and which pairs they are (see the module's docstring)."""
        nv = self.robot.nv
        c = self.config
        close, d = self._within(q, c.influence) if self.pairs else ([], np.zeros(0))
        if not close:
            return np.zeros((0, nv)), np.zeros(0), []
        G = self._gradients(q, close)
        # inside the margin (a start there, a sample's overshoot) a pair may not come closer but
        # is not pushed apart: a push the arm cannot give (ur10's forearm and wrist 18.9 mm apart
        # in an ordinary posture) held the pace at 0 and with it every correction
        h = c.gain * np.maximum(d[close] - self.margins[close], 0.0)
        return G, h, close

    def damper_turn(self, q: FloatArray, v: FloatArray, which: Sequence[int]) -> FloatArray:
        """Ġ, the rate at which the damper's rows G (of the pairs ``which``, as :meth:`damper`
        returned them at q) turn while the arm moves at the joint velocity v: the witness points
        slide and the normal turns. By a directional difference over a step of
        :data:`TURN_STEP` rad along v, centred: (G(q ⊕ ε v) − G(q ⊖ ε v)) / 2ε; a row whose two
        one-sided differences disagree (the nearest features changed: G jumps) turns at 0. A row
        held with equality in a QP (G q̇ = h) then has the exact rate G q̈ = ḣ − Ġ q̇; without Ġ,
        panda's forearm held at the margin beside a table got a q̈_ref 0.05-0.16 rad/s² off its
        reference's rate, and a velocity error of 2-8e-3 rad/s."""
        which = list(which)
        nv = self.robot.nv
        speed = float(np.linalg.norm(v))
        if not which or speed == 0.0:
            return np.zeros((len(which), nv))
        eps = TURN_STEP / speed
        step = eps * np.asarray(v, dtype=float)
        model = self.robot.model
        ahead = self._gradients(pin.integrate(model, q, step), which, update=True)
        behind = self._gradients(pin.integrate(model, q, -step), which, update=True)
        G0 = self._gradients(q, which, update=True)  # and the pairs' results as they were at q
        forward, backward = (ahead - G0) / eps, (G0 - behind) / eps
        turn = 0.5 * (forward + backward)
        # where the nearest features change within the step (a hull's face to its edge), G jumps
        # and a difference across it is no rate: such a row is taken as not turning
        size = np.linalg.norm(turn, axis=1) + speed * np.linalg.norm(G0, axis=1)
        jumps = np.linalg.norm(forward - backward, axis=1) > TURN_AGREE * size
        turn[jumps] = 0.0
        return turn

    def _gradients(self, q: FloatArray, which: Sequence[int], update: bool = False) -> FloatArray:
        """The damper's rows −∂d/∂q = nᵀ (J_a(p_a) − J_b(p_b)) of the pairs ``which`` at q, from
        their distance results (computed afresh with ``update``)."""
        model, kin = self.robot.model, self._kin
        if update:
            pin.updateGeometryPlacements(model, kin, self.model, self.data, q)
            for k in which:
                pin.computeDistance(self.model, self.data, k)
        if not len(which):
            return np.zeros((0, self.robot.nv))
        J = pin.computeJointJacobians(model, kin, q)  # every joint's columns, in the world
        # nᵀ v_p = nᵀ v + (p × n)ᵀ ω for the point p on a body whose spatial velocity is (v, ω) at
        # the world's origin: per pair, the rows [n, p_a × n] and [n, p_b × n] (on floats: a few
        # pairs cost less so than as arrays) against the world Jacobian, each body keeping its
        # own columns (its joint's support; none on the world)
        rows = []
        for k in which:
            result = self._results[k]
            nx, ny, nz = result.normal.tolist()
            row = [nx, ny, nz, 0.0, 0.0, 0.0, nx, ny, nz, 0.0, 0.0, 0.0]
            for at, point in ((3, result.getNearestPoint1()), (9, result.getNearestPoint2())):
                px, py, pz = point.tolist()
                row[at : at + 3] = (py * nz - pz * ny, pz * nx - px * nz, px * ny - py * nx)
            rows.append(row)
        W = np.array(rows)
        joints = self._joint_of[which]
        side_a = (W[:, :6] @ J) * self._support[joints[:, 0]]
        side_b = (W[:, 6:] @ J) * self._support[joints[:, 1]]
        return side_a - side_b

    def metadata(self) -> dict[str, Any]:
        """What a run's results record about the checks."""
        return {
            "pairs": list(self.names),
            "close_pairs": dict(self.close_pairs),
            "allowed": list(self.allowed),
            "obstacles": [o.as_dict() for o in self.obstacles],
            "config": self.config.as_dict(),
        }

    def __repr__(self) -> str:
        return (
            f"Collisions({self.robot.name!r}, links={self.n_links},"
            f" obstacles={len(self.obstacles)}, pairs={len(self.pairs)})"
        )


def _supports(model: pin.Model) -> FloatArray:
    """(njoints, nv): 1 where joint j's velocity moves the body of joint i (i's support), else 0;
    the universe's row is all 0."""
    support = np.zeros((model.njoints, model.nv))
    for i in range(1, model.njoints):
        for j in model.supports[i]:
            if j > 0:
                start, width = model.idx_vs[j], model.nvs[j]
                support[i, start : start + width] = 1.0
    return support
