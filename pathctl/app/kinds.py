"""The kinds pathctl ships, registered with their scenario keys (:mod:`pathctl.app.registry`):
path types, frame variants, paces and dynamic controllers."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.app.registry import DYNAMICS, FRAMES, PACES, PATHS, REQUIRED, Key
from pathctl.app.types import (
    FINITE,
    NONNEGATIVE,
    POSITIVE,
    Choice,
    Flag,
    Gain,
    Number,
    Points,
    Texts,
    Vector,
    either,
)
from pathctl.control import (
    AdaptiveController,
    ComputedTorque,
    ConstantPace,
    SCurvePace,
    TrapezoidPace,
)
from pathctl.control.gains import auto_damping
from pathctl.exceptions import InvalidParameterError, ZeroCurvatureError
from pathctl.frames import Bishop, SerretFrenet
from pathctl.frames.variants import straight_start_error
from pathctl.paths import BlendedPolyline, BSplinePath, Circle, Helix, Line, WaypointSpline
from pathctl.robot import UnknownParameters

# -- paths ---------------------------------------------------------------------------------------

POINTS = Key(
    "points",
    REQUIRED,
    "m",
    "waypoints [[x, y, z], ...], or a file: .csv / .txt (3 columns), .npy",
    check=Points(),
)


def _points(value: Any) -> Any:
    """Waypoints given inline, or the name of a data file (resolved against the scenario's folder
    when read from one): text with three columns separated by commas or blanks, or a .npy array."""
    if not isinstance(value, str):
        return value
    path = Path(value)
    if not path.is_file():
        raise InvalidParameterError(f"[path] points: no data file at {path}")
    try:
        if path.suffix == ".npy":
            pts = np.load(path, allow_pickle=False)
        else:
            text = path.read_text()
            delimiter = "," if "," in text else None
            pts = np.loadtxt(path, delimiter=delimiter, comments="#", ndmin=2)
    except (OSError, ValueError) as exc:
        raise InvalidParameterError(
            f"[path] points: {path} is not a table of numbers: {exc}"
        ) from exc
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InvalidParameterError(
            f"[path] points: {path} must hold one point (x, y, z) per row, got shape {pts.shape}"
        )
    return pts


@PATHS.register(
    "helix",
    "the helix of eq. (57) about the z axis, unbounded",
    Key("a", 1.0, "m", "radius", check=POSITIVE),
    Key("b", 0.1, "m", "rise per radian (2π b per turn)", check=FINITE),
)
def _helix(c: dict[str, Any]) -> Helix:
    return Helix(c["a"], c["b"])


@PATHS.register(
    "line",
    "a straight line, unbounded or of a given length",
    Key("origin", REQUIRED, "m", "the point at s = 0", check=Vector(3)),
    Key("direction", REQUIRED, "-", "its direction (normalised)", check=Vector(3)),
    Key("length", None, "m", "length from the origin (unbounded if not given)", check=POSITIVE),
)
def _line(c: dict[str, Any]) -> Line:
    if c["length"] is None:
        return Line(c["origin"], c["direction"])
    return Line(c["origin"], c["direction"], s_min=0.0, s_max=float(c["length"]))


@PATHS.register(
    "circle",
    "a circle, s from its start point",
    Key("center", REQUIRED, "m", "its centre", check=Vector(3)),
    Key("radius", REQUIRED, "m", "its radius", check=POSITIVE),
    Key("normal", None, "-", "the plane's normal (default z)", check=Vector(3)),
    Key("start", None, "-", "direction from the centre to r(0) (default x)", check=Vector(3)),
)
def _circle(c: dict[str, Any]) -> Circle:
    return Circle(c["center"], c["radius"], c["normal"] or (0, 0, 1), c["start"] or (1, 0, 0))


@PATHS.register(
    "waypoints",
    "an interpolating spline through waypoints, by arc length (degree 3: C2, 5: C4)",
    POINTS,
    Key("degree", 3, "-", "3 or 5", check=Choice((3, 5))),
)
def _waypoints(c: dict[str, Any]) -> WaypointSpline:
    return WaypointSpline(_points(c["points"]), int(c["degree"]))


@PATHS.register(
    "polyline",
    "line segments through waypoints, corners rounded by tangent arcs (C1)",
    POINTS,
    Key("blend_radius", REQUIRED, "m", "radius of the corner arcs", check=POSITIVE),
)
def _polyline(c: dict[str, Any]) -> BlendedPolyline:
    return BlendedPolyline(_points(c["points"]), c["blend_radius"])


@PATHS.register(
    "bspline",
    "a clamped uniform B-spline on control points, by arc length (C^(degree-1))",
    Key(
        "points",
        REQUIRED,
        "m",
        "control points [[x, y, z], ...], or a data file like waypoints",
        check=Points(),
    ),
    Key("degree", 3, "-", "2 to 5", check=Number(2, 5, integer=True)),
)
def _bspline(c: dict[str, Any]) -> BSplinePath:
    return BSplinePath(_points(c["points"]), int(c["degree"]))


# -- frames --------------------------------------------------------------------------------------


def _needs_normal(variant: str):
    """Wrap a frame builder that reads N(s0): a zero curvature there is refused with the way out
    (:func:`pathctl.frames.variants.straight_start_error`)."""

    def wrap(build):
        def guarded(c, curve, s0, span):
            try:
                return build(c, curve, s0, span)
            except ZeroCurvatureError as exc:
                if abs(exc.s - s0) > 1e-9 and variant == "serret-frenet":
                    raise
                raise straight_start_error(variant, curve, s0, exc.kappa) from exc

        guarded.__doc__ = build.__doc__
        return guarded

    return wrap


@FRAMES.register("serret-frenet", "Serret–Frenet [T N B] (eqs. 1-3; C3 and κ ≠ 0)")
@_needs_normal("serret-frenet")
def _sf(c, curve, s0, span):
    frame = SerretFrenet(curve)
    frame.at(s0)  # refuse a start where κ = 0 now, with the way out, not mid-run
    return frame


@FRAMES.register(
    "bishop-from-sf",
    "Bishop from Serret–Frenet by eq. (7) (variant a)",
    Key("theta0", 0.0, "rad", "θ(s0), the angle between N and N1 at the start", check=FINITE),
)
@_needs_normal("bishop-from-sf")
def _bishop_from_sf(c, curve, s0, span):
    return Bishop.from_serret_frenet(curve, float(c["theta0"]), s0=s0, span=span)


@FRAMES.register("bishop-sf-init", "Bishop with N1(s0) = N(s0) (variant b)")
@_needs_normal("bishop-sf-init")
def _bishop_sf_init(c, curve, s0, span):
    return Bishop.initialised_as_serret_frenet(curve, s0=s0, span=span)


@FRAMES.register(
    "bishop-arbitrary",
    "Bishop with an arbitrary N1(s0) (variant c)",
    Key("angle", math.pi / 3, "rad", "N1(s0) = N(s0) rotated by this angle about T", check=FINITE),
    Key(
        "n1_0", None, "-", "N1(s0) itself, orthogonal to T(s0) (instead of angle)", check=Vector(3)
    ),
)
@_needs_normal("bishop-arbitrary")
def _bishop_arbitrary(c, curve, s0, span):
    if c["n1_0"] is not None:
        return Bishop(curve, c["n1_0"], s0=s0, span=span)
    return Bishop.with_angle(curve, float(c["angle"]), s0=s0, span=span)


# -- paces ---------------------------------------------------------------------------------------

LENGTH = Key("length", REQUIRED, "m", "distance travelled from s(0)", check=POSITIVE)


def _end(c: dict[str, Any], kind: str, curve, s0: float) -> float:
    if not float(c["length"]) > 0:
        raise InvalidParameterError(f"a {kind} pace needs [pace] length > 0 (m beyond s(0))")
    s_end = s0 + float(c["length"])
    if s_end > curve.s_max:
        raise InvalidParameterError(
            f"[pace] length takes s to {s_end:.4g} m, past the path's end at {curve.s_max:.4g} m"
        )
    return s_end


@PACES.register(
    "constant", "s_d = s(0) + ṡ_d t (eq. 58)", Key("sdot", 0.2, "m/s", "the pace ṡ_d", check=FINITE)
)
def _constant(c, robot, curve, s0, q0):
    return ConstantPace(float(c["sdot"]), s0), {"type": "constant"}


@PACES.register(
    "trapezoid",
    "rest to rest with a trapezoidal speed profile (jerk-limited S-curve with jerk)",
    LENGTH,
    Key("v_max", REQUIRED, "m/s", "peak speed", check=POSITIVE),
    Key("a_max", REQUIRED, "m/s²", "acceleration", check=POSITIVE),
    Key("dwell", 0.0, "s", "rest at the far end before coming back (with back)", check=NONNEGATIVE),
    Key("back", False, "-", "come back to s(0) after the dwell", check=Flag()),
    Key("jerk", None, "m/s³", "limit the jerk: the S-curve of the same trapezoid", check=POSITIVE),
)
def _trapezoid(c, robot, curve, s0, q0):
    s_end = _end(c, "trapezoid", curve, s0)
    pace = TrapezoidPace(
        s0, s_end, float(c["v_max"]), float(c["a_max"]), float(c["dwell"]), bool(c["back"])
    )
    if c["jerk"] is not None:
        pace = SCurvePace(pace, float(c["jerk"]))
    label = "trapezoid" if c["jerk"] is None else "s-curve"
    return pace, {"type": label, "maneuver_time": pace.duration}


@PACES.register(
    "toppra",
    "time-optimal under the URDF's velocity and effort limits (toppra)",
    LENGTH,
    Key("factor", 0.9, "-", "fraction of the limits used", check=Number(0, 1, open_lo=True)),
)
def _toppra(c, robot, curve, s0, q0):
    from pathctl.control.toppra_pace import time_optimal_pace

    s_end = _end(c, "toppra", curve, s0)
    pace, report = time_optimal_pace(robot, curve, s0, s_end, q0, factor=float(c["factor"]))
    return pace, {"type": "toppra", **report}


# -- dynamic controllers -------------------------------------------------------------------------

KD = Key(
    "Kd",
    "auto",
    "N·m·s/rad | N·s/m",
    'damping gain: scalar, per joint, matrix, or "auto" (K_d,i = bandwidth x M_ii(q0))',
    check=either(Gain(), Choice(("auto",))),
)
BANDWIDTH = Key("bandwidth", 20.0, "1/s", 'the rate ω_d of Kd = "auto"', check=POSITIVE)


def _damping(c: dict[str, Any], robot, q0) -> Any:
    if isinstance(c["Kd"], str):
        if c["Kd"] != "auto":
            raise InvalidParameterError(
                f'[control] Kd must be a number, a list per joint, a matrix or "auto", got {c["Kd"]!r}'
            )
        return auto_damping(robot, q0, float(c["bandwidth"]))
    return c["Kd"]


@DYNAMICS.register("computed-torque", "eq. (42)", KD, BANDWIDTH)
def _computed_torque(c, robot, q0):
    return ComputedTorque(robot, _damping(c, robot, q0)), None


@DYNAMICS.register(
    "adaptive",
    "eqs. (51)-(52)",
    KD,
    BANDWIDTH,
    Key("Gamma", 50.0, "SI", "adaptation gain: scalar, per unknown, or matrix", check=Gain()),
    Key(
        "unknown",
        "scale",
        "-",
        'unknown parameters by name (joint.param, e.g. "q3.mcx"), or "scale": one factor on all',
        check=either(Texts(), Choice(("scale",))),
    ),
    Key("a0", None, "SI", "initial estimates (default zeros)", check=Vector()),
)
def _adaptive(c, robot, q0):
    if c["unknown"] == "scale":  # one unknown: the factor on every inertial parameter
        unknown = UnknownParameters.linear(
            robot, robot.parameters[:, None], np.zeros_like(robot.parameters), [1.0], ["scale"]
        )
    elif isinstance(c["unknown"], str):
        raise InvalidParameterError(
            f'[control] unknown must be a list of parameter names or "scale", got {c["unknown"]!r}'
        )
    else:
        unknown = UnknownParameters.select(robot, list(c["unknown"]))
    a0 = np.zeros(unknown.size) if c["a0"] is None else np.asarray(c["a0"], float)
    return AdaptiveController(unknown, _damping(c, robot, q0), c["Gamma"]), a0
