"""The robustness study: error at the end, peak torque and success rate against noise level,
control rate, torque limit and mass mismatch, for the computed-torque and adaptive controllers with
Serret–Frenet and Bishop frames (RTR, helix, the paper's gains). ``pathctl study`` regenerates it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.app.sweep import sweep
from pathctl.files import write_text_atomic

CONTROLLERS = {
    "computed torque, SF": ['frame.variant="serret-frenet"'],
    "computed torque, Bishop": ['frame.variant="bishop-sf-init"'],
    "adaptive, SF": [
        'frame.variant="serret-frenet"',
        'control.dynamic="adaptive"',
        'control.unknown="scale"',
        "control.a0=[1.0]",
        "control.Gamma=1e-3",
    ],
    "adaptive, Bishop": [
        'frame.variant="bishop-sf-init"',
        'control.dynamic="adaptive"',
        'control.unknown="scale"',
        "control.a0=[1.0]",
        "control.Gamma=1e-3",
    ],
}
FACTORS = {
    "noise on q (rad or m)": ("nonideal.noise_q", ["0.0", "1e-4", "1e-3", "1e-2"]),
    "control rate [Hz]": ("nonideal.rate", ["100.0", "250.0", "1000.0"]),
    "torque limit (q1, q2, q3)": (
        "nonideal.torque_limit",
        ["[40.0, 420.0, 120.0]", "[25.0, 400.0, 90.0]", "[15.0, 395.0, 60.0]"],
    ),
    "plant mass / model mass": ("nonideal.mass_factor", ["0.8", "1.0", "1.2", "1.5"]),
}


def study(
    out: str | Path,
    *,
    duration: float | None = None,
    seeds: int = 2,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the robustness study into ``out`` (study.csv, resumable; .md, .json, .png): its summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {}
    for factor, (key, values) in FACTORS.items():
        for label, over in CONTROLLERS.items():
            # a sweep's runs are keyed by their overrides as the command line writes them
            length = [] if duration is None else [f"simulation.duration={float(duration)!r}"]
            fixed = ["nonideal.enabled=true", *length, *over]
            table = sweep(
                "default",
                {key: values},
                out / "study.csv",
                seeds=seeds,
                fixed=fixed,
                workers=workers,
                scheduler=scheduler,
                progress=progress,
            )
            for value in values:
                rows = [
                    r
                    for r in table
                    if f"{key}={value}" in json.loads(r["overrides"])
                    and all(o in json.loads(r["overrides"]) for o in fixed)
                ]
                errors = [
                    float(r["final_error"]) for r in rows if r["final_error"] not in ("", None)
                ]
                peaks = [max(json.loads(r["peak_abs_u"])) for r in rows if r["peak_abs_u"]]
                summary.setdefault(factor, {}).setdefault(label, []).append(
                    {
                        "value": value,
                        "runs": len(rows),
                        "median_error": float(np.median(errors)) if errors else float("nan"),
                        "peak_u": float(max(peaks)) if peaks else float("nan"),
                        "success_rate": sum(r["success"] == "True" for r in rows)
                        / max(len(rows), 1),
                    }
                )
    write_text_atomic(out / "study.json", json.dumps(summary, indent=2))
    write_text_atomic(out / "study.md", markdown(summary) + "\n")
    plot(summary, out / "study.png")
    return summary


def markdown(summary: dict[str, Any]) -> str:
    """One row per setting, one column per controller: median |e_ξ| at the end, success rate."""
    labels = list(next(iter(summary.values())))
    lines = [
        "| factor | value | " + " | ".join(labels) + " | peak \\|u\\| (all) |",
        "| --- | --- | " + " | ".join("---" for _ in labels) + " | --- |",
    ]
    for factor, by_ctrl in summary.items():
        for i, first in enumerate(by_ctrl[labels[0]]):
            cells = [by_ctrl[label][i] for label in labels]
            lines.append(
                f"| {factor} | {first['value']} | "
                + " | ".join(
                    f"{c['median_error']:.1e} ({100 * c['success_rate']:.0f} %)" for c in cells
                )
                + f" | {max(c['peak_u'] for c in cells):.0f} |"
            )
    return "\n".join(lines)


def plot(summary: dict[str, Any], path: Path) -> Path:
    """Draw the study's summary as one PNG figure at ``path``."""
    from pathctl.viz.plots import plt, save

    fig, axes = plt.subplots(2, len(summary), figsize=(4.2 * len(summary), 7), squeeze=False)
    for j, (factor, by_ctrl) in enumerate(summary.items()):
        for k, (label, cells) in enumerate(by_ctrl.items()):
            x = np.arange(len(cells))
            axes[0, j].semilogy(
                x, [max(c["median_error"], 1e-12) for c in cells], "o-", color=f"C{k}", label=label
            )
            axes[1, j].plot(x, [100 * c["success_rate"] for c in cells], "s-", color=f"C{k}")
        ticks = [c["value"] for c in next(iter(by_ctrl.values()))]
        for ax in axes[:, j]:
            ax.set_xticks(range(len(ticks)), ticks, rotation=20, fontsize=7)
            ax.grid(alpha=0.3)
        axes[0, j].set_title(factor, fontsize=9)
        axes[1, j].set_ylim(-5, 105)
    axes[0, 0].set_ylabel("median |e_ξ| at the end [m]")
    axes[1, 0].set_ylabel("success [%] (|e_ξ| < 1 mm)")
    axes[0, 0].legend(fontsize=7)
    return save(fig, path)
