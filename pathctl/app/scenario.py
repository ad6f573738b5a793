"""Scenario files (TOML): reading, ``extends``, overrides, and the :class:`Scenario` they make.

A scenario names a robot, a path, a frame variant, a formulation, a controller with its gains, the
pace, the initial state and the duration. Shipped scenarios live in ``pathctl/app/scenarios``
(found from any working directory); ``extends = "other"`` starts from another scenario and overrides
its keys. Every key is checked against the schema (:mod:`pathctl.app.schema`), which the components'
own configs make: a misspelt section or key is an error that lists the valid ones. Building the
objects of a run is :mod:`pathctl.app.build`.
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from pathctl.app import notebook  # noqa: F401 - registers the Results views in Jupyter
from pathctl.app.schema import SECTIONS, ScenarioConfig, complete, renamed
from pathctl.exceptions import InvalidParameterError, PathctlError, UnknownNameError

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
DEFAULT_SCENARIO = "default"


def scenario_names() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _is_file_ref(value: Any, suffixes: tuple[str, ...]) -> bool:
    """A string naming a file (by its suffix or a folder separator), not a registered name."""
    return isinstance(value, str) and (value.endswith(suffixes) or "/" in value or "\\" in value)


def _resolve(value: str, folder: Path) -> str:
    path = Path(value).expanduser()
    return str(path if path.is_absolute() else (folder / path).resolve())


def resolve_files(cfg: dict[str, Any], folder: Path) -> dict[str, Any]:
    """The file references of a scenario read from ``folder`` made absolute, relative to that
    folder (not to the working directory): ``extends``, ``[robot] name`` when it is a URDF path,
    ``[robot] package_dirs``, ``[path] points`` given as a data file, ``[path] file`` (a G-code
    program), ``[collisions] srdf`` and each obstacle's ``mesh``."""
    if _is_file_ref(cfg.get("extends"), (".toml",)):
        cfg["extends"] = _resolve(cfg["extends"], folder)
    robot = cfg.get("robot")
    if isinstance(robot, dict):
        if _is_file_ref(robot.get("name"), (".urdf", ".xml")):
            robot["name"] = _resolve(robot["name"], folder)
        dirs = robot.get("package_dirs")
        if isinstance(dirs, list):
            robot["package_dirs"] = [_resolve(d, folder) if isinstance(d, str) else d for d in dirs]
    path = cfg.get("path")
    if isinstance(path, dict) and isinstance(path.get("points"), str):
        path["points"] = _resolve(path["points"], folder)
    if isinstance(path, dict) and isinstance(path.get("file"), str):
        path["file"] = _resolve(path["file"], folder)
    collisions = cfg.get("collisions")
    if isinstance(collisions, dict) and isinstance(collisions.get("srdf"), str):
        collisions["srdf"] = _resolve(collisions["srdf"], folder)
    obstacles = cfg.get("obstacles")
    for obstacle in obstacles if isinstance(obstacles, list) else []:  # (else the schema says)
        if isinstance(obstacle, dict) and isinstance(obstacle.get("mesh"), str):
            obstacle["mesh"] = _resolve(obstacle["mesh"], folder)
    return cfg


def _read(ref: str | Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The scenario ``ref`` (a file or a shipped name) with its ``extends`` chain merged in;
    ``seen``: the files already on the chain, which ``ref`` may not be again."""
    path = Path(ref).expanduser()
    if not path.suffix == ".toml" or not path.is_file():
        if str(ref) not in scenario_names():
            if path.suffix == ".toml":
                raise PathctlError(f"no scenario file at {path.resolve()}")
            raise UnknownNameError("scenario", str(ref), scenario_names())
        path = SCENARIO_DIR / f"{ref}.toml"
    here = path.resolve()
    if here in seen:
        chain = " -> ".join(p.name for p in (*seen, here))
        raise PathctlError(
            f"scenario {seen[0].name} extends itself: {chain}; break the cycle by removing one"
            " of these extends"
        )
    try:
        cfg = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise PathctlError(f"{path} is not valid TOML: {exc}") from exc
    except RecursionError:
        raise PathctlError(
            f"{path} nests its arrays or tables too deeply to be a scenario; flatten it"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PathctlError(f"cannot read the scenario {path}: {exc}") from exc
    cfg = resolve_files(renamed(cfg), path.resolve().parent)
    parent = cfg.pop("extends", None)
    if parent is None:
        return cfg
    if not isinstance(parent, str) or not parent:
        raise InvalidParameterError(
            f"{path.name}: extends = {parent!r} must name a shipped scenario or a .toml file"
        )
    base = _read(parent, (*seen, here))
    base.pop("name", None)
    base.pop("description", None)
    return _merge(base, cfg)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` on top of ``base``, section by section. Where ``over`` selects another kind
    (``[path] type``, say), the base's keys that the new kind does not declare are dropped, not
    carried over (a circle's radius does not reach a helix; Kd stays from one law to the next)."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            section = out[key]
            spec = SECTIONS.get(key)
            registry = spec.registry if spec is not None else None
            if registry is not None and registry.selector in value:
                if value[registry.selector] != section.get(registry.selector, registry.default):
                    kept = {s.name for s in spec.fixed()}  # type: ignore[union-attr]
                    if value[registry.selector] in registry:  # keys both kinds declare stay
                        kept |= set(registry[value[registry.selector]].key_names)
                    section = {k: v for k, v in section.items() if k in kept}
            out[key] = _merge(section, value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


class Scenario:
    """A validated scenario configuration: a dict of completed sections (:data:`SECTIONS`)."""

    def __init__(self, config: dict[str, Any], name: str = "scenario") -> None:
        if isinstance(config, dict) and config.get("extends") is not None:
            # a Python dict extends as a file does (its file values relative to the working
            # directory); it had been completed from the defaults, its extends passed over
            over = dict(config)
            parent = over.pop("extends")
            if not isinstance(parent, str) or not parent:
                raise InvalidParameterError(
                    f"extends = {parent!r} must name a shipped scenario or a .toml file"
                )
            base = _read(parent)
            base.pop("name", None)
            base.pop("description", None)
            config = _merge(base, resolve_files(renamed(over), Path.cwd()))
        self.config = complete(config)
        self.name = str(self.config.get("name", name))
        #: the scenario as typed configs, built once (:class:`~pathctl.app.schema.ScenarioConfig`)
        self.settings = ScenarioConfig.from_sections(self.config, self.name)

    def replace(self, **sections: Mapping[str, Any]) -> Scenario:
        """A copy with the keys of ``sections`` changed, values as Python values (numbers as
        numbers): ``scenario.replace(simulation={"duration": 5.0})``; a section that chooses
        another kind drops the keys the new kind does not declare, as an ``extends`` does."""
        over: dict[str, Any] = {}
        for section, values in sections.items():
            if section not in SECTIONS:
                raise UnknownNameError("scenario section", section, list(SECTIONS))
            over[section] = dict(values)
        config = _merge(self.config, resolve_files(renamed(over), Path.cwd()))
        return Scenario(config, self.name)

    @classmethod
    def load(
        cls,
        ref: str | Path = DEFAULT_SCENARIO,
        overrides: list[str] | None = None,
        values: Mapping[str, Mapping[str, Any]] | None = None,
    ) -> Scenario:
        """A shipped scenario by name, or a TOML file, with ``section.key=value`` overrides (the
        command line's text), then ``values`` by section as Python values (numbers as numbers:
        ``values={"simulation": {"duration": 5.0}}``)."""
        cfg = _read(ref)
        over: dict[str, Any] = {}
        for item in overrides or []:
            if "=" not in item:
                raise InvalidParameterError(f"override {item!r} must look like section.key=value")
            key, text = item.split("=", 1)
            parts = key.strip().split(".")
            if len(parts) != 2:
                raise InvalidParameterError(
                    f"override key {key!r} must be section.key with a section among"
                    f" {', '.join(SECTIONS)}"
                )
            over.setdefault(parts[0], {})[parts[1]] = _parse_value(text.strip())
        # a command line's file values are relative to the working directory, as its other
        # paths are; stored absolute, like a scenario's own (relative to its folder)
        for section, given in (values or {}).items():
            if section not in SECTIONS:
                raise UnknownNameError("scenario section", section, list(SECTIONS))
            over.setdefault(section, {}).update(given)
        over = resolve_files(renamed(over), Path.cwd())
        return cls(_merge(cfg, over), Path(str(ref)).stem)

    def _repr_html_(self) -> str:
        """Jupyter's rich display: the sections and their settings (:mod:`pathctl.app.notebook`)."""
        from pathctl.app.notebook import scenario_html

        return scenario_html(self)

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self.config[section]

    def make_robot(self) -> Any:
        """The ``[robot]`` section's :class:`~pathctl.robot.Robot`."""
        from pathctl.app.build import make_robot

        return make_robot(self)

    def make_curve(self) -> Any:
        """The ``[path]`` section's curve."""
        from pathctl.app.build import make_curve

        return make_curve(self)

    def build(self) -> Any:
        """The objects of a run (:class:`pathctl.app.build.Built`), after every check that can be
        made before integrating."""
        from pathctl.app.build import build

        return build(self)

    def follower(self) -> Any:
        """The :class:`~pathctl.control.PathFollower` this scenario describes, reset at its start
        and ready to step (the scenario route to what ``PathFollower(...)`` builds in Python)."""
        return self.build().follower

    def recorder(self, follower: Any, every: int = 1) -> Any:
        """A :class:`~pathctl.sim.LoopRecorder` for one's own loop over ``follower`` (this
        scenario's: :meth:`follower`), whose results file holds the scenario, so that ``pathctl
        view`` and ``plot`` find its robot and path as they do a run's."""
        from pathctl.sim import LoopRecorder

        meta = {"scenario": self.config, "scenario_name": self.name}
        return LoopRecorder(follower, meta, every=every)

    def run(self, progress: bool = False) -> Any:
        """Build and simulate; the results' metadata holds the resolved scenario."""
        from pathctl.app.build import run

        return run(self, progress)


def shortened(duration: float | None) -> dict[str, dict[str, Any]]:
    """The ``values`` of :meth:`Scenario.load` that set a run's duration (s), or none for None."""
    return {} if duration is None else {"simulation": {"duration": float(duration)}}
