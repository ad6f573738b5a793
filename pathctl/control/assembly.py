"""A whole cascade from one config: :class:`CascadeConfig` and :func:`assemble`, which
:meth:`PathFollower.from_config <pathctl.control.PathFollower.from_config>` runs.

The config composes the configs of the parts, each owned by its component: the frame variant
(:data:`~pathctl.frames.FRAMES`), the kinematic law (:class:`~pathctl.control.KinematicConfig`),
the dynamic law (:data:`~pathctl.control.DYNAMICS`), the pace (:data:`~pathctl.control.PACES`),
the follower's start rule and guard (:class:`~pathctl.control.FollowerConfig`) and the arm's limits
(:class:`~pathctl.robot.limits.LimitsConfig`). A registry's part is a
:class:`~pathctl.config.Tagged` choice (its kind's name and config): give a name, a config whose
class one kind alone uses, or ``REGISTRY.choose(name, ...)``::

    config = CascadeConfig(
        frame="bishop-sf-init",
        kinematic=KinematicConfig(Kk=1.0),
        pace=PACES.choose("trapezoid", v_max=0.2, a_max=0.5),
    )
    follower = PathFollower.from_config(robot, path, config, q0=q0)

A scenario file's sections make the same config (:mod:`pathctl.app.schema`), so a Python user and
a scenario user get the same follower, built in the same order by the same code.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from pathctl.config import Config, Registry, Tagged
from pathctl.control.dynamic import DYNAMICS
from pathctl.control.follower_config import FollowerConfig
from pathctl.control.kinematic_config import KinematicConfig
from pathctl.control.paces import PACES
from pathctl.control.start import check_start_limits, frame_span, search_window, start_arc_length
from pathctl.exceptions import InvalidParameterError
from pathctl.frames import FRAMES, Frame, make_frame
from pathctl.paths import Curve
from pathctl.robot import Robot
from pathctl.robot.limits import LimitsConfig

if TYPE_CHECKING:
    from pathctl.control.follower import PathFollower

#: Builds the frame of a run from (the chosen variant, the start s0 in m, the s-range its table
#: covers): :func:`~pathctl.frames.make_frame` on the path, or a cache of its results.
FrameSource = Callable[[Tagged, float, tuple[float, float]], Frame]


def _chosen(registry: Registry) -> Callable[[], Tagged]:
    return lambda: registry.choose(registry.default)


@dataclass(frozen=True)
class CascadeConfig:
    """Everything that configures a :class:`~pathctl.control.PathFollower`, one config per part
    (the module's docstring). ``limits`` None: the loop ignores the arm's limits."""

    frame: Tagged = field(default_factory=_chosen(FRAMES))
    kinematic: KinematicConfig = field(default_factory=KinematicConfig)
    dynamic: Tagged = field(default_factory=_chosen(DYNAMICS))
    pace: Tagged = field(default_factory=_chosen(PACES))
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    limits: LimitsConfig | None = field(default_factory=LimitsConfig)

    def __post_init__(self) -> None:
        for name, registry in (("frame", FRAMES), ("dynamic", DYNAMICS), ("pace", PACES)):
            value: Any = getattr(self, name)
            if not isinstance(value, (str, Config, Tagged)):
                raise InvalidParameterError(
                    f"{name} must be a {registry.what}'s name, its config or"
                    f" {name.upper()}.choose(...), got {type(value).__name__}"
                )
            object.__setattr__(self, name, registry.choose(value))
        for name, kind in (("kinematic", KinematicConfig), ("follower", FollowerConfig)):
            if not isinstance(getattr(self, name), kind):
                raise InvalidParameterError(
                    f"{name} must be a {kind.__name__}, got {type(getattr(self, name)).__name__}"
                )
        if self.limits is not None and not isinstance(self.limits, LimitsConfig):
            raise InvalidParameterError(
                f"limits must be a LimitsConfig or None, got {type(self.limits).__name__}"
            )


def assemble(
    cls: type[PathFollower],
    robot: Robot,
    path: Curve,
    config: CascadeConfig | None = None,
    *,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    collisions: Any = None,
    frames: FrameSource | None = None,
) -> PathFollower:
    """The follower of ``config`` on ``robot`` and ``path``, reset at (q0, v0): see
    :meth:`PathFollower.from_config <pathctl.control.PathFollower.from_config>`.

    The order is the one the parts depend on: the start configuration (inside the joint limits),
    the start s by the start rule, the pace from s (a time-optimal pace needs it), the frame
    initialised at s over the pace's span for ``horizon`` seconds, the dynamic law at q0 (``Kd =
    "auto"`` reads M(q0)), then the follower, reset once.
    """
    config = CascadeConfig() if config is None else config
    if not isinstance(config, CascadeConfig):
        raise InvalidParameterError(f"config must be a CascadeConfig, got {type(config).__name__}")
    start = robot.normalize(robot.default_start(collisions) if q0 is None else q0)
    check_start_limits(robot, start)
    own = config.follower
    window = search_window(path, own.window)
    s0 = start_arc_length(path, robot.position(start), own.start, window)
    pace, report = PACES.build(config.pace, robot, path, s0, start)
    span = frame_span(path, s0, pace, own.horizon)
    if frames is None:
        frame = make_frame(config.frame, path, s0=s0, span=span)
    else:
        frame = frames(config.frame, s0, span)
    dynamic, a0 = DYNAMICS.build(config.dynamic, robot, start)
    follower = cls(
        robot,
        path,
        frame,
        pace=pace,
        dynamic=dynamic,
        config=own.replace(start=s0, window=list(window)),
        kinematic=config.kinematic,
        limits=config.limits,
        collisions=collisions,
        q0=start,
        a0=a0,
    )
    follower.pace_report = dict(report)
    return follower.reset(start, v0)
