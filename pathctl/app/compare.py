"""Serret–Frenet against Bishop references for a tool held at a fixed rotation relative to the
path frame (the paper's future work): total and peak tool rotation about the path tangent, joint
effort, tracking errors. ``pathctl compare`` regenerates the table."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.app.scenario import Scenario, shortened
from pathctl.exceptions import PathctlError
from pathctl.files import write_text_atomic
from pathctl.sim.results import Results

#: (path label, frame variant, scenario).
CASES = [
    ("helix", "serret-frenet", "panda-helix-pose"),
    ("helix", "bishop-sf-init", "panda-helix-pose"),
    ("line-arc", "serret-frenet", "panda-linearc-pose"),
    ("line-arc", "bishop-arbitrary", "panda-linearc-pose"),
]


def plain(table: str) -> str:
    """A Markdown table as a terminal shows it: a norm's escaped bars (Markdown's) made plain."""
    return table.replace("\\|", "|")


def _integral(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def tool_metrics(res: Results) -> dict[str, float]:
    """Rotation of the tool about the path tangent T (rad, and peak rad/s), effort ∫|u|² dt, errors."""
    t = res["t"]
    about_t = np.einsum("ni,ni->n", res["omega"], res["S"][:, :, 0])
    return {
        "rotation_about_T": _integral(np.abs(about_t), t),
        "peak_rate_about_T": float(np.abs(about_t).max()),
        "effort": _integral((res["u"] ** 2).sum(axis=1), t),
        "final_position_error": float(np.linalg.norm(res["e_xi"][-1])),
        "final_orientation_error": float(np.linalg.norm(res["e_o"][-1])),
        "peak_orientation_error": float(np.linalg.norm(res["e_o"], axis=1).max()),
    }


def compare(duration: float | None = None) -> list[dict[str, Any]]:
    """The pose table: panda holding its tool relative to Serret–Frenet or Bishop frames, one row per run."""
    rows = []
    for path, variant, scenario in CASES:
        overrides = [f'frame.variant="{variant}"']
        row: dict[str, Any] = {"path": path, "frame": variant, "scenario": scenario}
        try:
            res = Scenario.load(scenario, overrides, shortened(duration)).run()
        except PathctlError as exc:
            row["refused"] = str(exc)
        else:
            row.update(tool_metrics(res), status=res.status, duration=float(res["t"][-1]))
        rows.append(row)
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The pose table's rows as a Markdown table."""
    head = (
        "| path | frame | tool rotation about T [rad] | peak rate about T [rad/s] |"
        " effort ∫\\|u\\|² dt [N²m²s] | final \\|e_ξ\\| [m] | final \\|e_o\\| [rad] |"
    )
    lines = [head, "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "refused" in r:
            why = cell_reason(r["refused"]).split(" (Table")[0]
            lines.append(f"| {r['path']} | {r['frame']} | refused: {why} | | | | |")
        else:
            lines.append(
                f"| {r['path']} | {r['frame']} | {r['rotation_about_T']:.4f} |"
                f" {r['peak_rate_about_T']:.4f} | {r['effort']:.1f} | {r['final_position_error']:.2e} |"
                f" {r['final_orientation_error']:.2e} |"
            )
    return "\n".join(lines)


def write(rows: list[dict[str, Any]], out: Path) -> Path:
    """Write the pose table as ``out/compare.md`` and ``compare.json``; returns the Markdown file."""
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "compare.json", json.dumps(rows, indent=2))
    path = out / "compare.md"
    write_text_atomic(path, markdown(rows) + "\n")
    return path


#: Starts for the formulation comparison: (label, [initial] overrides).
STARTS = [
    ("q3 = 1.8 rad (default)", ["initial.q=[0.0, -0.8, 1.8]"]),
    ("q3 = 1.2 rad", ["initial.q=[0.0, -0.8, 1.2]"]),
    ("below the helix (no orthogonal projection)", ["initial.q=[0.0, -1.5, 1.8]"]),
    # An orthogonal projection on the far side of the axis: κ d2 = 2.25, beyond the bound (36).
    ("far side, κ d2 > 1", ["initial.q=[0.0, -0.6601, 1.8]", "initial.start=3.1573"]),
]
FORMULATION_NAMES = ("off-path", "on-path", "non-orthogonal")


def formulation_table(duration: float | None = None) -> list[dict[str, Any]]:
    """The three formulations from each of :data:`STARTS` (RTR, helix, Bishop), with the arm's
    limits off as in the paper: the table compares the formulations' reach, and the far-side run
    needs 7.7 kN on q2 where the URDF allows 3 kN (with the limits kept it slows and stops)."""
    rows = []
    for label, start in STARTS:
        for form in FORMULATION_NAMES:
            over = [f'control.formulation="{form}"', "limits.enabled=false", *start]
            if form == "non-orthogonal" and not any(o.startswith("initial.start=") for o in start):
                over.append('initial.start="nearest"')
            row: dict[str, Any] = {"start": label, "formulation": form}
            try:
                res = Scenario.load("default", over, shortened(duration)).run()
            except PathctlError as exc:
                row["refused"] = str(exc)
            else:
                d = np.linalg.norm(res["d"], axis=1)
                e = np.linalg.norm(res["e_xi"], axis=1)
                row.update(
                    status=res.status,
                    t_final=float(res["t"][-1]),
                    final_distance=float(d[-1]),
                    final_error=float(e[-1]),
                    peak_u=np.abs(res["u"]).max(axis=0).tolist(),
                    converged=bool(
                        res.status == "completed" and d[-1] < 1e-3 * max(d[0], 1e-9) or d[-1] < 1e-6
                    ),
                )
            rows.append(row)
    return rows


def cell_reason(message: str) -> str:
    """A refusal for a table cell: its first sentence or clause, whole, with pipes escaped."""
    first = re.split(r"(?<=[a-z)\]])(?:\. |; )", message.strip(), maxsplit=1)[0].rstrip(".")
    return first.replace("|", "\\|")


def formulation_markdown(rows: list[dict[str, Any]]) -> str:
    """The formulations table's rows as a Markdown table."""
    lines = [
        "| start | formulation | outcome | \\|p − r(s)\\| at the end [m] | \\|e_ξ\\| at the end [m] |"
        " peak \\|u\\| (q1 N·m, q2 N, q3 N·m) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        if "refused" in r:
            lines.append(
                f"| {r['start']} | {r['formulation']} | refused: {cell_reason(r['refused'])} | | | |"
            )
            continue
        outcome = (
            "converges"
            if r["converged"]
            else (
                f"stops at t = {r['t_final']:.2f} s"
                if r["status"] != "completed"
                else "does not converge"
            )
        )
        lines.append(
            f"| {r['start']} | {r['formulation']} | {outcome} | {r['final_distance']:.2e} |"
            f" {r['final_error']:.2e} | {', '.join(f'{x:.1f}' for x in r['peak_u'])} |"
        )
    return "\n".join(lines)


def degree_table(duration: float | None = None) -> list[dict[str, Any]]:
    """RTR on a B-spline path of degree 2..5: peak |u| and peak |du/dt| once settled (t > 5 s)."""
    rows = []
    for degree in (2, 3, 4, 5):
        over = [f"path.degree={degree}"]
        res = Scenario.load("rtr-bspline", over, shortened(duration)).run()
        t, u = res["t"], res["u"]
        m = t > min(5.0, t[-1] / 2)
        rate = np.abs(np.diff(u, axis=0) / np.diff(t)[:, None])[m[1:]].max(axis=0)
        rows.append(
            {
                "degree": degree,
                "class": f"C{degree - 1}",
                "peak_u": np.abs(u[m]).max(0).tolist(),
                "peak_du": rate.tolist(),
                "final_error": float(np.linalg.norm(res["e_xi"][-1])),
            }
        )
    return rows


def degree_markdown(rows: list[dict[str, Any]]) -> str:
    """The B-spline degrees table's rows as a Markdown table."""
    lines = [
        "| degree | class | peak \\|u\\| after 5 s (q1, q2, q3) | peak \\|du/dt\\| after 5 s"
        " | final \\|e_ξ\\| [m] |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['degree']} | {r['class']} | {', '.join(f'{x:.2f}' for x in r['peak_u'])} |"
            f" {', '.join(f'{x:.1f}' for x in r['peak_du'])} | {r['final_error']:.2e} |"
        )
    return "\n".join(lines)


#: (path label, scenario, pace overrides) for the pace comparison.
PACE_CASES = [
    ("RTR, helix, 6 m", "default", ["pace.sdot=0.2"], 6.0),
    ("RTR, helix, 6 m", "rtr-helix-trapezoid", [], None),
    ("RTR, helix, 6 m", "rtr-helix-scurve", [], None),
    ("RTR, helix, 6 m", "rtr-helix-toppra", [], None),
    (
        "panda, line-arc, 0.6 m",
        "panda-linearc-toppra",
        ['pace.type="constant"', "pace.sdot=0.05", "simulation.duration=12.0"],
        0.6,
    ),
    (
        "panda, line-arc, 0.6 m",
        "panda-linearc-toppra",
        ['pace.type="trapezoid"', "pace.v_max=0.1", "pace.a_max=0.1", "simulation.duration=10.0"],
        None,
    ),
    ("panda, line-arc, 0.6 m", "panda-linearc-toppra", [], None),
]


def pace_table(duration: float | None = None) -> list[dict[str, Any]]:
    """Constant pace, trapezoid and toppra pace: maneuver time, peak |u| / limit, final error."""
    rows = []
    for label, scenario, over, length in PACE_CASES:
        sc = Scenario.load(scenario, over, shortened(duration))
        res = sc.run()
        limits = sc.make_robot().effort_limits
        pace = res.meta["pace"]
        time_ = pace.get("maneuver_time", length / float(sc["pace"]["sdot"]) if length else None)
        rows.append(
            {
                "path": label,
                "pace": pace["type"],
                "maneuver_time": time_,
                "peak_u_ratio": float((np.abs(res["u"]) / limits).max()),
                "peak_feedforward_ratio": pace.get("peak_feedforward_ratio"),
                "final_error": float(np.linalg.norm(res["e_xi"][-1])),
                "final_speed": float(np.abs(res["qdot"][-1]).max()),
                "status": res.status,
            }
        )
    return rows


def pace_markdown(rows: list[dict[str, Any]]) -> str:
    """The paces table's rows as a Markdown table."""
    lines = [
        "| path | pace | maneuver time [s] | peak \\|u\\| / limit | feed-forward / limit |"
        " final \\|e_ξ\\| [m] | final max \\|q̇\\| |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        ff = "" if r["peak_feedforward_ratio"] is None else f"{r['peak_feedforward_ratio']:.3f}"
        lines.append(
            f"| {r['path']} | {r['pace']} | {r['maneuver_time']:.2f} | {r['peak_u_ratio']:.3f} |"
            f" {ff} | {r['final_error']:.2e} | {r['final_speed']:.1e} |"
        )
    return "\n".join(lines)


#: The engines of the plants table: the shipped run, and the same scenario on MuJoCo.
ENGINES = ("pinocchio", "mujoco")


def plant_table(duration: float | None = None, names: list[str] | None = None) -> list[dict]:
    """Every shipped scenario (or ``names``) on Pinocchio's plant as shipped and on MuJoCo's
    (stepped at the [nonideal] rate, the URDF's joint damping): final |e_ξ|, peak |u|, wall time."""
    from pathctl.app.scenario import scenario_names

    rows = []
    for name in names or scenario_names():
        for engine in ENGINES:
            over = [f'plant.engine="{engine}"']
            row: dict[str, Any] = {"scenario": name, "engine": engine}
            wall = time.perf_counter()
            try:
                res = Scenario.load(name, over, shortened(duration)).run()
            except PathctlError as exc:
                row["refused"] = str(exc)
                rows.append(row)
                continue
            row.update(
                status=res.status,
                t_final=float(res["t"][-1]),
                final_error=float(np.linalg.norm(res["e_xi"][-1])),
                peak_u=float(np.abs(res["u"]).max()),
                wall_time=time.perf_counter() - wall,
                method=str(res.meta.get("method", "")),
            )
            rows.append(row)
    return rows


def plant_markdown(rows: list[dict[str, Any]]) -> str:
    """The plants table's rows (Pinocchio's plant against MuJoCo's) as a Markdown table."""
    lines = [
        "| scenario | engine | outcome | final \\|e_ξ\\| [m] | peak \\|u\\| [N·m or N] | wall [s] |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        if "refused" in r:
            lines.append(
                f"| {r['scenario']} | {r['engine']} | refused: {cell_reason(r['refused'])} | | | |"
            )
            continue
        outcome = "completed" if r["status"] == "completed" else f"stops at {r['t_final']:.2f} s"
        lines.append(
            f"| {r['scenario']} | {r['engine']} | {outcome} | {r['final_error']:.2e} |"
            f" {r['peak_u']:.1f} | {r['wall_time']:.1f} |"
        )
    return "\n".join(lines)
