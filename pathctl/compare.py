"""Serret–Frenet against Bishop references for a tool held at a fixed rotation relative to the
path frame (the paper's future work): total and peak tool rotation about the path tangent, joint
effort, tracking errors. ``pathctl compare`` regenerates the table."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.errors import PathctlError
from pathctl.results import Results
from pathctl.scenario import Scenario

#: (path label, frame variant, scenario).
CASES = [
    ("helix", "serret-frenet", "panda-helix-pose"),
    ("helix", "bishop-sf-init", "panda-helix-pose"),
    ("line-arc", "serret-frenet", "panda-linearc-pose"),
    ("line-arc", "bishop-arbitrary", "panda-linearc-pose"),
]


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
    rows = []
    for path, variant, scenario in CASES:
        overrides = [f'frame.variant="{variant}"']
        if duration is not None:
            overrides.append(f"simulation.duration={duration}")
        row: dict[str, Any] = {"path": path, "frame": variant, "scenario": scenario}
        try:
            res = Scenario.load(scenario, overrides).run()
        except PathctlError as exc:
            row["refused"] = str(exc)
        else:
            row.update(tool_metrics(res), status=res.status, duration=float(res["t"][-1]))
        rows.append(row)
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    head = (
        "| path | frame | tool rotation about T [rad] | peak rate about T [rad/s] |"
        " effort ∫\\|u\\|² dt [N²m²s] | final \\|e_ξ\\| [m] | final \\|e_o\\| [rad] |"
    )
    lines = [head, "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "refused" in r:
            why = r["refused"].split(";")[0].split(" (Table")[0]
            lines.append(f"| {r['path']} | {r['frame']} | refused: {why} | | | | |")
        else:
            lines.append(
                f"| {r['path']} | {r['frame']} | {r['rotation_about_T']:.4f} |"
                f" {r['peak_rate_about_T']:.4f} | {r['effort']:.1f} | {r['final_position_error']:.2e} |"
                f" {r['final_orientation_error']:.2e} |"
            )
    return "\n".join(lines)


def write(rows: list[dict[str, Any]], out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    (out / "compare.json").write_text(json.dumps(rows, indent=2))
    path = out / "compare.md"
    path.write_text(markdown(rows) + "\n")
    return path
