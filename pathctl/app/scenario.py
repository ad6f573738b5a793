"""Scenario files (TOML) -> robot, path, frame, controllers, initial state and simulation settings.

A scenario names a robot, a path, a frame variant, a formulation, a controller with its gains, the
pace, the initial state and the duration. Shipped scenarios live in ``pathctl/scenarios`` (found
from any working directory); ``extends = "other"`` starts from another scenario and overrides its
keys. Every key is checked: a misspelt section or key is an error that lists the valid ones. All
checks that can be made before integrating are made in :meth:`Scenario.build`: names, gains, the
start's distance to the orthogonal singularity, the Jacobian at the start, and the reach of the
path over the run.
"""

from __future__ import annotations

import copy
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from pathctl.app import kinds  # noqa: F401  (registers the shipped kinds)
from pathctl.app.registry import DYNAMICS, FRAMES, PACES, PATHS, REGISTRIES, Key
from pathctl.app.types import (
    FINITE,
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Flag,
    Gain,
    Number,
    Text,
    Texts,
    Vector,
    check_key,
    either,
)
from pathctl.control import PathFollower, frame_span
from pathctl.control.follower import check_start_limits, search_window, start_arc_length
from pathctl.exceptions import InvalidParameterError, PathctlError, UnknownNameError
from pathctl.frames import Frame
from pathctl.paths import Curve, Shifted
from pathctl.robot import Robot
from pathctl.sim import Results, simulate

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
DEFAULT_SCENARIO = "default"

#: The sections of a scenario and their fixed keys. Sections with a registry ([path], [frame],
#: [pace], [control]) add the keys of the kind they select (:mod:`pathctl.app.registry`).
SECTIONS: dict[str, tuple[Key, ...]] = {
    "robot": (
        Key(
            "name",
            "rtr",
            "-",
            "a shipped robot, an example-robot-data name, or a URDF path",
            check=Text(),
        ),
        Key(
            "frame", None, "-", "the guidance frame (default: the model's last frame)", check=Text()
        ),
        Key("lock", None, "-", "joints locked at q_lock (removed from the model)", check=Texts()),
        Key("q_lock", None, "rad | m", "the locked joints' positions", check=Vector()),
        Key(
            "package_dirs",
            None,
            "-",
            "folders searched for package:// meshes (before the defaults)",
            check=Texts(),
        ),
    ),
    "path": (
        Key("type", "helix", "-", "the path's kind", check=Text()),
        Key("offset", None, "m", "translate the path by this vector", check=Vector(3)),
    ),
    "frame": (
        Key("variant", "bishop-sf-init", "-", "the local frame along the path", check=Text()),
    ),
    "control": (
        Key(
            "formulation",
            "off-path",
            "-",
            '"off-path", "on-path" or "non-orthogonal"',
            check=Choice(("off-path", "on-path", "non-orthogonal")),
        ),
        Key(
            "Kk", 0.5, "1/s", "kinematic gain of eq. (41): scalar, diagonal or 3 x 3", check=Gain()
        ),
        Key("dynamic", "computed-torque", "-", "the dynamic law", check=Text()),
        Key(
            "q_rest",
            None,
            "rad | m",
            "rest posture kept in the null space (default q(0))",
            check=Vector(),
        ),
        Key("k_null", 1.0, "1/s", "null-space gain of the rest posture", check=NONNEGATIVE),
        Key(
            "k_limits",
            0.0,
            "rad²/s | m²/s",
            "null-space gain of the joint-limit barrier (0: off)",
            check=NONNEGATIVE,
        ),
        Key("mu0", 1e-3, "SI", "manipulability below which J⁺ is damped", check=POSITIVE),
        Key("lambda_max", 0.05, "SI", "the largest damping λ", check=NONNEGATIVE),
        Key(
            "tool_rotation",
            None,
            "rad",
            'pose task: tool rotation relative to the frame, or "initial"',
            check=either(Vector(3), Choice(("initial",))),
        ),
        Key("Ko", 1.0, "1/s", "pose task: orientation gain", check=POSITIVE),
        Key(
            "ks",
            1.0,
            "1/s",
            "non-orthogonal formulation: gain of d1 in the law for ṡ",
            check=NONNEGATIVE,
        ),
    ),
    "pace": (Key("type", "constant", "-", "the pace profile s_d(t)", check=Text()),),
    "initial": (
        Key("q", None, "rad | m", "q(0) (default: the neutral configuration)", check=Vector()),
        Key("qdot", None, "rad/s | m/s", "q̇(0) (default zeros)", check=Vector()),
        Key(
            "s",
            "projection",
            "m",
            's(0): "projection", "nearest" or a number',
            check=either(FINITE, Choice(("projection", "nearest"))),
        ),
        Key(
            "window",
            [0.0, 5.0],
            "m",
            "where the start rule searches s(0)",
            check=Vector(2, increasing=True),
        ),
        Key(
            "place",
            False,
            "-",
            "start on the path: q(0) by inverse kinematics to r(s(0))",
            check=Flag(),
        ),
    ),
    "nonideal": (
        Key(
            "enabled",
            False,
            "-",
            "run the digital controller (sampled) instead of the continuous one",
            check=Flag(),
        ),
        Key("rate", 1000.0, "Hz", "control rate", check=POSITIVE),
        Key(
            "delay",
            0,
            "samples",
            "delay between measurement and actuation",
            check=Number(0, integer=True),
        ),
        Key("noise_q", 0.0, "rad | m", "std of the position noise", check=NONNEGATIVE),
        Key("noise_qdot", 0.0, "rad/s | m/s", "std of the velocity noise", check=NONNEGATIVE),
        Key("encoder", 0.0, "rad | m", "position quantum (0: none)", check=NONNEGATIVE),
        Key(
            "torque_limit",
            None,
            "N·m | N",
            'saturation: per joint, a fraction of the URDF\'s, or "urdf"',
            check=either(POSITIVE, Vector(), Choice(("urdf",))),
        ),
        Key(
            "mass_factor",
            1.0,
            "-",
            "the plant's inertial parameters = factor x the model's",
            check=POSITIVE,
        ),
        Key(
            "substeps",
            2,
            "-",
            "RK4 steps of the plant per control period",
            check=Number(1, integer=True),
        ),
        Key(
            "guard_margin",
            0.0,
            "-",
            "slow the pace below this margin (0: no guard)",
            check=NONNEGATIVE,
        ),
        Key("guard_stop", 0.0, "-", "margin at which the pace stops", check=NONNEGATIVE),
        Key("seed", 0, "-", "random seed of the noise", check=Number(0, integer=True)),
    ),
    "plant": (
        Key(
            "engine",
            "pinocchio",
            "-",
            '"pinocchio" (the controller\'s own model) or "mujoco" (an independent engine)',
            check=Choice(("pinocchio", "mujoco")),
        ),
        Key(
            "timestep",
            1e-3,
            "s",
            "MuJoCo's timestep (a divisor of the control period)",
            check=POSITIVE,
        ),
        Key(
            "integrator",
            "RK4",
            "-",
            'MuJoCo\'s integrator: "RK4", "implicitfast" or "Euler"',
            check=Choice(("RK4", "implicitfast", "Euler")),
        ),
        Key(
            "damping",
            None,
            "N·m·s/rad | N·s/m",
            "MuJoCo joint damping: one value or one per joint (default: the URDF's <dynamics>)",
            check=either(NONNEGATIVE, Vector()),
        ),
        Key(
            "frictionloss",
            None,
            "N·m | N",
            "MuJoCo joint friction loss: one value or one per joint (default: the URDF's)",
            check=either(NONNEGATIVE, Vector()),
        ),
        Key(
            "armature",
            None,
            "kg·m² | kg",
            "MuJoCo joint armature: one value or one per joint (default: the URDF's, 0)",
            check=either(NONNEGATIVE, Vector()),
        ),
    ),
    "simulation": (
        Key("duration", 30.0, "s", "simulated time", check=POSITIVE),
        Key(
            "rtol",
            1e-9,
            "-",
            "relative tolerance of the integrator",
            check=Number(0, 1, open_lo=True, open_hi=True),
        ),
        Key("atol", 1e-11, "SI", "absolute tolerance of the integrator", check=POSITIVE),
        Key(
            "method",
            "DOP853",
            "-",
            "DOP853, RK45, Radau or LSODA (an explicit one moves to LSODA when the loop is stiff)",
            check=Choice(("DOP853", "RK45", "Radau", "LSODA")),
        ),
        Key("output_rate", 100.0, "Hz", "recording rate", check=POSITIVE),
        Key("margin_stop", 1e-9, "-", "stop when the margin falls under this", check=NONNEGATIVE),
        Key(
            "mu_stop",
            1e-6,
            "SI",
            "stop when the manipulability falls under this",
            check=NONNEGATIVE,
        ),
        Key(
            "margin_start",
            1e-3,
            "-",
            "refuse a start whose margin is under this",
            check=NONNEGATIVE,
        ),
        Key(
            "check_reach",
            True,
            "-",
            "refuse a path that leaves the arm's reach (before running)",
            check=Flag(),
        ),
        Key(
            "max_wall",
            None,
            "s",
            "stop the run after this much wall time (default: no limit)",
            check=POSITIVE,
        ),
        Key(
            "joint_limits",
            "flag",
            "-",
            '"flag": report joints that leave their limits in the summary; "stop": end the run there',
            check=Choice(("flag", "stop")),
        ),
    ),
}
#: Section -> its fixed keys by name.
SCHEMA: dict[str, dict[str, Key]] = {s: {k.name: k for k in keys} for s, keys in SECTIONS.items()}
TOP_LEVEL = ("name", "description", "extends")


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
    ``[robot] package_dirs``, and ``[path] points`` given as a data file."""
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
    return cfg


def _read(ref: str | Path, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    path = Path(ref).expanduser()
    if not path.suffix == ".toml" or not path.is_file():
        if str(ref) not in scenario_names():
            if path.suffix == ".toml":
                raise PathctlError(f"no scenario file at {path.resolve()}")
            raise UnknownNameError("scenario", str(ref), scenario_names())
        path = SCENARIO_DIR / f"{ref}.toml"
    try:
        cfg = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise PathctlError(f"{path} is not valid TOML: {exc}") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise PathctlError(f"cannot read the scenario {path}: {exc}") from exc
    cfg = resolve_files(cfg, path.resolve().parent)
    parent = cfg.pop("extends", None)
    if parent is None:
        return cfg
    if parent in seen:
        raise PathctlError(f"scenario {path.stem!r} extends itself through {' -> '.join(seen)}")
    base = _read(parent, (*seen, path.stem))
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
            registry = REGISTRIES.get(key)
            if registry is not None and registry.selector in value:
                default = SCHEMA[key][registry.selector].default
                if value[registry.selector] != section.get(registry.selector, default):
                    kept = set(SCHEMA[key])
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
    settings: dict[str, Any]
    pace_report: dict[str, Any]


class Scenario:
    """A validated scenario configuration (a dict of sections, see :data:`SCHEMA`)."""

    def __init__(self, config: dict[str, Any], name: str = "scenario") -> None:
        self.config = self._complete(config)
        self.name = str(self.config.get("name", name))

    @classmethod
    def load(
        cls, ref: str | Path = DEFAULT_SCENARIO, overrides: list[str] | None = None
    ) -> Scenario:
        """A shipped scenario by name, or a TOML file, with ``section.key=value`` overrides."""
        cfg = _read(ref)
        over: dict[str, Any] = {}
        for item in overrides or []:
            if "=" not in item:
                raise InvalidParameterError(f"override {item!r} must look like section.key=value")
            key, text = item.split("=", 1)
            parts = key.strip().split(".")
            if len(parts) != 2:
                raise InvalidParameterError(
                    f"override key {key!r} must be section.key with a section among {', '.join(SCHEMA)}"
                )
            over.setdefault(parts[0], {})[parts[1]] = _parse_value(text.strip())
        return cls(_merge(cfg, over), Path(str(ref)).stem)

    @staticmethod
    def _complete(cfg: dict[str, Any]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in cfg.items():
            if key in TOP_LEVEL:
                check_key(key, value, Text())
                out[key] = value
            elif key not in SCHEMA:
                raise UnknownNameError("scenario section", key, [*TOP_LEVEL, *SCHEMA])
            elif not isinstance(value, dict):
                raise InvalidParameterError(f"scenario section [{key}] must be a table")
        for section, keys in SCHEMA.items():
            given = cfg.get(section, {})
            registry = REGISTRIES.get(section)
            if registry is not None:
                out[section] = registry.check(given, keys)
                continue
            for key in given:
                if key not in keys:
                    raise UnknownNameError(f"key of [{section}]", key, list(keys))
            out[section] = {**{k: v.default for k, v in keys.items()}, **given}
            for key, value in given.items():
                check_key(f"[{section}] {key}", value, keys[key].check)
        return out

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self.config[section]

    # -- building ---------------------------------------------------------------------------

    def make_robot(self) -> Robot:
        c = self["robot"]
        kwargs: dict[str, Any] = {}
        if c["lock"] is not None:
            kwargs["lock"] = list(c["lock"])
        if c["q_lock"] is not None:
            kwargs["q_lock"] = c["q_lock"]
        if c["package_dirs"] is not None:
            if Robot.is_example_robot_data(c["name"]):
                raise InvalidParameterError(
                    "[robot] package_dirs applies to a URDF path; example-robot-data robots by"
                    " name find their meshes themselves"
                )
            kwargs["package_dirs"] = list(c["package_dirs"])
        return Robot.load(c["name"], c["frame"], **kwargs)

    def make_curve(self) -> Curve:
        c = self["path"]
        curve = PATHS[c["type"]].build(c)
        return Shifted(curve, c["offset"]) if c["offset"] is not None else curve

    def build(self) -> Built:
        """Objects for the run, after every check that can be made before integrating; the
        follower is reset at the scenario's start."""
        robot = self.make_robot()
        curve = self.make_curve()
        ini, sim, ctl = self["initial"], self["simulation"], self["control"]
        q0 = robot.normalize(ini["q"] if ini["q"] is not None else robot.neutral())
        qdot0 = robot.check_v(
            ini["qdot"] if ini["qdot"] is not None else np.zeros(robot.nv), "qdot0"
        )
        if ini["place"]:  # start on the path: inverse kinematics from q0 to r(s0), s0 a number
            if isinstance(ini["s"], str):
                raise InvalidParameterError("[initial] place = true needs a numeric [initial] s")
            from pathctl.control.toppra_pace import path_ik

            q0 = path_ik(robot, curve, np.array([float(ini["s"])]), q0)[0]
        check_start_limits(robot, q0)
        window = search_window(curve, ini["window"])
        if isinstance(ini["s"], str) and ini["s"] not in ("projection", "nearest"):
            raise InvalidParameterError(
                f'[initial] s must be a number (m), "projection" or "nearest", got {ini["s"]!r}'
            )
        s0 = start_arc_length(curve, robot.position(q0), ini["s"], window)
        pc = self["pace"]
        pace, pace_report = PACES[pc["type"]].build(pc, robot, curve, s0, q0)
        duration = float(sim["duration"])
        fc = self["frame"]
        frame = FRAMES[fc["variant"]].build(fc, curve, s0, frame_span(curve, s0, pace, duration))
        tool = ctl["tool_rotation"]
        if isinstance(tool, str):
            if tool != "initial":
                raise InvalidParameterError(
                    f'[control] tool_rotation must be "initial" (keep the tool\'s start orientation'
                    f" relative to the path frame) or a rotation vector [rx, ry, rz] in rad, got {tool!r}"
                )
            if robot.nv < 6:
                tool = [0.0, 0.0, 0.0]  # refused below with the pose task's own message
            else:
                tool = frame.at(s0).S.T @ robot.placement(q0).rotation
        dynamic, a0 = DYNAMICS[ctl["dynamic"]].build(ctl, robot, q0)
        guard = self["nonideal"] if self["nonideal"]["enabled"] else {}
        follower = PathFollower(
            robot,
            curve,
            frame,
            pace=pace,
            formulation=ctl["formulation"],
            Kk=ctl["Kk"],
            dynamic=dynamic,
            q0=q0,
            start=s0,
            window=window,
            a0=a0,
            margin_start=float(sim["margin_start"]),
            mu_start=float(sim["mu_stop"]),
            guard_margin=float(guard.get("guard_margin", 0.0)),
            guard_stop=float(guard.get("guard_stop", 0.0)),
            q_rest=ctl["q_rest"] if ctl["q_rest"] is not None else (q0 if robot.nv > 3 else None),
            k_null=ctl["k_null"],
            k_limits=float(ctl["k_limits"]),
            mu0=ctl["mu0"],
            lambda_max=ctl["lambda_max"],
            tool_rotation=tool,
            Ko=float(ctl["Ko"]),
            ks=float(ctl["ks"]),
        )
        follower.reset(q0, qdot0)  # refuses a start at a kinematic or orthogonal singularity
        follower.check_run(duration)  # refuses a pace that leaves an open path
        if sim["check_reach"]:
            self._check_reach(robot, curve, q0, pace, duration)
        settings = {
            k: sim[k]
            for k in (
                "duration",
                "rtol",
                "atol",
                "method",
                "output_rate",
                "margin_stop",
                "mu_stop",
                "joint_limits",
                "max_wall",
            )
        }
        return Built(robot, curve, frame, follower, qdot0, s0, a0, settings, pace_report)

    def nonideal(self, robot: Robot):
        """The [nonideal] section as a :class:`pathctl.sim.NonIdeal`, or None when disabled.

        ``torque_limit`` is a list (N·m or N per joint), ``"urdf"`` for the URDF's effort limits,
        or a number: that fraction of the URDF's limits. (Its guard keys go to the follower.)
        """
        c = self["nonideal"]
        if not c["enabled"]:
            return None
        from pathctl.sim import NonIdeal

        limit = c["torque_limit"]
        if limit == "urdf":
            limit = robot.effort_limits
        elif isinstance(limit, (int, float)) and not isinstance(limit, bool):
            limit = float(limit) * robot.effort_limits
        elif isinstance(limit, str):
            raise InvalidParameterError(
                f'[nonideal] torque_limit must be a list, a number or "urdf", got {limit!r}'
            )
        keys = (
            "rate",
            "delay",
            "noise_q",
            "noise_qdot",
            "encoder",
            "mass_factor",
            "substeps",
            "seed",
        )
        return NonIdeal(
            torque_limit=None if limit is None else tuple(float(x) for x in limit),
            **{k: c[k] for k in keys},
        )

    @staticmethod
    def _check_reach(robot: Robot, curve: Curve, q0, pace, duration: float) -> None:
        """Every point r(s_d) of the run, sampled every 2 cm or closer, is within the reach of the
        guidance point inside the joint limits (:func:`pathctl.robot.reach.reach`: IK continued
        along the path plus random restarts); otherwise refuse with the true gap."""
        from pathctl.robot.reach import reach

        lo, hi = pace.span(duration)
        lo, hi = max(lo, curve.s_min), min(hi, curve.s_max)
        samples = int(np.clip(math.ceil((hi - lo) / 0.02) + 1, 24, 400))
        s = np.linspace(lo, hi, samples)
        found = reach(robot, curve(s), q0, tol=1e-6, first_gap=True)
        i = len(found.gaps) - 1
        if found.gaps[i] >= 1e-6:
            raise InvalidParameterError(
                f"the path leaves the reach of {robot.name}: r(s) = "
                f"{np.round(found.points[i], 4).tolist()} at s = {s[i]:.4g} m is {found.gaps[i]:.3g} m"
                " from the nearest point the guidance point reaches within the joint limits; move"
                " the path ([path] offset), shorten the run, or skip this check with"
                " [simulation] check_reach = false"
            )

    def make_plant(self, robot: Robot, mass_factor: float = 1.0):
        """The [plant] section's MuJoCo plant (:class:`pathctl.sim.mujoco_plant.MujocoPlant`)."""
        from pathctl.sim.mujoco_plant import MujocoPlant

        c = self["plant"]
        return MujocoPlant(
            robot,
            timestep=float(c["timestep"]),
            integrator=c["integrator"],
            damping=c["damping"],
            frictionloss=c["frictionloss"],
            armature=c["armature"],
            mass_factor=mass_factor,
        )

    def _run_on_mujoco(self, built: Built, nonideal, start: dict) -> Results:
        """The follower stepped at the [nonideal] rate on MuJoCo; [nonideal]'s effects apply when
        it is enabled, its mass_factor scales MuJoCo's bodies."""
        from pathctl.sim import NonIdeal, simulate_sampled

        if nonideal is None:
            nonideal = NonIdeal(rate=float(self["nonideal"]["rate"]))
        plant = self.make_plant(built.robot, nonideal.mass_factor)
        keys = ("duration", "output_rate", "margin_stop", "mu_stop", "joint_limits", "max_wall")
        return simulate_sampled(
            built.follower, nonideal, plant=plant, **start, **{k: built.settings[k] for k in keys}
        )

    def run(self, progress: bool = False) -> Results:
        """Build and simulate; the results' metadata holds the resolved scenario."""
        built = self.build()
        meta = {
            "scenario": self.config,
            "scenario_name": self.name,
            "frame_variant": self["frame"]["variant"],
            "pace": built.pace_report,
        }
        nonideal = self.nonideal(built.robot)
        start = {"qdot0": built.qdot0, "s0": built.s0, "a0": built.a0, "meta": meta}
        if self["plant"]["engine"] == "mujoco":
            return self._run_on_mujoco(built, nonideal, start)
        if nonideal is not None:
            from pathctl.sim import simulate_sampled

            kw = {
                k: built.settings[k]
                for k in (
                    "duration",
                    "output_rate",
                    "margin_stop",
                    "mu_stop",
                    "joint_limits",
                    "max_wall",
                )
            }
            return simulate_sampled(built.follower, nonideal, **start, **kw)
        return simulate(built.follower, progress=progress, **start, **built.settings)
