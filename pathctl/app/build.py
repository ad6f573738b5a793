"""A scenario turned into the objects of a run, and the run itself.

:func:`build` makes the robot, the path, the pace, the frame and the follower from the completed
sections, each from the config its component owns (:func:`pathctl.app.schema.of`), and makes every
check that can be made before integrating: names, gains, the start's distance to the orthogonal
singularity, the Jacobian at the start, the plant against the control period, and the reach of the
path over the run. :func:`run` simulates what it built.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pathctl.app.schema import ScenarioConfig
from pathctl.app.shared import key_of, shared
from pathctl.config import Tagged
from pathctl.control import PathFollower
from pathctl.control.kinematic_config import HOLD_INITIAL, TANGENT, tangent_rotation
from pathctl.control.linalg import rotation_of
from pathctl.exceptions import InvalidParameterError
from pathctl.frames import Frame, make_frame
from pathctl.paths import PATHS, Curve, FloatArray
from pathctl.robot import Robot, load_robot, mounted
from pathctl.robot.collision import Collisions
from pathctl.sim import PLANTS, IntegratorConfig, NonIdeal, Results, RunConfig, simulate

if TYPE_CHECKING:
    from pathctl.app.scenario import Scenario


@dataclass
class Built:
    """A scenario turned into objects, ready to simulate."""

    robot: Robot
    curve: Curve
    frame: Frame
    follower: PathFollower
    qdot0: np.ndarray
    s0: float
    a0: np.ndarray | None
    run: RunConfig
    integrator: IntegratorConfig
    pace_report: dict[str, Any]

    @property
    def settings(self) -> dict[str, Any]:
        """The keyword arguments of :func:`~pathctl.sim.simulate` for this run."""
        return {**self.run.as_dict(), **self.integrator.as_dict()}


def make_robot(scenario: Scenario) -> Robot:
    """The ``[robot]`` section's arm, guided by the ``[tool]``'s point when it has one."""
    return mounted(load_robot(scenario.settings.robot), scenario.settings.tool)


def make_curve(scenario: Scenario) -> Curve:
    """The ``[path]`` section's curve, placed by its offset."""
    settings = scenario.settings
    return settings.placement.place(PATHS.build(settings.path))


def cache_folder() -> Path:
    """Where pathctl keeps what it computes once per robot (the collision pairs that never
    touch): ``$XDG_CACHE_HOME/pathctl``, by default ``~/.cache/pathctl``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pathctl"


def make_collisions(scenario: Scenario, robot: Robot) -> Collisions | None:
    """The ``[collisions]`` checks with the scenario's ``[[obstacles]]``, or None when off."""
    settings = scenario.settings
    if not settings.collisions.enabled:
        return None
    return Collisions(robot, settings.obstacles, settings.collisions, cache=cache_folder())


def _with_axis(z: FloatArray) -> FloatArray:
    """A rotation whose z axis is ``z`` (its x the world's x, or y, made normal to it)."""
    z = z / np.linalg.norm(z)
    ref = np.eye(3)[0] if abs(z[0]) < 0.9 else np.eye(3)[1]
    x = ref - (ref @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def place_on_path(
    robot: Robot,
    curve: Curve,
    s0: float,
    q_seed: FloatArray,
    rotation: FloatArray | None = None,
) -> FloatArray:
    """A configuration inside the joint limits that puts the guidance point on r(s0) (and the
    tool at ``rotation``, a pose task's R_d there, when known), by bounded least squares from
    ``q_seed`` and random restarts inside the limits (:func:`pathctl.robot.reach.reach`);
    refused, naming the gap, when none exists."""
    from pathctl.robot.reach import reach

    target = curve(s0)
    rotations = None if rotation is None else rotation[None]
    found = reach(robot, target[None, :], q_seed, rotations=rotations, tol=1e-9)
    if found.gaps[0] > 1e-6 and rotation is not None:
        alone = reach(robot, target[None, :], q_seed, tol=1e-9)
        if alone.gaps[0] <= 1e-6:  # the point is reachable: the tool's rotation there is not
            raise InvalidParameterError(
                f"[initial] place = true: r(s0) = {np.round(target, 4).tolist()} (s0 = {s0:g} m)"
                " is in reach, but not with the tool at its rotation there (within the joint"
                " limits); change the tool's rotation or the frame, or give [initial] q"
            )
    if found.gaps[0] > 1e-6:
        raise InvalidParameterError(
            f"[initial] place = true: r(s0) = {np.round(target, 4).tolist()} (s0 = {s0:g} m) is"
            f" {found.gaps[0]:.3g} m out of the guidance point's reach within the joint limits;"
            " move the path or [initial] start, or give [initial] q instead of place"
        )
    return robot.normalize(found.q[0])


def start_posture(
    settings: ScenarioConfig, robot: Robot, curve: Curve, collisions: Collisions | None = None
) -> tuple[FloatArray, FloatArray]:
    """(q0, q̇0) of the ``[initial]`` section: its q (default: the card's checked start,
    :meth:`~pathctl.robot.Robot.default_start`, clear of ``collisions``), or with
    ``place = true`` the configuration that puts the guidance point on r(start) and the tool at
    its rotation there (held in the world, along an axis, or relative to the path frame:
    S(start) R_rel, "tangent" included) by inverse kinematics from there."""
    posture, follow = settings.posture, settings.cascade.follower
    q0 = robot.normalize(posture.q if posture.q is not None else robot.default_start(collisions))
    qdot0 = robot.check_v(posture.v if posture.v is not None else np.zeros(robot.nv), "v")
    if posture.place:  # start on the path: inverse kinematics from q0 to r(s0), s0 a number
        if isinstance(follow.start, str):
            raise InvalidParameterError("[initial] place = true needs a numeric [initial] start")
        kin = settings.cascade.kinematic
        held = None  # a tool held in the world at a given rotation: placed with it
        if kin.tool_frame == "world" and kin.tool_rotation not in (None, HOLD_INITIAL):
            held = rotation_of(kin.tool_rotation)
        elif kin.tool_axis is not None:  # an axis task: a rotation with that z axis
            held = _with_axis(np.asarray(kin.tool_axis, dtype=float))
        elif kin.tool_frame == "path" and kin.tool_rotation not in (None, HOLD_INITIAL):
            held = _path_rotation(settings, curve, float(follow.start))
        q0 = place_on_path(robot, curve, float(follow.start), q0, held)
    return q0, qdot0


def _path_rotation(settings: ScenarioConfig, curve: Curve, s0: float) -> FloatArray:
    """R_d = S(s0) R_rel at the start of a pose task held relative to the path frame: the frame
    of the scenario's variant at s0 (its start condition: a short span is enough), times the
    tool's rotation in it ("tangent": its lead and tilt)."""
    kin = settings.cascade.kinematic
    span = (s0, s0 + 1e-3) if s0 + 1e-3 <= curve.s_max else (max(curve.s_min, s0 - 1e-3), s0)
    frame = make_frame(settings.cascade.frame, curve, s0=s0, span=span)
    if kin.tool_rotation == TANGENT:
        relative = tangent_rotation(float(kin.tool_lead), float(kin.tool_tilt))
    else:
        relative = rotation_of(kin.tool_rotation)
    return frame.at(s0).S @ relative


def build(scenario: Scenario) -> Built:
    """Objects for the run, after every check that can be made before integrating; the follower is
    reset at the scenario's start (once: the run starts from that reset)."""
    settings = scenario.settings
    arm, path = key_of(scenario["robot"]), key_of(scenario["path"])
    robot = shared("robot", arm, lambda: make_robot(scenario))
    curve = shared("curve", path, lambda: make_curve(scenario))
    touch = key_of(arm, scenario.config["obstacles"], scenario["collisions"])
    collisions = shared("collisions", touch, lambda: make_collisions(scenario, robot))
    q0, qdot0 = start_posture(settings, robot, curve, collisions)

    def frames(variant: Tagged, s0: float, span: tuple[float, float]) -> Frame:
        key = key_of(path, scenario["frame"], s0, span)
        return shared("frame", key, lambda: make_frame(variant, curve, s0=s0, span=span))

    follower = PathFollower.from_config(
        robot, curve, settings.cascade, q0=q0, v0=qdot0, collisions=collisions, frames=frames
    )
    q0, s0 = follower.reset_state[0], follower.s0
    duration = settings.run.duration
    follower.check_run(duration)  # a pace that leaves an open path: said before the reach
    if settings.sampled:  # a plant stepped at the control rate: its own bound on the period
        check = getattr(settings.plant.config, "check_period", None)
        if check is not None:
            try:
                check(1.0 / settings.nonideal.rate)
            except InvalidParameterError as exc:
                raise InvalidParameterError(f"[plant] {exc}") from None
    if settings.check_reach:  # a verdict that passed holds for the same run again
        verdict = (arm, path, touch, q0.tolist(), s0, scenario["pace"], scenario["frame"])
        shared(
            "reach",
            key_of(*verdict, scenario["control"], duration),
            lambda: check_reach(
                robot, curve, q0, follower.pace, duration, follower.kinematic, collisions
            ),
        )
    if collisions is not None:  # the run's queries start afresh, reach check or none before
        collisions.reset()
    return Built(
        robot,
        curve,
        follower.frame,
        follower,
        qdot0,
        s0,
        follower.a0,
        settings.run,
        settings.integrator,
        follower.pace_report,
    )


def check_reach(
    robot: Robot,
    curve: Curve,
    q0: Any,
    pace: Any,
    duration: float,
    kinematic: Any = None,
    collisions: Collisions | None = None,
) -> None:
    """Every point r(s_d) of the run, sampled every 2 cm or closer, is within the reach of the
    guidance point inside the joint limits (:func:`pathctl.robot.reach.reach`: IK continued along
    the path plus random restarts), with the tool at its held rotation S(s) R_rel when
    ``kinematic`` is a pose task's controller; otherwise refuse with the true gap. With
    ``collisions`` (and its ``check_path``), the configurations found are checked for contact
    too: a path that makes the arm touch itself or an obstacle is refused with the arc length,
    the two bodies and the depth, when the contact is on the branch continued from q0 (a random
    restart's configuration is another branch, which the arm does not jump to)."""
    from pathctl.robot.reach import ReachWarning, reach, rotation_gap

    lo, hi = pace.span(duration)
    lo, hi = max(lo, curve.s_min), min(hi, curve.s_max)
    samples = int(np.clip(math.ceil((hi - lo) / 0.02) + 1, 24, 400))
    s = np.linspace(lo, hi, samples)
    rotations = None
    if kinematic is not None and hasattr(kinematic, "tool_targets"):
        rotations = kinematic.tool_targets(s)
    elif kinematic is not None and kinematic.R_rel is not None:  # any object with a frame
        rotations = kinematic.frame(s).S @ kinematic.R_rel  # R_d = S(s) R_rel
    found = reach(robot, curve(s), q0, rotations=rotations, tol=1e-6, first_gap=True)
    i = len(found.gaps) - 1
    if found.gaps[i] >= 1e-6 and rotations is not None:
        # the rotation yields before the position (the redundancy's tool rows): refuse only
        # what the guidance point cannot reach, warn about what the tool cannot hold
        placed = reach(robot, curve(s), q0, tol=1e-6, first_gap=True)
        if placed.gaps[-1] < 1e-6:
            angle, k = rotation_gap(robot, curve(s), q0, rotations)
            warnings.warn(
                f"the tool's held rotation is out of reach of {robot.name} along part of the"
                f" path: at s = {s[k]:.4g} m the nearest pose misses it by"
                f" {math.degrees(angle):.3g} deg (the position is reached there); the run keeps"
                " the path and the rotation yields as far as the limits make it",
                ReachWarning,
                stacklevel=2,
            )
            found, rotations = placed, None
        else:
            found, rotations, i = placed, None, len(placed.gaps) - 1
    if found.gaps[i] >= 1e-6:
        raise InvalidParameterError(
            f"the path leaves the reach of {robot.name}: r(s) = "
            f"{np.round(found.points[i], 4).tolist()} at s = {s[i]:.4g} m is {found.gaps[i]:.3g} m"
            " from the nearest point the guidance point reaches within the joint limits; move"
            " the path ([path] offset), shorten the run, or skip this check with"
            " [simulation] check_reach = false"
            + (
                " (the gap includes the tool's held orientation, rad x 0.1 m)"
                if rotations is not None
                else ""
            )
        )
    if collisions is not None and collisions.config.check_path:
        if collisions.first_contact(found.q) is not None:  # one IK configuration touches
            check_clear(robot, curve, s, q0, rotations, collisions)


def check_clear(
    robot: Robot,
    curve: Curve,
    s: FloatArray,
    q0: Any,
    rotations: FloatArray | None,
    collisions: Collisions,
) -> None:
    """The arm clear of itself and the obstacles along r(s), once a configuration the reach
    check found touches: the branch continued from q0 (a random
    restart's configuration is another branch, which the arm does not jump to) with a redundant
    arm's null space searched for configurations that keep every pair's security distance, as
    the collision damper does while the arm runs
    (:func:`pathctl.robot.reach.reach_clear`). Refused, with the deepest overlap left along the
    path (where, the two bodies, how deep), only when that search leaves a contact."""
    from pathctl.robot.reach import reach_clear

    along = reach_clear(robot, curve(s), q0, collisions, rotations=rotations, tol=1e-6)
    if not len(along.distance) or along.distance.min() >= 0.0:
        return
    k = along.deepest
    where = float(s[along.index[k]])
    touching = int((along.distance < 0.0).sum())
    spare = robot.nv - (3 if rotations is None else 6)
    how = "with its null space searched for a clear one" if spare > 0 else "with no spare joint"
    raise InvalidParameterError(
        f"the path makes {robot.name} touch: at s = {where:.4g} m {along.pair[k]} overlap by"
        f" {-along.distance[k] * 1000:.3g} mm, the deepest of {touching} of {len(along.distance)}"
        f" points in contact (the arm's configuration found by inverse kinematics along the path,"
        f" {how}); move the path or the obstacle, or skip this check with"
        " [collisions] check_path = false"
    )


def nonideal(scenario: Scenario) -> NonIdeal | None:
    """The [nonideal] section's effects, or None when disabled."""
    return scenario.settings.effects


def make_plant(
    scenario: Scenario, robot: Robot, mass_factor: float = 1.0, collisions: Collisions | None = None
) -> Any:
    """The [plant] section's plant for ``robot``, checked against the [nonideal] rate. A plant
    that simulates contact (MuJoCo's) gets the scenario's obstacles and the arm's collision
    geometry (``collisions``, else built here when there are obstacles), checks on or off."""
    settings = scenario.settings
    chosen = settings.plant
    period = 1.0 / settings.nonideal.rate
    if not getattr(chosen.config, "contact", False):  # the plant knows no contact
        return PLANTS.build(chosen, robot, mass_factor, period)
    if collisions is None and settings.obstacles:
        collisions = Collisions(robot, settings.obstacles, settings.collisions, cache_folder())
    return PLANTS.build(chosen, robot, mass_factor, period, collisions)


def run(scenario: Scenario, progress: bool = False) -> Results:
    """Build and simulate; the results' metadata holds the resolved scenario. A sampled run
    ([nonideal] enabled, or a plant other than the controller's own model) steps the follower at
    the [nonideal] rate; the continuous one integrates it. The run starts from the follower's
    reset in :func:`build`."""
    built = build(scenario)
    settings = scenario.settings
    meta = {
        "scenario": scenario.config,
        "scenario_name": scenario.name,
        "frame_variant": settings.cascade.frame.kind,
        "pace": built.pace_report,
        "path_continuity": built.curve.continuity_summary(),
    }
    if not settings.sampled:
        return simulate(built.follower, built.run, built.integrator, progress=progress, meta=meta)
    from pathctl.sim import simulate_sampled

    effects = settings.effects or NonIdeal(rate=settings.nonideal.rate)
    plant = make_plant(scenario, built.robot, effects.mass_factor, built.follower.collisions)
    return simulate_sampled(built.follower, effects, plant, built.run, meta=meta)
