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

from pathctl.control import AdaptiveController, ComputedTorque, KinematicController
from pathctl.curves import Circle, Curve, Helix, Line, Shifted
from pathctl.errors import InvalidParameterError, PathctlError, UnknownNameError
from pathctl.frames import Frame, make_frame
from pathctl.pace import ConstantPace, SCurvePace, TrapezoidPace
from pathctl.parameters import UnknownParameters
from pathctl.polyline import BlendedPolyline
from pathctl.projection import PathState
from pathctl.results import Results
from pathctl.robot import Robot
from pathctl.simulate import ClosedLoop, simulate
from pathctl.waypoints import BSplinePath, WaypointSpline

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
DEFAULT_SCENARIO = "default"

#: Every section and key a scenario may hold, with its default (None: required or optional).
SCHEMA: dict[str, dict[str, Any]] = {
    "robot": {"name": "rtr", "frame": None, "lock": None, "q_lock": None},
    "path": {
        "type": "helix",
        "a": 1.0,
        "b": 0.1,
        "origin": None,
        "direction": None,
        "length": None,
        "center": None,
        "radius": None,
        "normal": None,
        "start": None,
        "points": None,
        "degree": 3,
        "blend_radius": None,
        "offset": None,
    },
    "frame": {"variant": "bishop-sf-init", "angle": math.pi / 3, "n1_0": None, "theta0": 0.0},
    "control": {
        "formulation": "off-path",
        "Kk": 0.5,
        "dynamic": "computed-torque",
        "Kd": 100.0,
        "Gamma": 50.0,
        "unknown": ["q3.mcx"],
        "a0": None,
        "q_rest": None,
        "k_null": 1.0,
        "mu0": 1e-3,
        "lambda_max": 0.05,
        "tool_rotation": None,
        "Ko": 1.0,
        "ks": 1.0,
    },
    "pace": {
        "type": "constant",
        "sdot": 0.2,
        "length": None,
        "v_max": None,
        "a_max": None,
        "dwell": 0.0,
        "back": False,
        "jerk": None,
        "factor": 0.9,
    },
    "initial": {"q": None, "qdot": None, "s": "projection", "window": [0.0, 5.0], "place": False},
    "nonideal": {
        "enabled": False,
        "rate": 1000.0,
        "delay": 0,
        "noise_q": 0.0,
        "noise_qdot": 0.0,
        "encoder": 0.0,
        "torque_limit": None,
        "mass_factor": 1.0,
        "guard_margin": 0.0,
        "guard_stop": 0.0,
        "seed": 0,
    },
    "simulation": {
        "duration": 30.0,
        "rtol": 1e-9,
        "atol": 1e-11,
        "method": "DOP853",
        "output_rate": 100.0,
        "margin_stop": 1e-9,
        "mu_stop": 1e-6,
        "margin_start": 1e-3,
    },
}
TOP_LEVEL = ("name", "description", "extends")
PATH_TYPES = ("helix", "line", "circle", "waypoints", "polyline", "bspline")
DYNAMIC_CONTROLLERS = ("computed-torque", "adaptive")
PACE_TYPES = ("constant", "trapezoid", "toppra")


def scenario_names() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _read(ref: str | Path, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    path = Path(ref)
    if not path.suffix == ".toml" or not path.is_file():
        if str(ref) not in scenario_names():
            if path.suffix == ".toml":
                raise PathctlError(f"no scenario file at {path}")
            raise UnknownNameError("scenario", str(ref), scenario_names())
        path = SCENARIO_DIR / f"{ref}.toml"
    try:
        cfg = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise PathctlError(f"{path} is not valid TOML: {exc}") from exc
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
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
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
    loop: ClosedLoop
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
        for item in overrides or []:
            if "=" not in item:
                raise InvalidParameterError(f"override {item!r} must look like section.key=value")
            key, text = item.split("=", 1)
            parts = key.strip().split(".")
            if len(parts) != 2:
                raise InvalidParameterError(
                    f"override key {key!r} must be section.key with a section among {', '.join(SCHEMA)}"
                )
            cfg.setdefault(parts[0], {})[parts[1]] = _parse_value(text.strip())
        return cls(cfg, Path(str(ref)).stem)

    @staticmethod
    def _complete(cfg: dict[str, Any]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in cfg.items():
            if key in TOP_LEVEL:
                out[key] = value
            elif key not in SCHEMA:
                raise UnknownNameError("scenario section", key, [*TOP_LEVEL, *SCHEMA])
            elif not isinstance(value, dict):
                raise InvalidParameterError(f"scenario section [{key}] must be a table")
        for section, keys in SCHEMA.items():
            given = cfg.get(section, {})
            for key in given:
                if key not in keys:
                    raise UnknownNameError(f"key of [{section}]", key, list(keys))
            out[section] = {**keys, **given}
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
        return Robot.load(c["name"], c["frame"], **kwargs)

    def make_curve(self) -> Curve:
        c = self["path"]
        kind = c["type"]

        def need(key: str) -> Any:
            if c[key] is None:
                raise InvalidParameterError(f"a {kind} path needs [path] {key}")
            return c[key]

        if kind == "helix":
            curve: Curve = Helix(c["a"], c["b"])
        elif kind == "line":
            length = c["length"]
            if length is None:
                curve = Line(need("origin"), need("direction"))
            else:
                curve = Line(need("origin"), need("direction"), s_min=0.0, s_max=float(length))
        elif kind == "circle":
            curve = Circle(
                need("center"), need("radius"), c["normal"] or (0, 0, 1), c["start"] or (1, 0, 0)
            )
        elif kind == "waypoints":
            curve = WaypointSpline(need("points"), int(c["degree"]))
        elif kind == "polyline":
            curve = BlendedPolyline(need("points"), need("blend_radius"))
        elif kind == "bspline":
            curve = BSplinePath(need("points"), int(c["degree"]))
        else:
            raise UnknownNameError("path type", kind, PATH_TYPES)
        return Shifted(curve, c["offset"]) if c["offset"] is not None else curve

    def build(self) -> Built:
        """Objects for the run, after every check that can be made before integrating."""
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
            from pathctl.toppra_pace import path_ik

            q0 = path_ik(robot, curve, np.array([float(ini["s"])]), q0)[0]
        p0 = robot.position(q0)
        lo, hi = (float(x) for x in ini["window"])
        lo, hi = max(lo, curve.s_min), min(hi, curve.s_max)
        if ini["s"] == "projection":
            s0 = curve.project(p0, window=(lo, hi))
        elif ini["s"] == "nearest":  # the nearest point, orthogonal or an end of the window
            grid = np.linspace(lo, hi, 20001)
            s0 = float(grid[np.argmin(np.linalg.norm(curve(grid) - p0, axis=1))])
        elif isinstance(ini["s"], str):
            raise InvalidParameterError(
                f'[initial] s must be a number (m), "projection" or "nearest", got {ini["s"]!r}'
            )
        else:
            s0 = float(ini["s"])
        pace, pace_report = self._make_pace(robot, curve, s0, q0)
        duration = float(sim["duration"])
        frame = self._make_frame(curve, s0, pace, duration)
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
        kinematic = KinematicController(
            robot,
            frame,
            pace,
            formulation=ctl["formulation"],
            Kk=ctl["Kk"],
            q_rest=ctl["q_rest"] if ctl["q_rest"] is not None else (q0 if robot.nv > 3 else None),
            k_null=ctl["k_null"],
            mu0=ctl["mu0"],
            lambda_max=ctl["lambda_max"],
            tool_rotation=tool,
            Ko=float(ctl["Ko"]),
            ks=float(ctl["ks"]),
        )
        a0 = None
        if ctl["dynamic"] == "computed-torque":
            dynamic: ComputedTorque | AdaptiveController = ComputedTorque(robot, ctl["Kd"])
        elif ctl["dynamic"] == "adaptive":
            if ctl["unknown"] == "scale":  # one unknown: the factor on every inertial parameter
                unknown = UnknownParameters.linear(
                    robot,
                    robot.parameters[:, None],
                    np.zeros_like(robot.parameters),
                    [1.0],
                    ["scale"],
                )
            else:
                unknown = UnknownParameters.select(robot, list(ctl["unknown"]))
            dynamic = AdaptiveController(unknown, ctl["Kd"], ctl["Gamma"])
            a0 = np.zeros(unknown.size) if ctl["a0"] is None else np.asarray(ctl["a0"], float)
        else:
            raise UnknownNameError("dynamic controller", ctl["dynamic"], DYNAMIC_CONTROLLERS)
        self._check_start(
            robot, kinematic, q0, s0, float(sim["margin_start"]), float(sim["mu_stop"])
        )
        self._check_reach(robot, curve, q0, pace, duration)
        settings = {
            k: sim[k]
            for k in ("duration", "rtol", "atol", "method", "output_rate", "margin_stop", "mu_stop")
        }
        loop = ClosedLoop(kinematic, dynamic, q0)
        return Built(robot, curve, frame, loop, qdot0, s0, a0, settings, pace_report)

    def nonideal(self, robot: Robot):
        """The [nonideal] section as a :class:`pathctl.sampled.NonIdeal`, or None when disabled.

        ``torque_limit`` is a list (N·m or N per joint), ``"urdf"`` for the URDF's effort limits,
        or a number: that fraction of the URDF's limits.
        """
        c = self["nonideal"]
        if not c["enabled"]:
            return None
        from pathctl.sampled import NonIdeal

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
            "guard_margin",
            "guard_stop",
            "seed",
        )
        return NonIdeal(
            torque_limit=None if limit is None else tuple(float(x) for x in limit),
            **{k: c[k] for k in keys},
        )

    def _make_pace(self, robot: Robot, curve: Curve, s0: float, q0) -> tuple[Any, dict[str, Any]]:
        """The [pace] section: constant (the paper's), trapezoid (rest to rest over ``length`` m,
        optionally dwelling and coming back) or toppra (time-optimal under the URDF limits)."""
        c = self["pace"]
        kind = c["type"]
        if kind == "constant":
            return ConstantPace(float(c["sdot"]), s0), {"type": kind}
        if c["length"] is None or not float(c["length"]) > 0:
            raise InvalidParameterError(f"a {kind} pace needs [pace] length > 0 (m beyond s(0))")
        s_end = s0 + float(c["length"])
        if s_end > curve.s_max:
            raise InvalidParameterError(
                f"[pace] length takes s to {s_end:.4g} m, past the path's end at {curve.s_max:.4g} m"
            )
        if kind == "trapezoid":
            if c["v_max"] is None or c["a_max"] is None:
                raise InvalidParameterError("a trapezoid pace needs [pace] v_max and a_max")
            pace = TrapezoidPace(
                s0, s_end, float(c["v_max"]), float(c["a_max"]), float(c["dwell"]), bool(c["back"])
            )
            if c["jerk"] is not None:  # jerk-limited: the S-curve of the same trapezoid
                pace = SCurvePace(pace, float(c["jerk"]))
            label = kind if c["jerk"] is None else "s-curve"
            return pace, {"type": label, "maneuver_time": pace.duration}
        if kind == "toppra":
            from pathctl.toppra_pace import time_optimal_pace

            pace, report = time_optimal_pace(robot, curve, s0, s_end, q0, factor=float(c["factor"]))
            return pace, {"type": kind, **report}
        raise UnknownNameError("pace type", kind, PACE_TYPES)

    def _make_frame(self, curve: Curve, s0: float, pace: ConstantPace, duration: float) -> Frame:
        f = self["frame"]
        lo, hi = pace.span(duration)
        margin = max(2.0, 0.5 * (hi - lo))
        span = (max(curve.s_min, min(lo, s0) - margin), min(curve.s_max, max(hi, s0) + margin))
        return make_frame(
            f["variant"],
            curve,
            s0=s0,
            span=span,
            angle=float(f["angle"]),
            n1_0=f["n1_0"],
            theta0=float(f["theta0"]),
        )

    @staticmethod
    def _check_start(
        robot: Robot, kin: KinematicController, q0, s0: float, margin_start: float, mu_stop: float
    ) -> None:
        mu = robot.manipulability(q0)
        if mu < mu_stop:
            raise InvalidParameterError(
                f"the arm starts at a kinematic singularity: manipulability {mu:.3g} < {mu_stop:g}"
                f" at q0 = {np.round(q0, 6).tolist()}; start from another configuration"
            )
        state = PathState.relate(kin.frame(s0), robot.position(q0), kin.formulation)
        if kin.formulation != "non-orthogonal" and not state.margin >= margin_start:
            hint = (
                " The on-path formulation is singular on the path itself (δ = 0): use"
                ' formulation = "off-path".'
                if kin.formulation == "on-path"
                else ""
            )
            raise InvalidParameterError(
                f"the start is at the orthogonal singularity: margin {state.margin:.3g} <"
                f" {margin_start:g} (<dT/ds, p - r> = {state.delta:.6g}).{hint}"
            )

    @staticmethod
    def _check_reach(
        robot: Robot,
        curve: Curve,
        q0,
        pace: ConstantPace,
        duration: float,
        samples: int = 12,
        tol: float = 1e-4,
    ) -> None:
        """Every sampled point r(s_d) of the run is reached by damped-least-squares IK."""
        lo, hi = pace.span(duration)
        lo, hi = max(lo, curve.s_min), min(hi, curve.s_max)
        q = np.array(q0, dtype=float)
        for s in np.linspace(lo, hi, samples):
            target = curve(s)
            q, miss = robot.inverse_kinematics(target, q, tol=tol, damping=1e-2, within_limits=True)
            if miss >= tol:
                raise InvalidParameterError(
                    f"the path leaves the reach of {robot.name}: r(s) = {np.round(target, 4).tolist()}"
                    f" at s = {s:.4g} m stays {miss:.3g} m away within the joint limits; move the"
                    " path ([path] offset) or shorten the run"
                )

    def run(self, progress: bool = False) -> Results:
        """Build and simulate; the results' metadata holds the resolved scenario."""
        built = self.build()
        meta = {
            "scenario": self.config,
            "scenario_name": self.name,
            "robot": built.robot.name,
            "frame_variant": self["frame"]["variant"],
            "urdf": str(built.robot.urdf) if built.robot.urdf else None,
            "guidance_frame": built.robot.frame,
            "pace": built.pace_report,
        }
        nonideal = self.nonideal(built.robot)
        if nonideal is not None:
            from pathctl.sampled import simulate_sampled

            kw = {
                k: built.settings[k] for k in ("duration", "output_rate", "margin_stop", "mu_stop")
            }
            return simulate_sampled(
                built.loop, nonideal, qdot0=built.qdot0, s0=built.s0, a0=built.a0, meta=meta, **kw
            )
        return simulate(
            built.loop,
            qdot0=built.qdot0,
            s0=built.s0,
            a0=built.a0,
            progress=progress,
            meta=meta,
            **built.settings,
        )
