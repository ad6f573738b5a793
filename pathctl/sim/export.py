"""A run's joint trajectory for other tools: a CSV table, or the fields of a ROS 2
``trajectory_msgs/msg/JointTrajectory`` as YAML or JSON (no ROS needed to write or read it).

Both are resampled at ``rate`` Hz (default: the record's own instants) from the recorded q and q̇
by cubic Hermite interpolation, so positions, velocities and accelerations agree with one another
(q̈ is that interpolant's second derivative); the torque u is interpolated linearly. A continuous
joint's position is its angle, unwrapped over time, where the record holds (cos, sin).

Units: time in s, positions in rad (revolute) or m (prismatic), velocities in rad/s or m/s,
accelerations in rad/s² or m/s², efforts in N·m or N, the joints in the model's order.

The JointTrajectory message: ``header`` (``stamp`` zero: the trajectory starts when it is sent,
``frame_id`` empty), ``joint_names``, and ``points``, each with ``positions``, ``velocities``,
``accelerations``, ``effort`` and ``time_from_start`` (``sec``, ``nanosec``), as ros2_control's
joint_trajectory_controller and MoveIt take them.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.exceptions import InvalidParameterError
from pathctl.files import write_text_atomic
from pathctl.paths import FloatArray
from pathctl.robot.limits import JointLimits
from pathctl.sim.results import Results


class ExportWarning(UserWarning):
    """A trajectory written although it is partial or breaks a limit (``checked=False``)."""


#: The most points an export writes (``export --rate 1e9`` tried 7.45 GiB): an hour at 250 Hz,
#: a thousand seconds at 1 kHz.
MAX_SAMPLES = 1_000_000

#: The formats of :func:`export`.
FORMATS = ("csv", "jointtrajectory")


def joint_positions(results: Results) -> FloatArray:
    """Per joint, its position over time (T, number of joints): q itself for one-coordinate
    joints, the unwrapped angle atan2(sin, cos) for continuous ones."""
    q = results["q"]
    sizes = results.meta.get("joint_nq") or [1] * q.shape[1]
    if sum(sizes) != q.shape[1]:
        raise InvalidParameterError(
            f"the record's q has {q.shape[1]} columns but its joints {sum(sizes)} coordinates:"
            " these results were saved by an older pathctl; run the scenario again"
        )
    columns, i = [], 0
    for n in sizes:
        if n == 2:  # (cos, sin)
            columns.append(np.unwrap(np.arctan2(q[:, i + 1], q[:, i])))
        else:
            columns.append(q[:, i])
        i += n
    return np.column_stack(columns)


def resampled(results: Results, rate: float | None = None) -> dict[str, FloatArray]:
    """t, positions, velocities, accelerations and efforts at ``rate`` Hz (the record's own
    instants when None), see the module's docstring."""
    from scipy.interpolate import CubicHermiteSpline

    t = results["t"]
    if len(t) < 2:
        raise InvalidParameterError("the run recorded fewer than two instants: nothing to export")
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise InvalidParameterError(f"rate must be a positive number (Hz), got {rate!r}")
    if rate is not None and t[-1] * rate > MAX_SAMPLES:
        raise InvalidParameterError(
            f"at {rate:g} Hz the trajectory would hold {t[-1] * rate:.3g} points, past the"
            f" {MAX_SAMPLES:,} an export writes; give a lower --rate (a controller's own rate,"
            " 1000 Hz, is plenty)"
        )
    keep = np.concatenate([[True], np.diff(t) > 0])  # a repeated last instant (an early stop)
    t, pos, vel = t[keep], joint_positions(results)[keep], results["qdot"][keep]
    u = results["u"][keep]
    spline = CubicHermiteSpline(t, pos, vel, axis=0)
    times = t if rate is None else np.arange(0.0, t[-1] + 0.5 / rate, 1.0 / rate)
    times = times[times <= t[-1] + 1e-12]
    return {
        "t": times,
        "positions": spline(times),
        "velocities": spline(times, 1),
        "accelerations": spline(times, 2),
        "effort": np.column_stack([np.interp(times, t, u[:, j]) for j in range(u.shape[1])]),
    }


def joint_trajectory(
    results: Results, rate: float | None = None, data: dict[str, FloatArray] | None = None
) -> dict[str, Any]:
    """The fields of a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` (see the module), from
    ``data`` when given (:func:`resampled` at ``rate`` already)."""
    data = resampled(results, rate) if data is None else data
    points = []
    for k, t in enumerate(data["t"].tolist()):
        sec = math.floor(t)
        points.append(
            {
                "positions": data["positions"][k].tolist(),
                "velocities": data["velocities"][k].tolist(),
                "accelerations": data["accelerations"][k].tolist(),
                "effort": data["effort"][k].tolist(),
                "time_from_start": {"sec": int(sec), "nanosec": int(round((t - sec) * 1e9))},
            }
        )
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(results.meta["joint_names"]),
        "points": points,
    }


def _yaml(value: Any, indent: int = 0) -> str:
    """A small YAML writer for the message's plain data (mappings, lists, numbers, strings)."""
    pad = "  " * indent
    if isinstance(value, dict):
        lines = []
        for key, item in value.items():
            if isinstance(item, (dict, list)) and item and not _flat(item):
                lines.append(f"{pad}{key}:\n{_yaml(item, indent + 1)}")
            else:
                lines.append(f"{pad}{key}: {_scalar(item)}")
        return "\n".join(lines)
    lines = []
    for item in value:
        body = _yaml(item, indent + 1).lstrip()
        lines.append(f"{pad}- {body}")
    return "\n".join(lines)


def _flat(value: Any) -> bool:
    return isinstance(value, list) and all(not isinstance(v, (dict, list)) for v in value)


def _scalar(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def problems(results: Results, data: dict[str, FloatArray]) -> list[str]:
    """Why the trajectory ``data`` (:func:`resampled`) should not go to an arm as it is: a run
    that did not complete (stopped early, interrupted: the trajectory ends where it stopped),
    and each position, velocity and effort limit of the run's arm it breaks (its metadata's)."""
    out = []
    if results.status != "completed":
        out.append(f"the run {results.status} at t = {results['t'][-1]:.6g} s (partial)")
    foreign = _foreign_joints(results)
    if foreign:
        out.append(
            f"its joint names {', '.join(map(repr, foreign[:5]))} are not joints of the URDF the"
            " run was made on"
        )
    recorded = results.meta.get("limits")
    if recorded:
        limits = JointLimits.from_dict(recorded)
        signals = {
            "position": data["positions"],
            "velocity": data["velocities"],
            "effort": data["effort"],
        }
        if all(x.shape[1] == len(limits.names) for x in signals.values()):
            for kind, joints in limits.violations(data["t"], signals).items():
                out += [
                    f"its {kind} of {j} reaches {v['worst']:.4g} (limit {v['limit']:.4g}) at"
                    f" t = {v['first_t']:.4g} s"
                    for j, v in joints.items()
                ]
    return out


def _foreign_joints(results: Results) -> list[str]:
    """The recorded joint names that the run's URDF, when it is still there unchanged (the same
    SHA-256), has no joint of (an edited results file names joints the arm does not have)."""
    import hashlib

    import pinocchio as pin

    urdf, sha = results.meta.get("urdf"), results.meta.get("urdf_sha256")
    if not (urdf and sha and Path(urdf).is_file()):
        return []
    if hashlib.sha256(Path(urdf).read_bytes()).hexdigest() != sha:
        return []
    model = pin.buildModelFromUrdf(str(urdf))  # read when the run was made: it loads
    return [n for n in results.meta.get("joint_names", []) if not model.existJointName(n)]


def _finite(results: Results, data: dict[str, FloatArray]) -> None:
    """Refuse a trajectory that holds NaN or inf (JSON has no such numbers, a controller no use
    for them), naming the first."""
    names = list(results.meta.get("joint_names", []))
    for key in ("positions", "velocities", "accelerations", "effort"):
        bad = np.argwhere(~np.isfinite(data[key]))
        if len(bad):
            k, j = (int(i) for i in bad[0])
            joint = names[j] if j < len(names) else f"joint {j}"
            raise InvalidParameterError(
                f"the trajectory's {key} of {joint} is {data[key][k, j]} at t ="
                f" {data['t'][k]:.6g} s: not written (a record with NaN or inf is no trajectory)"
            )


def export(
    results: Results,
    path: str | Path,
    fmt: str,
    rate: float | None = None,
    checked: bool = True,
) -> Path:
    """Write ``results``' joint trajectory to ``path`` (written atomically) as ``fmt``: "csv"
    (columns t, then per joint its position, velocity, acceleration and effort), or
    "jointtrajectory" (YAML, or JSON when ``path`` ends in .json). A trajectory with a problem
    (:func:`problems`: partial, or beyond a limit) is refused, ``InvalidParameterError`` naming
    the first, unless ``checked`` is False: then it is written, and each problem is said by an
    :class:`ExportWarning`. One holding NaN or inf is never written."""
    if fmt not in FORMATS:
        raise InvalidParameterError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    path = Path(path)
    if not results.meta.get("joint_names"):
        raise InvalidParameterError(
            "the results name no joints (meta joint_names): a trajectory cannot say which joint"
            " each column drives; run the scenario again to record them"
        )
    data = resampled(results, rate)
    _finite(results, data)
    found = problems(results, data)
    if found and checked:
        more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
        raise InvalidParameterError(
            f"not exported for an arm: {found[0]}{more}; export it anyway with --unchecked"
            " (Python: checked=False), or run the scenario again within its limits"
        )
    if fmt == "csv":
        names = list(results.meta["joint_names"])
        header = ["t"] + [
            f"{name}_{field}"
            for name in names
            for field in ("position", "velocity", "acceleration", "effort")
        ]
        table = np.column_stack(
            [data["t"]]
            + [
                data[key][:, j]
                for j in range(len(names))
                for key in ("positions", "velocities", "accelerations", "effort")
            ]
        )
        rows = [",".join(header)] + [",".join(f"{v:.12g}" for v in row) for row in table]
        text = "\n".join(rows) + "\n"
    else:
        message = joint_trajectory(results, rate, data)
        if path.suffix.lower() == ".json":
            text = json.dumps(message, indent=1) + "\n"
        else:
            text = "# trajectory_msgs/msg/JointTrajectory, written by pathctl export\n"
            text += _yaml(message) + "\n"
    write_text_atomic(path, text)
    for problem in found:
        warnings.warn(f"{path.name} exported unchecked: {problem}", ExportWarning, stacklevel=2)
    return path
