"""A run's record: arrays over time plus metadata, saved as one ``.npz`` file.

The file opens with plain numpy: ``np.load("run.npz")`` gives the arrays by name and
``json.loads(str(f["meta"]))`` the metadata (scenario, robot, status, reason...).
"""

from __future__ import annotations

import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.exceptions import PathctlError
from pathctl.files import atomic_path
from pathctl.paths import FloatArray
from pathctl.robot.limits import JointLimits

#: Recorded signals: name -> (unit, description).
SIGNALS: dict[str, tuple[str, str]] = {
    "t": ("s", "time"),
    "q": ("rad | m", "joint configuration (nq)"),
    "qdot": ("rad/s | m/s", "joint velocity (nv)"),
    "s": ("m", "arc length of the virtual object"),
    "sdot": ("m/s", "its rate"),
    "xi": ("m", "ξ = (s, d2, d3), eq. (22)"),
    "xi_d": ("m", "ξ_d = (s_d, 0, 0)"),
    "e_xi": ("m", "e_ξ = ξ - ξ_d"),
    "d": ("m", "d = Sᵀ(p - r), eq. (14); d[:, 0] is the orthogonality residual d1"),
    "delta": ("-", "<dT/ds, p - r> (κ d2, or k1 d2 + k2 d3)"),
    "margin": ("-", "distance to the orthogonal singularity (1 - δ off-path, |δ| on-path)"),
    "u": ("N·m | N", "control forces (nv)"),
    "qdot_ref": ("rad/s | m/s", "kinematic reference, eq. (41)"),
    "qddot_ref": ("rad/s² | m/s²", "its rate"),
    "scale": ("-", "time scale α the arm's limits allowed (1: the nominal pace)"),
    "a_hat": ("SI", "estimates of the unknown parameters (adaptive)"),
    "p": ("m", "guidance point"),
    "r": ("m", "point r(s) of the path"),
    "S": ("-", "local frame [T M1 M2] at s (3 x 3)"),
    "manipulability": ("SI", "sqrt(det(J Jᵀ))"),
    "damping": ("SI", "damped least squares λ (0 away from singularities)"),
    "V": ("SI", "Lyapunov function V2 (eq. 46) or V2a (eq. 54) (+ |e_o|²/2 for a pose task)"),
    "e_o": ("rad", "pose task: orientation error log(R R_dᵀ), world axes"),
    "R_tool": ("-", "pose task: the guidance frame's rotation (3 x 3)"),
    "omega": ("rad/s", "pose task: the guidance frame's angular velocity, world axes"),
    "distances": ("m", "signed distance of each pair of interest (meta: collisions.pairs)"),
    "clearance": ("m", "the smallest of them (negative: a penetration's depth)"),
    "contact_force": ("N", "the plant's largest contact force (MuJoCo), 0 without contact"),
}


#: The dimensions each recorded signal has (rows are instants of t); columns where fixed.
SHAPES: dict[str, tuple[int | None, ...]] = {
    **dict.fromkeys(("t", "s", "sdot", "delta", "margin", "scale", "manipulability"), (None,)),
    **dict.fromkeys(("damping", "V", "clearance", "contact_force"), (None,)),
    **dict.fromkeys(
        ("q", "qdot", "u", "qdot_ref", "qddot_ref", "a_hat", "distances"), (None, None)
    ),
    **dict.fromkeys(("xi", "xi_d", "e_xi", "d", "p", "r", "e_o", "omega"), (None, 3)),
    **dict.fromkeys(("S", "R_tool"), (None, 3, 3)),
}


def _texts(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(x, str) for x in v)


def _numbers(v: Any, none: bool = False) -> bool:
    return isinstance(v, list) and all(
        (isinstance(x, (int, float)) and not isinstance(x, bool)) or (none and x is None) for x in v
    )


def _limits(v: Any) -> bool:
    if not (isinstance(v, dict) and _texts(v.get("names", []))):
        return False
    n = len(v.get("names", []))
    keys = ("lower", "upper", "velocity", "effort", "acceleration")
    return all(
        _numbers(v.get(k, [None] * n), True) and len(v.get(k, [None] * n)) == n for k in keys
    )


#: What each metadata key a reader uses must be (others are kept unread): a check, and its words.
META: dict[str, tuple[Any, str]] = {
    **{
        k: (lambda v: v is None or isinstance(v, str), "a string")
        for k in ("status", "reason", "robot", "urdf", "urdf_sha256", "scenario_name", "method",
                  "formulation", "guidance_frame", "frame_variant", "Kd_rule")
    },
    **{
        k: (lambda v: isinstance(v, dict), "a table")
        for k in ("scenario", "pace", "plant", "nonideal", "path_continuity", "controller_friction")
    },
    "joint_names": (_texts, "a list of names"),
    "joint_units": (_texts, "a list of units"),
    "joint_nq": (lambda v: isinstance(v, list) and all(type(x) is int and x > 0 for x in v),
                 "a list of positive whole numbers"),
    "position_limits": (
        lambda v: isinstance(v, list) and all(
            isinstance(r, list) and len(r) == 4 and isinstance(r[0], str) and type(r[1]) is int
            and _numbers(r[2:]) for r in v
        ),
        "a list of [name, index, lower, upper]",
    ),
    "limits": (_limits, "a table of names and lists as long (lower, upper, velocity, effort)"),
    "k_limits": (lambda v: _numbers([v]), "a number"),
    "a_true": (lambda v: _numbers(v), "a list of numbers"),
    "limits_kept": (lambda v: isinstance(v, bool), "true or false"),
    "collisions": (
        lambda v: isinstance(v, dict) and _texts(v.get("pairs", []))
        and isinstance(v.get("obstacles", []), list) and isinstance(v.get("config", {}), dict)
        and isinstance(v.get("close_pairs", {}), dict),
        "a table of pairs, obstacles and config",
    ),
}  # fmt: skip

#: The most bytes a results file may hold once decompressed (1 GiB: a default record of a 7-joint
#: arm holds at most ~0.2 GB); :meth:`Results.load` takes another bound.
MAX_BYTES = 1 << 30


def inspect_archive(path: Path, max_bytes: int) -> None:
    """Check a results archive without decompressing its arrays: each member an ``.npy`` of a
    numeric dtype whose header's shape matches the member's stored size, all of them together at
    most ``max_bytes``. Raises :class:`PathctlError` naming the problem."""
    where = f"{path} is not a readable pathctl results file"
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            total = sum(m.file_size for m in members)
            if total > max_bytes:
                raise PathctlError(
                    f"{where}: it would take {total / 2**20:.0f} MiB once decompressed, more than"
                    f" the {max_bytes / 2**20:.0f} MiB bound (Results.load(path, max_bytes=...)"
                    " reads a larger file that you trust)"
                )
            for member in members:
                if not member.filename.endswith(".npy"):
                    raise PathctlError(f"{where}: it holds {member.filename!r}, not only arrays")
                with archive.open(member) as fh:
                    version = np.lib.format.read_magic(fh)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                    header = fh.tell()
                if dtype.hasobject or dtype.kind not in "biufcU":
                    raise PathctlError(f"{where}: {member.filename} holds {dtype}, not numbers")
                claimed = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
                if claimed != member.file_size - header:
                    raise PathctlError(
                        f"{where}: the header of {member.filename} claims {claimed} bytes but the"
                        f" archive holds {member.file_size - header} (a damaged or forged file)"
                    )
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, zlib.error) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise PathctlError(f"{where} ({why})") from exc


@dataclass
class Results:
    """Arrays over time (keys of :data:`SIGNALS`) and metadata (``meta``)."""

    arrays: dict[str, FloatArray]
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> FloatArray:
        try:
            return self.arrays[key]
        except KeyError:
            raise PathctlError(
                f"no signal {key!r} in the results; recorded: {', '.join(self.arrays)}"
            ) from None

    @property
    def status(self) -> str:
        """How the run ended: "completed", or "stopped" with :attr:`reason`."""
        return str(self.meta.get("status", "completed"))

    @property
    def reason(self) -> str:
        """Why the run ended, ``completed`` or the stop's message."""
        return str(self.meta.get("reason", ""))

    def save(self, path: str | Path) -> Path:
        """Write one compressed ``.npz`` (arrays plus ``meta`` as a JSON string), atomically: a
        temporary file beside ``path``, flushed, then renamed (:func:`pathctl.files.atomic_path`)."""
        path = Path(path)
        meta = np.array(json.dumps(self.meta, default=str))
        with atomic_path(path, suffix=".npz") as tmp:
            arrays: dict[str, Any] = {**self.arrays, "meta": meta}
            np.savez_compressed(tmp, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path, max_bytes: int | None = None) -> Results:
        """Read a results file; a missing, damaged or foreign file is a :class:`PathctlError`.

        Nothing is decompressed before every array's header has been read and checked against
        the archive (:func:`inspect_archive`): an archive whose headers claim more than its
        members hold, arrays that are not plain numbers, or more than ``max_bytes`` (default
        :data:`MAX_BYTES`) once decompressed are refused without allocating them.
        """
        path = Path(path)
        if not path.is_file():
            raise PathctlError(f"no results file at {path}")
        inspect_archive(path, MAX_BYTES if max_bytes is None else max_bytes)
        try:
            with np.load(path, allow_pickle=False) as f:
                if not hasattr(f, "files"):
                    raise ValueError("a single array, not an archive of signals")
                arrays = {k: f[k] for k in f.files if k != "meta"}
                meta = json.loads(str(f["meta"])) if "meta" in f.files else {}
        except RecursionError as exc:
            raise PathctlError(f"{path} is damaged: its meta nests too deeply") from exc
        except (ValueError, OSError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
            why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            if "pickle" in why:
                why = "not an .npz archive"
            raise PathctlError(f"{path} is not a readable pathctl results file ({why})") from exc
        if not isinstance(meta, dict):
            raise PathctlError(f"{path} is not a pathctl results file (its meta is not a table)")
        results = cls(arrays, meta)
        results.check(path)
        return results

    def check(self, source: str | Path = "the results") -> None:
        """Refuse results a plot, a replay or an export cannot use, naming the first problem: no
        time axis or one that does not increase, empty or ragged arrays, a signal of the wrong
        shape (:data:`SHAPES`), q or q̇ not finite, metadata not as :data:`META` says, joint
        names, units and sizes that disagree with q."""
        t = self.arrays.get("t")
        if t is None or t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
            raise PathctlError(f"{source} has no usable time axis t (an empty or damaged run)")
        back = np.nonzero(np.diff(t) <= 0)[0]
        if back.size:
            raise PathctlError(
                f"{source} is damaged: t does not increase at row {int(back[0]) + 1}"
                f" ({t[back[0]]:.6g} s, then {t[back[0] + 1]:.6g} s)"
            )
        ragged = [k for k, v in self.arrays.items() if v.ndim == 0 or len(v) != len(t)]
        if ragged:
            raise PathctlError(
                f"{source} is inconsistent: {', '.join(ragged)} do not have one row per instant of t"
                f" ({len(t)})"
            )
        for key, shape in SHAPES.items():
            value = self.arrays.get(key)
            if value is not None and (
                value.ndim != len(shape)
                or any(n is not None and m != n for m, n in zip(value.shape, shape, strict=True))
            ):
                want = str((len(t), *("k" if n is None else n for n in shape[1:]))).replace("'", "")
                raise PathctlError(
                    f"{source} is damaged: {key} has the shape {value.shape}, not {want}"
                )
        for key in ("q", "qdot"):
            value = self.arrays.get(key)
            if value is not None and not np.all(np.isfinite(value)):
                row = int(np.argwhere(~np.isfinite(value))[0, 0])
                raise PathctlError(
                    f"{source} is damaged: {key} is not finite at t = {t[row]:.6g} s"
                )
        for key, (valid, words) in META.items():
            if self.meta.get(key) is not None and not valid(self.meta[key]):  # None: not recorded
                raise PathctlError(f"{source} is damaged: its meta {key} is not {words}")
        names = self.meta.get("joint_names")
        for key in ("joint_units", "joint_nq"):
            if (
                names is not None
                and self.meta.get(key) is not None
                and len(self.meta[key]) != len(names)
            ):
                raise PathctlError(
                    f"{source} is damaged: its meta {key} has {len(self.meta[key])} entries for"
                    f" {len(names)} joint_names"
                )
        width = {k: self.arrays[k].shape[1] for k in ("q", "qdot") if k in self.arrays}
        sizes = self.meta.get("joint_nq")
        if sizes is not None and "q" in width and sum(sizes) != width["q"]:
            raise PathctlError(
                f"{source} is damaged: q has {width['q']} columns, its joints {sum(sizes)}"
                " coordinates (meta joint_nq)"
            )
        if names is not None and "qdot" in width and len(names) not in (width["qdot"], 0):
            raise PathctlError(
                f"{source} is damaged: qdot has {width['qdot']} columns for {len(names)}"
                " joint_names"
            )

    def joint_limit_violations(self) -> dict[str, dict[str, float]]:
        """Joints whose recorded position left its limits: joint -> the limit (rad or m), the
        farthest value reached, by how much, and the first time (s) it was outside."""
        limits = self.meta.get("position_limits", [])
        if not limits or "q" not in self.arrays:
            return {}
        q, t = self["q"], self["t"]
        out = {}
        for name, i, lo, hi in limits:
            below, above = q[:, i] < lo - 1e-6, q[:, i] > hi + 1e-6
            if not (below.any() or above.any()):
                continue
            excess = np.maximum(lo - q[:, i], q[:, i] - hi)
            k = int(np.argmax(excess))
            out[name] = {
                "limit": float(lo if q[k, i] < lo else hi),
                "worst": float(q[k, i]),
                "excess": float(excess[k]),
                "first_t": float(t[int(np.argmax(below | above))]),
            }
        return out

    def unmodelled(self, missing: bool = False) -> list[str]:
        """What the run's plant applied that the controller's model does not hold: joint damping
        or friction beyond what the dynamic law compensates, armature (MuJoCo); ``missing``:
        what the law compensates that the plant did not apply (a bias, not a model of more)."""
        plant, mine = self.meta.get("plant"), self.meta.get("controller_friction")
        if not isinstance(plant, dict) or not isinstance(mine, dict):
            return []
        out = []
        for key, ours, what in (
            ("damping", "damping", "joint damping"),
            ("frictionloss", "friction", "friction loss"),
            ("armature", None, "armature"),
        ):
            theirs = np.asarray(plant.get(key, []), dtype=float)
            model = np.asarray(
                mine.get(ours, np.zeros_like(theirs)) if ours else np.zeros_like(theirs)
            )
            if not theirs.size or model.shape != theirs.shape:
                continue
            more = (model - theirs) if missing else (theirs - model)
            if more.max() > 1e-12:
                out.append(f"{what} {np.round(model if missing else theirs, 4).tolist()}")
        return out

    def limit_violations(self) -> dict[str, dict[str, dict[str, float]]]:
        """Velocity, acceleration (of q̈_ref) and effort limits broken by the record: kind ->
        joint -> the limit, the worst value, by how much, the first time (s). Empty for a run
        made without limits in its metadata (an older file)."""
        recorded = self.meta.get("limits")
        if not recorded:
            return {}
        limits = JointLimits.from_dict(recorded)
        signals = {
            kind: self.arrays[key]
            for kind, key in (("velocity", "qdot"), ("acceleration", "qddot_ref"), ("effort", "u"))
            if key in self.arrays and self.arrays[key].ndim == 2
        }
        return limits.violations(self["t"], signals)

    def summary(self) -> dict[str, Any]:
        """Final and peak |e_ξ|, peak |u| per joint, smallest margin, peak |d1| (SI units), the
        joint-limit violations and the integrator (with its stiffness switch, if any)."""
        e = np.linalg.norm(self["e_xi"], axis=1)
        return {
            "status": self.status,
            "reason": self.reason,
            "t_final": float(self["t"][-1]),
            "final_error": float(e[-1]),
            "peak_error": float(e.max()),
            "final_e_xi": self["e_xi"][-1].tolist(),
            "peak_abs_u": np.abs(self["u"]).max(axis=0).tolist(),
            "min_margin": float(np.nanmin(self["margin"]))
            if np.isfinite(self["margin"]).any()
            else float("nan"),
            "peak_abs_d1": float(np.abs(self["d"][:, 0]).max()),
            "joint_limit_violations": self.joint_limit_violations(),
            "limit_violations": self.limit_violations(),
            # α in [0, 1]: an integrator's state may undershoot 0 by rounding (-2.9e-12 was shown)
            "min_scale": float(np.clip(self["scale"].min(), 0.0, 1.0))
            if "scale" in self.arrays
            else 1.0,
            "method": self.meta.get("method"),
            "method_switch": self.meta.get("method_switch"),
            **self.clearance(),
            **(
                {
                    "final_orientation_error": float(np.linalg.norm(self["e_o"][-1])),
                    "peak_orientation_error": float(np.linalg.norm(self["e_o"], axis=1).max()),
                    # where the held rotation was missed the most: (t, s)
                    "peak_orientation_at": self._at(
                        int(np.argmax(np.linalg.norm(self["e_o"], axis=1)))
                    ),
                }
                if "e_o" in self.arrays
                else {}
            ),
        }

    def _at(self, i: int) -> list[float]:
        """(t, s) of record i (s, m)."""
        return [float(self["t"][i]), float(self["s"][i])]

    def clearance(self) -> dict[str, Any]:
        """The smallest distance between the arm and itself or an obstacle over the run (m,
        negative: in contact), which pair, and when; the first contact, if any; {} without
        collision checks."""
        if "distances" not in self.arrays or not self["distances"].size:
            return {}
        d = self["distances"]
        pairs = (self.meta.get("collisions") or {}).get("pairs") or [
            str(i) for i in range(d.shape[1])
        ]
        i, k = np.unravel_index(int(np.argmin(d)), d.shape)
        out: dict[str, Any] = {
            "min_clearance": float(d[i, k]),
            "min_clearance_pair": pairs[k],
            "min_clearance_t": float(self["t"][i]),
            "min_clearance_s": float(self["s"][i]),
            "contact": None,
        }
        collisions = self.meta.get("collisions") or {}
        margin = collisions.get("config", {}).get("margin")
        if margin is not None and len(pairs) == d.shape[1]:
            # each pair against its own security distance: the margin, or less for the pairs
            # close by construction (:attr:`~pathctl.robot.collision.Collisions.close_pairs`)
            close = collisions.get("close_pairs") or {}
            own = np.array([float(close.get(p, margin)) for p in pairs])
            out["margin_kept"] = bool(np.all(d >= own - 1e-4))
            out["close_pairs"] = dict(close)
        touching = np.flatnonzero(d.min(axis=1) < 0.0)
        if touching.size:
            j = int(touching[0])
            out["contact"] = {
                "t": float(self["t"][j]),
                "s": float(self["s"][j]),
                "pair": pairs[int(np.argmin(d[j]))],
            }
        return out

    def _repr_html_(self) -> str:
        """Jupyter's rich display (:func:`pathctl.sim.summary_text.summary_html`)."""
        from pathctl.sim.summary_text import summary_html

        return summary_html(self)

    def format_summary(self) -> str:
        """Deprecated: :func:`pathctl.sim.summary_text.summary_text` (the lines ``pathctl run``
        prints); read until the next release."""
        import warnings

        from pathctl.sim.summary_text import summary_text

        warnings.warn(
            "Results.format_summary() is deprecated: use pathctl.sim.summary_text.summary_text"
            "(results)",
            DeprecationWarning,
            stacklevel=2,
        )
        return summary_text(self)


#: Names that moved out of this module (read from here until the next release).
_MOVED = {
    "Recorder": "pathctl.sim.recorder",
    "stack_records": "pathctl.sim.recorder",
    "HTML_VIEWS": "pathctl.sim.summary_text",
}


def __getattr__(name: str) -> Any:
    """A moved name, with a :class:`DeprecationWarning` naming its new module."""
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    import warnings

    warnings.warn(
        f"pathctl.sim.results.{name} moved to {_MOVED[name]}", DeprecationWarning, stacklevel=2
    )
    return getattr(importlib.import_module(_MOVED[name]), name)
