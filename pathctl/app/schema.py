"""The scenario schema, composed from the configs the components own.

A scenario file has sections; each section's keys are the settings of one or more configs
(:mod:`pathctl.config`) declared beside the components that use them, and a section with a
registry adds the settings of the kind its selector chooses (``[path] type``, ``[control]
dynamic``, ``[plant] engine``...). Nothing here declares a default or a check of its own, except for
the few keys only the application uses (:class:`StartPosture`, :class:`Switches`). Keys renamed in
this release are still read, with a warning (:data:`RENAMED`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pathctl.config import (
    REQUIRED,
    Choice,
    Config,
    Flag,
    Registry,
    Setting,
    Tagged,
    Text,
    Vector,
    setting,
)
from pathctl.control import DYNAMICS, PACES, FollowerConfig, KinematicConfig
from pathctl.control.assembly import CascadeConfig
from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.files import file_name
from pathctl.frames import FRAMES
from pathctl.paths import PATHS, Placement
from pathctl.robot import RobotConfig, ToolConfig
from pathctl.robot.collision import CollisionConfig
from pathctl.robot.limits import LimitsConfig
from pathctl.robot.obstacles import Obstacle, obstacles_from
from pathctl.sim import PLANTS, IntegratorConfig, NonIdeal, RunConfig


@dataclass(frozen=True)
class StartPosture(Config):
    """The arm's state at t = 0 (the application builds the follower's reset from it)."""

    what = "the start"
    q: list[float] | None = setting(
        None, unit="rad | m", doc="q(0) (default: the neutral configuration)", check=Vector()
    )
    v: list[float] | None = setting(
        None, unit="rad/s | m/s", doc="q̇(0) (default zeros)", check=Vector()
    )
    place: bool = setting(
        False, doc="start on the path: q(0) by inverse kinematics to r(s(0))", check=Flag()
    )


#: The runs ``[simulation] loop`` chooses between.
LOOPS = ("sampled", "continuous")


@dataclass(frozen=True)
class Switches(Config):
    """What the application does around a run."""

    what = "the run"
    enabled: bool = setting(
        False,
        doc="apply the effects below (delay, noise, quantisation, saturation, mass) to the digital"
        " controller's run",
        check=Flag(),
    )
    loop: str = setting(
        "sampled",
        doc='"sampled": the digital controller that would run on the arm (the follower stepped at'
        " [nonideal] rate with the redundancy QP, the collision rows and the limits, the plant"
        ' integrated between samples); "continuous": the paper\'s idealized continuous-time'
        " laws, integrated (no QP: the limits slow the pace only; the paper-* scenarios);"
        " [nonideal] effects and a [plant] other than the model's own are always sampled",
        check=Choice(LOOPS),
    )
    check_reach: bool = setting(
        True, doc="refuse a path that leaves the arm's reach (before running)", check=Flag()
    )


@dataclass(frozen=True)
class Part:
    """The settings of ``config`` that a section holds: ``names``, or all of them."""

    config: type[Config]
    names: tuple[str, ...] | None = None

    def settings(self) -> list[Setting]:
        """The part's settings, in the config's order."""
        chosen = self.names or tuple(self.config.names())
        return [s for s in self.config.settings() if s.name in chosen]


@dataclass(frozen=True)
class Section:
    """One section of a scenario: its fixed keys (``parts``) and, if it has one, the registry whose
    kind its selector key chooses."""

    name: str
    parts: tuple[Part, ...] = ()
    registry: Registry | None = None

    @property
    def where(self) -> str:
        """The section as a scenario file writes it, ``[name]``, for error messages."""
        return f"[{self.name}]"

    def selector(self) -> Setting | None:
        """The selector key as a setting (its default is the registry's)."""
        r = self.registry
        if r is None:
            return None
        doc = f"the {r.what}: " + ", ".join(f'"{n}"' for n in r.names())
        return Setting(r.selector, r.default, "-", doc, Text())

    def fixed(self) -> list[Setting]:
        """The keys every scenario's section has, whatever kind it chooses."""
        own = [s for p in self.parts for s in p.settings()]
        sel = self.selector()
        return ([sel] if sel else []) + own

    def complete(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """``given`` checked and completed with defaults; a key that is not a setting of the
        section (or of its chosen kind) is refused with the valid ones."""
        where = self.where
        kind = None
        if self.registry is not None:
            kind = self.registry[given.get(self.registry.selector, self.registry.default)]
        fixed = [s.name for s in self.fixed()]
        own = kind.key_names if kind else []
        for key, value in given.items():
            if key in fixed or key in own:
                continue
            if kind is not None and value is None:  # a completed config of an older pathctl
                continue
            label = f"key of {where}"
            if kind is not None:
                label += f" for {self.registry.selector} = {kind.name!r}"  # type: ignore[union-attr]
                others = [k.name for k in self.registry if key in k.key_names]  # type: ignore[union-attr]
                if others:
                    raise InvalidParameterError(
                        f"{where} {key} is a setting of {self.registry.selector} ="  # type: ignore[union-attr]
                        f" {others[0]!r}, not of {kind.name!r}; valid here: {', '.join(fixed + own)}"
                    )
            raise UnknownNameError(label, key, fixed + own)
        out: dict[str, Any] = {}
        if kind is not None:
            out[self.registry.selector] = kind.name  # type: ignore[union-attr]
        for part in self.parts:
            names = [s.name for s in part.settings()]
            config = part.config.from_mapping({k: given[k] for k in names if k in given}, where)
            out.update({k: getattr(config, k) for k in names})
        if kind is not None:
            values = {k: given[k] for k in own if k in given and given[k] is not None}
            out.update(kind.config.from_mapping(values, where).as_dict())
        return out


_FOLLOWER_START = Part(FollowerConfig, ("start", "window"))
_FOLLOWER_CHECKS = Part(FollowerConfig, ("margin_start", "mu_start"))
_FOLLOWER_GUARD = Part(FollowerConfig, ("guard_margin", "guard_stop"))
_FOLLOWER_HOLD = Part(FollowerConfig, ("predict",))

#: The sections of a scenario, in the order the reference lists them.
SECTIONS: dict[str, Section] = {
    s.name: s
    for s in (
        Section("robot", (Part(RobotConfig),)),
        Section("tool", (Part(ToolConfig),)),
        Section("path", (Part(Placement),), PATHS),
        Section("frame", (), FRAMES),
        Section("control", (Part(KinematicConfig),), DYNAMICS),
        Section("pace", (), PACES),
        Section("initial", (Part(StartPosture), _FOLLOWER_START)),
        Section(
            "nonideal",
            (Part(Switches, ("enabled",)), Part(NonIdeal), _FOLLOWER_HOLD, _FOLLOWER_GUARD),
        ),
        Section("limits", (Part(LimitsConfig),)),
        Section("collisions", (Part(CollisionConfig),)),
        Section("plant", (), PLANTS),
        Section(
            "simulation",
            (
                Part(RunConfig),
                Part(IntegratorConfig),
                _FOLLOWER_CHECKS,
                Part(Switches, ("check_reach", "loop")),
            ),
        ),
    )
}
#: The top-level keys of a scenario.
TOP_LEVEL = ("name", "description", "extends")
#: The scenario's lists of tables (``[[obstacles]]``): each entry an
#: :class:`~pathctl.robot.obstacles.Obstacle`.
LISTS = ("obstacles",)

#: Keys renamed in this release, (section, old) -> (section, new): read with a warning.
RENAMED: dict[tuple[str, str], tuple[str, str]] = {
    ("initial", "s"): ("initial", "start"),
    ("initial", "qdot"): ("initial", "v"),
    ("nonideal", "noise_qdot"): ("nonideal", "noise_v"),
    ("nonideal", "substeps"): ("plant", "substeps"),
    ("plant", "damping"): ("plant", "joint_damping"),
}


class RenamedKeyWarning(FutureWarning):
    """A scenario used a key under its old name; it still works in this release."""


def renamed(cfg: dict[str, Any]) -> dict[str, Any]:
    """``cfg`` with the keys of :data:`RENAMED` moved to their new names (a warning for each)."""
    for (section, old), (to_section, new) in RENAMED.items():
        table = cfg.get(section)
        if not isinstance(table, dict) or old not in table:
            continue
        value = table.pop(old)
        target = cfg.setdefault(to_section, {})
        if new in target and target[new] != value:
            raise InvalidParameterError(
                f"[{section}] {old} is the old name of [{to_section}] {new}: give only the new one"
            )
        target[new] = value
        warnings.warn(
            f"[{section}] {old} is now [{to_section}] {new}; the old name is read until the next"
            " release",
            RenamedKeyWarning,
            stacklevel=3,
        )
    return cfg


def complete(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """A whole scenario checked and completed: top-level texts, then every section."""
    cfg = renamed({k: dict(v) if isinstance(v, dict) else v for k, v in cfg.items()})
    out: dict[str, Any] = {}
    for key, value in cfg.items():
        if key in LISTS:
            out[key] = [o.as_dict() for o in obstacles_from(value)]
        elif key in TOP_LEVEL:
            if not (isinstance(value, str) and value):
                raise InvalidParameterError(f"{key} = {value!r} is not a non-empty text")
            out[key] = file_name(value, key) if key == "name" else value
        elif key not in SECTIONS:
            raise UnknownNameError("scenario section", key, [*TOP_LEVEL, *LISTS, *SECTIONS])
        elif not isinstance(value, dict):
            raise InvalidParameterError(f"scenario section [{key}] must be a table")
    for name, section in SECTIONS.items():
        out[name] = section.complete(cfg.get(name, {}))
    out.setdefault("obstacles", [])
    return out


def of(values: Mapping[str, Any], config: type[Config]) -> Any:
    """The ``config`` made from the keys of a completed section that are its settings."""
    names = config.names()
    return config(**{k: v for k, v in values.items() if k in names and v is not REQUIRED})


def _tagged(registry: Registry, section: Mapping[str, Any]) -> Tagged:
    """The kind a completed section's selector chooses, with its config."""
    kind = registry[section[registry.selector]]
    return Tagged(kind.name, of(section, kind.config))


@dataclass(frozen=True)
class ScenarioConfig:
    """A whole scenario as the configs of its parts, built once from its completed sections
    (:func:`complete`): what :func:`pathctl.app.build.build` reads, attribute by attribute.

    ``cascade`` is the follower's whole config (:class:`~pathctl.control.assembly.CascadeConfig`:
    ``[frame]``, ``[control]``, ``[pace]``, ``[limits]`` and the follower's start rule and
    guard); its frame covers the run's duration. ``effects`` is the ``[nonideal]`` section's
    :class:`~pathctl.sim.NonIdeal` when enabled, else None (``nonideal`` always: its ``rate`` is
    the control period a plant is checked against).
    """

    name: str
    robot: RobotConfig
    tool: ToolConfig
    path: Tagged
    placement: Placement
    cascade: CascadeConfig
    posture: StartPosture
    nonideal: NonIdeal
    effects: NonIdeal | None
    collisions: CollisionConfig
    obstacles: tuple[Obstacle, ...]
    plant: Tagged
    run: RunConfig
    integrator: IntegratorConfig
    check_reach: bool

    loop: str

    @property
    def sampled(self) -> bool:
        """Whether the run is stepped: the digital controller (``[simulation] loop``), which
        effects and any plant but the model's own need."""
        return self.loop == "sampled"

    @classmethod
    def from_sections(cls, config: Mapping[str, Any], name: str) -> ScenarioConfig:
        """The typed config of a completed scenario (:func:`complete`)."""
        ini, sim, noisy = config["initial"], config["simulation"], config["nonideal"]
        run = of(sim, RunConfig)
        enabled = bool(noisy["enabled"])
        follower = of({**ini, **sim, **noisy}, FollowerConfig).replace(horizon=run.duration)
        switches = of(sim, Switches)
        loop = str(switches.loop)
        plant = _tagged(PLANTS, config["plant"])
        if enabled or plant.kind != PLANTS.default:  # effects and another plant are sampled
            loop = "sampled"
        if loop == "continuous":  # the guard acts in stepped loops only
            follower = follower.replace(guard_margin=0.0, guard_stop=0.0)
        limits = of(config["limits"], LimitsConfig)
        cascade = CascadeConfig(
            frame=_tagged(FRAMES, config["frame"]),
            kinematic=of(config["control"], KinematicConfig),
            dynamic=_tagged(DYNAMICS, config["control"]),
            pace=_tagged(PACES, config["pace"]),
            follower=follower,
            limits=limits,
        )
        effects = of(noisy, NonIdeal)
        return cls(
            name=name,
            robot=of(config["robot"], RobotConfig),
            tool=of(config["tool"], ToolConfig),
            path=_tagged(PATHS, config["path"]),
            placement=of(config["path"], Placement),
            cascade=cascade,
            posture=of(ini, StartPosture),
            nonideal=effects,
            effects=effects if enabled else None,
            collisions=of(config["collisions"], CollisionConfig),
            obstacles=tuple(obstacles_from(config.get("obstacles", []))),
            plant=plant,
            run=run,
            integrator=of(sim, IntegratorConfig),
            check_reach=bool(switches.check_reach),
            loop=loop,
        )
