"""Which pairs of bodies the collision checks watch, and the security distance each keeps.

:func:`pairs_of_interest` chooses them for :class:`~pathctl.robot.collision.Collisions`: every
link against every obstacle, and every two links except

- adjacent links (one the other's parent after fixed joints are merged, or on the same joint):
  they touch at their joint by design;
- the pairs an SRDF disables (``<disable_collisions>``), when one is given (example-robot-data's
  arms ship one);
- otherwise, the pairs that never touch (or always do) over ``samples`` random configurations
  inside the joint limits, as MoveIt's setup assistant computes them;
- in either case, the pairs no joint moves: in contact in nearly all of :data:`CLOSE_SAMPLES`
  random configurations (a hand-written SRDF may list only the adjacent pairs: finger_edu's base
  and middle link overlap by design), or at a distance that does not change (:data:`RIGID`:
  z1's base and the hub of its link02).

Each pair keeps the ``margin`` as its security distance, except the link pairs that sit close by
construction: nearer than the margin in more than :data:`CLOSE` of :data:`CLOSE_SAMPLES` random
configurations (ur10's base and upper arm, its forearm and wrist_2; z1's link04 and link06). These
keep :data:`CLOSE_MARGIN` of it, or their rows would hold the arm wherever it starts. Both
samplings are cached as JSON files in the ``cache`` folder, keyed by what they depend on; a
damaged or foreign cache is computed again, one that cannot be written is only slower next time.
"""

from __future__ import annotations

import hashlib
import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from pathctl.exceptions import InvalidParameterError
from pathctl.files import check_input_size, read_xml
from pathctl.robot.geometry import srdf_beside
from pathctl.robot.robot import FloatArray, Robot

#: A pair "always" touches when it does in more than this fraction of the samples.
ALWAYS = 0.95

#: A link pair sits close by construction when it is nearer than the margin in more than this
#: fraction of the random configurations.
CLOSE = 0.5

#: A link pair whose distance changes by less than this over the random configurations is rigid
#: (m): no joint moves one body against the other (z1's base and the hub of link02 stay 20 mm
#: apart whatever the joints do); its damper row would have a gradient of rounding noise.
RIGID = 1e-5

#: The fraction of the margin a pair close by construction keeps (its security distance).
CLOSE_MARGIN = 0.25

#: Random configurations over which the link pairs' distances are sampled to find the close ones.
CLOSE_SAMPLES = 400

Pair = tuple[int, int]


@dataclass(frozen=True)
class PairsOfInterest:
    """The pairs (geometry indices, links first), each one's security distance (m), the pairs
    close by construction by name with theirs, and the SRDF read (None: sampled)."""

    pairs: list[Pair]
    margins: FloatArray
    close: dict[str, float]
    srdf: Path | None


def pairs_of_interest(
    robot: Robot, geometry: Any, n_links: int, config: Any, cache: str | Path | None
) -> PairsOfInterest:
    """The pairs of ``geometry`` (its first ``n_links`` objects the robot's links, the rest fixed
    obstacles) that ``config`` (a :class:`~pathctl.robot.collision.CollisionConfig`) asks to
    watch, and their security distances."""
    chooser = _Chooser(robot, geometry, n_links, config)
    links, srdf = chooser.link_pairs(cache) if config.self_collision else ([], None)
    obstacles = [
        (a, b)
        for a in range(n_links)
        if geometry.geometryObjects[a].parentJoint != 0  # the base does not move against the world
        for b in range(n_links, geometry.ngeoms)
    ]
    near_pairs, fixed = chooser.close_pairs(links, cache)
    links = [p for k, p in enumerate(links) if k not in fixed]
    near = [links.index(p) for p in near_pairs if p in links]
    pairs = links + obstacles
    margins = np.full(len(pairs), float(config.margin))
    close: dict[str, float] = {}
    for k in near:
        margins[k] = CLOSE_MARGIN * config.margin
        close[chooser.label(pairs[k])] = float(margins[k])
    return PairsOfInterest(pairs, margins, close, srdf)


def label(geometry: Any, pair: Pair) -> str:
    """The pair's name, "body_a – body_b"."""
    objects = geometry.geometryObjects
    return f"{objects[pair[0]].name} – {objects[pair[1]].name}"


class _Chooser:
    """The link pairs' selection and sampling on one robot's geometry."""

    def __init__(self, robot: Robot, geometry: Any, n_links: int, config: Any) -> None:
        self.robot, self.geometry, self.n_links, self.config = robot, geometry, n_links, config

    def label(self, pair: Pair) -> str:
        return label(self.geometry, pair)

    def names(self, pair: Pair) -> tuple[str, str]:
        objects = self.geometry.geometryObjects
        return objects[pair[0]].name, objects[pair[1]].name

    def adjacent(self, a: int, b: int) -> bool:
        parents = self.robot.model.parents
        ja, jb = (self.geometry.geometryObjects[i].parentJoint for i in (a, b))
        return ja == jb or parents[ja] == jb or parents[jb] == ja

    def link_pairs(self, cache: str | Path | None) -> tuple[list[Pair], Path | None]:
        """The link pairs to watch, and the SRDF that chose them (None: sampled or none)."""
        n = self.n_links
        pairs = [(a, b) for a in range(n) for b in range(a + 1, n) if not self.adjacent(a, b)]
        if not pairs:
            return [], None
        config = self.config
        srdf = Path(config.srdf).expanduser() if config.srdf else srdf_beside(self.robot)
        if srdf is not None:
            return self.srdf_pairs(pairs, srdf), srdf
        key = _key(
            self.robot.urdf_sha256,
            self.robot.locked_joints,
            config.samples,
            [g.name for g in self.geometry.geometryObjects[:n]],
        )
        stored = _read(cache, "collision-pairs", key, "pairs", keyed=False)
        known = {self.names(p) for p in pairs}
        if stored and all(isinstance(p, list) and tuple(p) in known for p in stored):
            kept = {tuple(p) for p in stored}
            return [p for p in pairs if self.names(p) in kept], None
        # no cache, or one that is empty or names pairs this model does not have (damaged,
        # another model's, or edited): sampled again, never trusted to switch the checks off
        out = self.sampled(pairs)
        _write(cache, "collision-pairs", key, {"pairs": [list(self.names(p)) for p in out]})
        return out, None

    def srdf_pairs(self, pairs: list[Pair], srdf: Path) -> list[Pair]:
        if not srdf.is_file():
            raise InvalidParameterError(f"srdf: no file at {srdf.resolve()}")
        check_input_size(srdf, "the SRDF")
        try:
            root = read_xml(srdf)
        except ET.ParseError as exc:
            raise InvalidParameterError(f"srdf: {srdf} is not valid XML ({exc})") from None
        if root.tag != "robot":
            raise InvalidParameterError(
                f"srdf: {srdf.name} is not an SRDF (its root is <{root.tag[:40]}>, not <robot>)"
            )
        named = {f.name for f in self.robot.model.frames}
        off = {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}
        if off and not any(pair <= named for pair in off):
            # another arm's SRDF (or a typo in the path): none of its pairs is this arm's, so it
            # would decide nothing; a whole robot's SRDF for one of its arms names some
            sample = next(iter(sorted(str(n) for pair in off for n in pair)))
            raise InvalidParameterError(
                f"srdf: {srdf.name} names no pair of {self.robot.name}'s links (e.g."
                f" {sample[:60]!r}); give this arm's SRDF"
            )
        return [p for p in pairs if frozenset(self.links(p)) not in off]

    def links(self, pair: Pair) -> tuple[str, str]:
        """The links (frames) the pair's two geometries are fixed to: what an SRDF names (a link
        of several collision shapes, as panda_collision's "panda_link1/1", is one link there)."""
        objects, frames = self.geometry.geometryObjects, self.robot.model.frames
        return frames[objects[pair[0]].parentFrame].name, frames[objects[pair[1]].parentFrame].name

    def sampled(self, pairs: list[Pair]) -> list[Pair]:
        """The pairs that touch in some but not nearly all of the random configurations."""
        n = self.config.samples
        if n == 0:
            return pairs
        geoms, data, kin = self.sampler(pairs)
        model, neutral = self.robot.model, self.robot.neutral()
        hits = np.zeros(len(pairs))
        for q in self.random_configurations(n, seed=0):
            pin.computeCollisions(model, kin, geoms, data, q, False)
            hits += [r.isCollision() for r in data.collisionResults]
        pin.computeCollisions(model, kin, geoms, data, neutral, False)
        default = [r.isCollision() for r in data.collisionResults]  # MoveIt's "Default"
        return [
            p for p, h, d in zip(pairs, hits, default, strict=True) if 0 < h <= ALWAYS * n and not d
        ]

    def close_pairs(
        self, links: list[Pair], cache: str | Path | None
    ) -> tuple[list[Pair], list[int]]:
        """The pairs among ``links`` close by construction, and the indices of those the arm
        cannot move apart or together: in contact in more than :data:`ALWAYS` of the samples
        (MoveIt's "Always", which a hand-written SRDF may not list, as finger_edu's base and
        middle link) or :data:`RIGID`; sampled once and cached."""
        margin = float(self.config.margin)
        if not links or self.config.samples == 0:
            return [], []
        names = [self.label(p) for p in links]
        key = _key(
            self.robot.urdf_sha256,
            self.robot.locked_joints,
            margin,
            CLOSE,
            ALWAYS,
            RIGID,
            CLOSE_SAMPLES,
            names,
        )
        close = _read(cache, "close-pairs", key, "close")
        fixed = _read(cache, "close-pairs", key, "fixed")
        foreign = any(n not in names for n in (close or []) + (fixed or []))
        if close is None or fixed is None or foreign:
            geoms, data, kin = self.sampler(links)
            model = self.robot.model
            samples = []
            for q in self.random_configurations(CLOSE_SAMPLES, seed=1):
                pin.computeDistances(model, kin, geoms, data, q)
                samples.append([r.min_distance for r in data.distanceResults])
            d = np.array(samples)
            near, inside = (d < margin).sum(axis=0), (d < 0.0).sum(axis=0)
            unmoved = (inside > ALWAYS * CLOSE_SAMPLES) | (np.ptp(d, axis=0) < RIGID)
            close = [name for name, k in zip(names, near, strict=True) if k > CLOSE * CLOSE_SAMPLES]
            fixed = [n for n, f in zip(names, unmoved, strict=True) if f]
            _write(cache, "close-pairs", key, {"close": close, "fixed": fixed})
        near_pairs = (
            [] if margin <= 0.0 else [links[names.index(str(n))] for n in close if n in names]
        )
        return near_pairs, [names.index(str(n)) for n in fixed if n in names]

    def sampler(self, pairs: list[Pair]) -> tuple[Any, Any, Any]:
        """A copy of the geometry that holds only ``pairs``, its data and kinematic data."""
        geoms = self.geometry.copy()
        geoms.removeAllCollisionPairs()
        for a, b in pairs:
            geoms.addCollisionPair(pin.CollisionPair(a, b))
        return geoms, pin.GeometryData(geoms), self.robot.model.createData()

    def random_configurations(self, n: int, seed: int) -> Iterator[FloatArray]:
        """``n`` configurations drawn uniformly inside the joint limits (±π where unbounded)."""
        lo, hi = self.robot.position_bounds()
        lo = np.where(np.isfinite(lo), lo, -math.pi)
        hi = np.where(np.isfinite(hi), hi, math.pi)
        rng = np.random.default_rng(seed)
        neutral = self.robot.neutral()
        for _ in range(n):
            yield np.asarray(pin.integrate(self.robot.model, neutral, rng.uniform(lo, hi)))


#: The largest cache file read (bytes): a 300 MB one raised MemoryError; ours hold a few pairs.
MAX_CACHE_BYTES = 1 << 20


def _key(*parts: Any) -> str:
    return hashlib.sha256(json.dumps(list(parts), default=str).encode()).hexdigest()


def _path(cache: str | Path | None, kind: str, key: str) -> Path | None:
    return Path(cache) / f"{kind}-{key[:16]}.json" if cache is not None else None


def _read(
    cache: str | Path | None, kind: str, key: str, field: str, keyed: bool = True
) -> list[Any] | None:
    """The cached list ``field`` of the file named by ``key``, or None (no cache, damaged, or,
    when ``keyed``, holding another key)."""
    path = _path(cache, kind, key)
    if path is None or not path.is_file():
        return None
    try:
        if path.stat().st_size > MAX_CACHE_BYTES:  # no cache of ours is so large: computed again
            return None
        stored = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):  # (a deeply nested file: damaged)
        return None
    if not isinstance(stored, dict) or (keyed and stored.get("key") != key):
        return None
    value = stored.get(field)
    return value if isinstance(value, list) else None


def _write(cache: str | Path | None, kind: str, key: str, fields: dict[str, list[Any]]) -> None:
    path = _path(cache, kind, key)
    if path is None:
        return
    from pathctl.files import write_text_atomic

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, json.dumps({"key": key, **fields}))
    except OSError:
        pass  # a cache that cannot be written is only slower next time
