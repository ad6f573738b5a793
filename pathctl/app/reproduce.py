"""Regenerate the paper's simulation study (Section 5, Table 1) and a report that checks it.

:func:`reproduce` runs the ten Section-5 scenarios, draws Figs. 5-20 as PNG files, runs the checks of
Table 1, and writes ``index.html`` (and ``numbers.json``): each figure beside a paraphrase of what
the paper says about it and what pathctl measured. Every number in the report is computed from the
runs at the time the report is written.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.app.report import write_report
from pathctl.app.scenario import Scenario, shortened
from pathctl.app.table1 import table1_checks
from pathctl.exceptions import UnknownNameError
from pathctl.files import write_text_atomic
from pathctl.frames import FRAME_LABELS, FRAME_VARIANTS, SerretFrenet, make_frame
from pathctl.frames.orientation import frame_quaternions, trajectory_length
from pathctl.paths import Helix
from pathctl.robot import Robot
from pathctl.sim.results import Results

SHORT = {
    "serret-frenet": "sf",
    "bishop-from-sf": "bishop-from-sf",
    "bishop-sf-init": "bishop-sf-init",
    "bishop-arbitrary": "bishop-arbitrary",
}


def scenario_list() -> dict[str, str]:
    """Run key -> shipped scenario name, for every run the reproduction needs."""
    runs = {}
    for v in FRAME_VARIANTS:
        runs[f"on/{v}"] = f"paper-on-{SHORT[v]}"
        runs[f"off/{v}"] = f"paper-off-{SHORT[v]}"
    runs["adaptive/serret-frenet"] = "paper-adaptive-sf"
    runs["adaptive/bishop-sf-init"] = "paper-adaptive-bishop"
    return runs


def run_all(
    duration: float | None = None, progress: bool = True, keys: list[str] | None = None
) -> dict[str, Results]:
    """Simulate the scenarios of :func:`scenario_list` (all, or ``keys``), optionally shortened to
    ``duration`` seconds."""
    items = [(k, v) for k, v in scenario_list().items() if keys is None or k in keys]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(items, desc="reproduce", unit="run")
    out = {}
    for key, name in bar if bar is not None else items:
        if bar is not None:
            bar.set_postfix_str(name)
        out[key] = Scenario.load(name, values=shortened(duration)).run()
    return out


# -- measurements ---------------------------------------------------------------------------


def decay_rate(res: Results, t0: float | None = None) -> float:
    """Exponential rate (1/s) of |e_ξ| fitted over [t0, T] (t0 = min(10 s, T/3))."""
    t, e = res["t"], np.linalg.norm(res["e_xi"], axis=1)
    t0 = min(10.0, t[-1] / 3) if t0 is None else t0
    m = (t >= t0) & (e > 0)
    return float(-np.polyfit(t[m], np.log(e[m]), 1)[0])


def decay_rate_e1(res: Results) -> float:
    """Rate (1/s) of |e_ξ1| over the last sixth of the run: 0.5 while it decays like exp(-K_k t)."""
    t, e = res["t"], np.abs(res["e_xi"][:, 0])
    m = (t >= t[-1] * 5 / 6) & (e > 0)
    return float(-np.polyfit(t[m], np.log(e[m]), 1)[0])


def run_numbers(res: Results) -> dict[str, Any]:
    """What the report quotes of one run: status, errors, decay rate, peak |u|, margins (SI units)."""
    s = res.summary()
    return {
        "status": s["status"],
        "t_final": s["t_final"],
        "final_error": s["final_error"],
        "peak_error": s["peak_error"],
        "rate": decay_rate(res),
        "peak_abs_u": s["peak_abs_u"],
        "min_margin": s["min_margin"],
        "final_margin": float(res["margin"][-1]),
        "peak_abs_d1": s["peak_abs_d1"],
        "max_delta": float(res["delta"].max()),
        "V_max_increase": float(np.diff(res["V"]).max()),
    }


def quaternion_lengths(s_max: float = 30.0) -> dict[str, float]:
    """Length in R⁴ of each frame variant's quaternion path on the helix, s in [0, s_max] m (5.4)."""
    helix = Helix(1.0, 0.1)
    s = np.linspace(0.0, s_max, int(1000 * s_max) + 1)
    return {
        v: trajectory_length(frame_quaternions(make_frame(v, helix, span=(0.0, s_max)), s))
        for v in FRAME_VARIANTS
    }


def delta_map(n: int = 100) -> dict[str, np.ndarray]:
    """δ = <dT/ds, p − r> at the nearest orthogonal projection on the helix (s ∈ [-30, 30] m covers
    every height the arm reaches), for an n x n grid of RTR configurations (q1 = 0,
    q2 ∈ [-2, 2] m, q3 ∈ [-π, π]); NaN where none exists."""
    robot = Robot.load("rtr")
    helix = Helix(1.0, 0.1)
    q2, q3 = np.meshgrid(
        np.linspace(-2.0, 2.0, n), np.linspace(-math.pi, math.pi, n), indexing="ij"
    )
    q = np.column_stack([np.zeros(q2.size), q2.ravel(), q3.ravel()])
    p = robot.positions(q)
    s = helix.project_many(p, (-30.0, 30.0), samples=301)
    ok = np.isfinite(s)
    delta = np.full(len(p), np.nan)
    r, _, dt = helix.jet(s[ok], 2)
    delta[ok] = np.einsum("ij,ij->i", dt, p[ok] - r)
    return {"q2": q2, "q3": q3, "delta": delta.reshape(q2.shape)}


# -- figures and report ---------------------------------------------------------------------


def _group(runs: dict[str, Results], kind: str) -> dict[str, Results]:
    return {FRAME_LABELS[v]: runs[f"{kind}/{v}"] for v in FRAME_VARIANTS if f"{kind}/{v}" in runs}


def on_path_figures(runs: dict[str, Results], out: Path) -> dict[str, Path]:
    """Figs. 5-9: e_ξ (zoomed), u and the denominator of eq. (18), singularity on the path."""
    from pathctl.viz import plots

    on = _group(runs, "on")
    return {
        "fig05_07": plots.plot_errors(on, out / "fig05-07_on_path_errors.png"),
        "fig08": plots.plot_controls(on, out / "fig08_on_path_controls.png"),
        "fig09": plots.plot_signal(
            on,
            out / "fig09_on_path_denominator.png",
            lambda r: r["delta"],
            "<dT/ds, p − r>",
            "denominator of eq. (18) (κ d2, or k1 d2 + k2 d3)",
        ),
    }


def off_path_figures(runs: dict[str, Results], out: Path) -> dict[str, Path]:
    """Figs. 10-12 and 14: e_ξ, <dT/ds, p − r> and u, singularity moved off the path."""
    from pathctl.viz import plots

    off = _group(runs, "off")
    return {
        "fig10_11": plots.plot_errors(off, out / "fig10-11_off_path_errors.png"),
        "fig12": plots.plot_signal(
            off,
            out / "fig12_off_path_delta.png",
            lambda r: r["delta"],
            "<dT/ds, p − r>",
            "must stay below 1 (eq. 31)",
        ),
        "fig14": plots.plot_controls(off, out / "fig14_off_path_controls.png"),
    }


def delta_map_figure(dmap: dict[str, np.ndarray], out: Path) -> dict[str, Path]:
    """Fig. 13: <dT/ds, p − r> over a grid of initial configurations."""
    from pathctl.viz import plots

    marks = {"off-path start": (1.8, -0.8), "on-path start": (1.2, -0.8)}
    return {
        "fig13": plots.plot_delta_map(
            dmap["q2"], dmap["q3"], dmap["delta"], out / "fig13_delta_map.png", marks=marks
        )
    }


def adaptive_figures(runs: dict[str, Results], out: Path) -> dict[str, Path]:
    """Figs. 15-17: adaptive against non-adaptive: e_ξ, u, and ã = â − a."""
    from pathctl.viz import plots

    both = {
        "Serret–Frenet, non-adaptive": runs["off/serret-frenet"],
        "Serret–Frenet, adaptive": runs["adaptive/serret-frenet"],
        "Bishop, non-adaptive": runs["off/bishop-sf-init"],
        "Bishop, adaptive": runs["adaptive/bishop-sf-init"],
    }
    est = {k: v for k, v in both.items() if "non-adaptive" not in k}

    def a_err(res: Results) -> np.ndarray:
        return res["a_hat"][:, 0] - res.meta["a_true"][0]

    return {
        "fig15": plots.plot_errors(both, out / "fig15_adaptive_errors.png"),
        "fig16": plots.plot_controls(both, out / "fig16_adaptive_controls.png"),
        "fig17": plots.plot_signal(
            est,
            out / "fig17_estimation_error.png",
            a_err,
            "ã = â − a  [kg·m]",
            "estimation error of a = m3 l3",
        ),
    }


def frame_figures(out: Path) -> dict[str, Path]:
    """Figs. 18-20: the four frames along the helix, their quaternions in the unit ball."""
    from pathctl.viz import plots

    helix = Helix(1.0, 0.1)
    frames = {FRAME_LABELS[v]: make_frame(v, helix, span=(0.0, 30.0)) for v in FRAME_VARIANTS}
    return {
        "fig18": plots.plot_frames_3d(frames, np.linspace(0, 30, 2001), out / "fig18_frames.png"),
        "fig19_20": plots.plot_quaternions(
            frames, np.linspace(0, 30, 6001), out / "fig19-20_quaternions.png"
        ),
    }


#: Figure groups: the runs each needs (key prefixes) and the function that draws it.
GROUPS = {
    "on-path": (("on/",), on_path_figures),
    "off-path": (("off/",), off_path_figures),
    "adaptive": (("off/serret-frenet", "off/bishop-sf-init", "adaptive/"), adaptive_figures),
}
#: Figure groups of ``pathctl reproduce --group``: Figs. 5-9, 10-12 and 14, 15-17, 13, 18-20.
FIGURE_GROUPS = (*GROUPS, "map", "frames")


def reproduce_group(
    group: str, out: str | Path, *, duration: float | None = None, progress: bool = True
) -> dict[str, Path]:
    """Draw one figure group ("on-path", "off-path", "adaptive", "map", "frames") into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if group == "map":
        return delta_map_figure(delta_map(), out)
    if group == "frames":
        return frame_figures(out)
    if group not in GROUPS:
        raise UnknownNameError("figure group", group, FIGURE_GROUPS)
    prefixes, draw = GROUPS[group]
    keys = [k for k in scenario_list() if k.startswith(prefixes)]
    return draw(run_all(duration, progress, keys), out)


def make_figures(
    runs: dict[str, Results], out: Path, dmap: dict[str, np.ndarray]
) -> dict[str, Path]:
    """Every figure of Section 5."""
    figs = on_path_figures(runs, out)
    figs.update(off_path_figures(runs, out))
    figs.update(delta_map_figure(dmap, out))
    figs.update(adaptive_figures(runs, out))
    figs.update(frame_figures(out))
    return dict(sorted(figs.items()))


def measure(runs: dict[str, Results], dmap: dict[str, np.ndarray]) -> dict[str, Any]:
    """Every number the report states, measured on the runs and the δ map."""
    numbers: dict[str, Any] = {"runs": {k: run_numbers(r) for k, r in runs.items()}}
    on = [runs[f"on/{v}"] for v in FRAME_VARIANTS]
    off = [runs[f"off/{v}"] for v in FRAME_VARIANTS]
    ref_on, ref_off = runs["on/bishop-sf-init"], runs["off/bishop-sf-init"]
    numbers["on_bishop_e1_spread"] = max(
        float(np.abs(runs[f"on/{v}"]["e_xi"][:, 0] - ref_on["e_xi"][:, 0]).max())
        for v in FRAME_VARIANTS[1:]
    )
    numbers["off_bishop_e1_spread"] = max(
        float(np.abs(runs[f"off/{v}"]["e_xi"][:, 0] - ref_off["e_xi"][:, 0]).max())
        for v in FRAME_VARIANTS[1:]
    )
    numbers["off_sf_e1_deviation_rel"] = float(
        np.abs(runs["off/serret-frenet"]["e_xi"][:, 0] - ref_off["e_xi"][:, 0]).max()
        / np.abs(ref_off["e_xi"][:, 0]).max()
    )
    numbers["off_e23_arbitrary_vs_sf_init"] = float(
        np.abs(runs["off/bishop-arbitrary"]["e_xi"][:, 1:] - ref_off["e_xi"][:, 1:]).max()
    )
    numbers["on_d1_equals_minus_e1"] = max(
        float(np.abs(r["d"][:, 0] + r["e_xi"][:, 0] - r["e_xi"][0, 0]).max()) for r in on
    )
    numbers["off_max_delta"] = max(float(r["delta"].max()) for r in off)
    u_on = np.array([np.abs(r["u"]).max(axis=0) for r in on])
    numbers["on_peak_u_spread_rel"] = float(((u_on.max(0) - u_on.min(0)) / u_on.max(0)).max())
    numbers["tail_rate_e1"] = {k: decay_rate_e1(runs[k]) for k in runs}
    u = np.array([np.abs(r["u"]).max(axis=0) for r in off])
    numbers["off_peak_u_spread_rel"] = float(((u.max(0) - u.min(0)) / u.max(0)).max())
    for kind in ("serret-frenet", "bishop-sf-init"):
        a, n = runs[f"adaptive/{kind}"], runs[f"off/{kind}"]
        t = a["t"]
        i5 = int(np.searchsorted(t, min(5.0, t[-1])))
        numbers[f"adaptive/{kind}"] = {
            "a_true": a.meta["a_true"][0],
            "a_hat_final": float(a["a_hat"][-1, 0]),
            "a_hat_max_abs": float(np.abs(a["a_hat"]).max()),
            "e_at_5s_adaptive": float(np.linalg.norm(a["e_xi"][i5])),
            "e_at_5s_nonadaptive": float(np.linalg.norm(n["e_xi"][i5])),
            "peak_u_adaptive": np.abs(a["u"]).max(axis=0).tolist(),
            "peak_u_nonadaptive": np.abs(n["u"]).max(axis=0).tolist(),
        }
    numbers["quaternion_lengths"] = quaternion_lengths()
    helix = Helix(1.0, 0.1)
    period = 2 * math.pi * helix.c
    s = np.linspace(0.0, 20.0, 401)
    sf = SerretFrenet(helix)
    radial_in = -np.column_stack([np.cos(s / helix.c), np.sin(s / helix.c), np.zeros_like(s)])
    numbers["sf_period_error"] = float(np.abs(sf.rotation(s + period) - sf.rotation(s)).max())
    numbers["sf_normal_to_axis_error"] = float(np.abs(sf(s).M1 - radial_in).max())
    d = dmap["delta"]
    numbers["delta_map"] = {
        "configurations": int(d.size),
        "with_projection": int(np.isfinite(d).sum()),
        "off_path_admissible": int(np.sum(d < 1.0)),
        "fraction_admissible": float(np.sum(d < 1.0) / d.size),
    }
    return numbers


def reproduce(
    out: str | Path = "pathctl-out/reproduce",
    *,
    duration: float | None = None,
    progress: bool = True,
    map_size: int = 100,
    animations: bool = True,
) -> dict[str, Any]:
    """Run everything, write the figures, ``numbers.json`` and ``index.html`` into ``out``, each
    run as ``runs/KEY.npz`` and, with ``animations``, its 3-D playback ``runs/KEY.html``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    runs = run_all(duration, progress)
    for key, res in runs.items():
        res.save(out / "runs" / f"{key.replace('/', '_')}.npz")
        if animations:
            from pathctl.app.scene import write_html

            write_html(res, out / "runs" / f"{key.replace('/', '_')}.html")
    dmap = delta_map(map_size)
    figs = make_figures(runs, out, dmap)
    numbers = measure(runs, dmap)
    table = table1_checks()
    numbers["table1"] = table
    wall = time.perf_counter() - wall
    numbers["wall_time"] = wall
    write_text_atomic(out / "numbers.json", json.dumps(numbers, indent=2, default=float))
    report = write_report(out, numbers, figs, table, wall)
    return {"numbers": numbers, "figures": figs, "report": report}
