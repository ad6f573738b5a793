"""The settings of a :class:`~pathctl.control.PathFollower` of its own (:class:`FollowerConfig`:
the start rule and its window, the start's checks, the frame's horizon, the singularity guard),
and the keyword form the last release took them in (:func:`read_deprecated`)."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pathctl.config import (
    FINITE,
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Config,
    Flag,
    Number,
    SettingError,
    Vector,
    either,
    setting,
)
from pathctl.control.dynamic import DYNAMICS
from pathctl.control.kinematic_config import KinematicConfig
from pathctl.control.start import START_RULES
from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.frames import FRAMES


@dataclass(frozen=True)
class FollowerConfig(Config):
    """The follower's own settings: its start rule and checks, and the singularity guard."""

    what = "the path follower"
    start: Any = setting(
        "projection",
        unit="m",
        doc='s(0): "projection" (the orthogonal projection nearest the window\'s start),'
        ' "nearest" (the nearest point of the window) or a number',
        check=either(FINITE, Choice(START_RULES)),
    )
    window: list[float] | None = setting(
        None,
        unit="m",
        doc="(s_lo, s_hi) where the start rule searches (default: the path's bounded domain, or"
        " 5 m from its start)",
        check=Vector(2, increasing=True),
    )
    margin_start: float = setting(
        1e-3, doc="refuse a start whose singularity margin is under this", check=NONNEGATIVE
    )
    mu_start: float = setting(
        1e-6, unit="SI", doc="refuse a start whose manipulability is under this", check=NONNEGATIVE
    )
    horizon: float = setting(
        60.0, unit="s", doc="seconds of pace that a frame built by name covers", check=POSITIVE
    )
    guard_margin: float = setting(
        0.0, doc="slow the pace below this singularity margin (0: no guard)", check=NONNEGATIVE
    )
    runaway: float = setting(
        20.0,
        doc="the loop has diverged when |ṡ| exceeds this many times the pace's top speed over"
        " the horizon (at least 0.05 m/s): the follower raises DivergedError",
        check=Number(1.0, None, open_lo=True),
    )
    predict: bool = setting(
        True,
        doc="evaluate a step's command at the middle of the period it is held over (the state"
        " predicted half a period ahead: pathctl.control.hold); false: at the measured state",
        check=Flag(),
    )
    guard_stop: float = setting(
        0.0, doc="margin at which the guarded pace stops", check=NONNEGATIVE
    )

    def validate(self) -> None:
        """Checks that span settings: the guard margin against the start margin."""
        if self.guard_margin and not self.guard_margin > self.guard_stop:
            raise SettingError(
                f"{{where}}guard_margin = {self.guard_margin!r} must exceed guard_stop ="
                f" {self.guard_stop!r} (the guard slows the pace between the two; 0: no guard)"
            )


def from_keywords(
    settings: Mapping[str, Any], dynamic: Any
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """The settings once given to ``PathFollower(**settings)``, split into the follower's, the
    kinematic law's and the dynamic law's (deprecated in 0.9: give the configs), with a
    :class:`DeprecationWarning`."""
    law = DYNAMICS[dynamic].config if isinstance(dynamic, str) else None
    configs: list[type[Config]] = [FollowerConfig, KinematicConfig, *([law] if law else [])]
    parts: list[dict[str, Any]] = [{}, {}, {}]
    for key, value in settings.items():
        for part, config in zip(parts, configs, strict=False):
            if key in config.names():
                part[key] = value
                break
        else:
            valid = [n for config in configs for n in config.names()]
            raise UnknownNameError("setting", key, valid)
    warnings.warn(
        "PathFollower(**settings) is deprecated: give config=FollowerConfig(...),"
        " kinematic=KinematicConfig(...) and dynamic=DYNAMICS.choose(name, ...) (read until the"
        " next release)",
        DeprecationWarning,
        stacklevel=4,
    )
    return parts[0], parts[1], parts[2]


def read_deprecated(
    deprecated: dict[str, Any], config: Any, kinematic: Any, dynamic: Any, frame: Any
) -> tuple[Any, Any, Any, Any]:
    """(config, kinematic, dynamic, frame) of a ``PathFollower`` given the last release's
    keywords (``**settings`` and ``frame_options``), each with a :class:`DeprecationWarning`."""
    options = deprecated.pop("frame_options", None)
    if deprecated:
        own, kin, law = from_keywords(deprecated, dynamic)
        config = (config or FollowerConfig()).replace(**own)
        kinematic = (kinematic or KinematicConfig()).replace(**kin)
        if isinstance(dynamic, str) and law:
            dynamic = DYNAMICS.choose(dynamic, **law)
    if options is not None:
        warnings.warn(
            "PathFollower(frame_options=...) is deprecated: give frame=FRAMES.choose(name,"
            " ...) (read until the next release)",
            DeprecationWarning,
            stacklevel=3,
        )
        if not isinstance(frame, str):
            raise InvalidParameterError("frame_options go with a frame variant's name")
        frame = FRAMES.choose(frame, **options)
    return config, kinematic, dynamic, frame
