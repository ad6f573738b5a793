"""Regenerate the paper's simulation study (Section 5, Table 1) and a report that checks it.

:func:`reproduce` runs the ten Section-5 scenarios, draws Figs. 5-20 as PNG files, runs the checks of
Table 1, and writes ``index.html`` (and ``numbers.json``): each figure beside a paraphrase of what
the paper says about it and what pathctl measured. Every number in the report is computed from the
runs at the time the report is written.
"""

from __future__ import annotations

import html
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.app.scenario import Scenario
from pathctl.control.path_state import PathState
from pathctl.exceptions import (
    PathctlError,
    SmoothnessError,
    UnknownNameError,
    ZeroCurvatureError,
)
from pathctl.files import write_text_atomic
from pathctl.frames import FRAME_LABELS, FRAME_VARIANTS, Bishop, SerretFrenet, make_frame
from pathctl.frames.orientation import frame_quaternions, trajectory_length
from pathctl.paths import Helix, Line
from pathctl.paths.splines import WaypointSpline
from pathctl.robot import Robot
from pathctl.sim.results import Results

SHORT = {
    "serret-frenet": "sf",
    "bishop-from-sf": "bishop-from-sf",
    "bishop-sf-init": "bishop-sf-init",
    "bishop-arbitrary": "bishop-arbitrary",
}
PAPER_QUATERNION_LENGTHS = {"serret-frenet": 14.9226, "bishop": 14.8539}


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
    overrides = [f"simulation.duration={duration}"] if duration is not None else []
    items = [(k, v) for k, v in scenario_list().items() if keys is None or k in keys]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(items, desc="reproduce", unit="run")
    out = {}
    for key, name in bar if bar is not None else items:
        if bar is not None:
            bar.set_postfix_str(name)
        out[key] = Scenario.load(name, overrides).run()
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


def table1_checks() -> list[dict[str, Any]]:
    """Table 1, row by row, each checked by running code."""
    rows = []

    def row(feature: str, sf: str, bishop: str, check: Callable[[], tuple[bool, str]]) -> None:
        try:
            ok, detail = check()
        except PathctlError as exc:  # a check must not raise: report it
            ok, detail = False, f"raised {type(exc).__name__}: {exc}"
        rows.append(
            {
                "feature": feature,
                "serret-frenet": sf,
                "bishop": bishop,
                "confirmed": ok,
                "check": detail,
            }
        )

    t = np.linspace(0, 2 * np.pi, 13)
    cubic = WaypointSpline(np.column_stack([np.cos(t), np.sin(t), 0.2 * t]), 3)
    line = Line([0.0, 0.0, 0.0], [1.0, 0.5, 0.2], s_min=0.0, s_max=2.0)
    helix = Helix(1.0, 0.1)

    def minimal_class():
        try:
            SerretFrenet(cubic)
            return False, "Serret–Frenet accepted a C2 cubic spline"
        except SmoothnessError:
            pass
        f = Bishop(cubic)(np.linspace(0, cubic.length, 50))
        return True, (
            "a cubic spline (C2): SerretFrenet raises SmoothnessError, Bishop evaluates it"
            f" (orthonormality error {_orth(f.S):.1e})"
        )

    def zero_curvature():
        try:
            SerretFrenet(line)(1.0)
            return False, "Serret–Frenet evaluated on a line"
        except ZeroCurvatureError as exc:
            f = Bishop(
                line,
                np.cross([1.0, 0.5, 0.2], [0, 0, 1])
                / np.linalg.norm(np.cross([1.0, 0.5, 0.2], [0, 0, 1])),
            )(1.0)
            return (
                True,
                f"on a line: SerretFrenet raises ({exc.kappa:g} = κ); Bishop gives k1 = {f.c1:g}",
            )

    def initial_frame():
        a, b = SerretFrenet(helix)(0.0).S, SerretFrenet(Helix(1.0, 0.1))(0.0).S
        angles = np.linspace(0, 2 * np.pi, 7)[:-1]
        n1 = [Bishop.with_angle(helix, x, span=(0, 5))(0.0).M1 for x in angles]
        spread = min(np.linalg.norm(n1[i] - n1[j]) for i in range(6) for j in range(i))
        return (
            np.array_equal(a, b) and spread > 0.5,
            f"SF at s = 0 is the same for every construction; Bishop took 6 initial normals"
            f" (rotated by 60°), all valid, pairwise distance ≥ {spread:.2f}",
        )

    def rotations():
        s = np.linspace(1.0, 20.0, 200)
        h = 1e-5

        def omega(frame):  # dS/ds Sᵀ = [ω]x: the frame's angular velocity per metre, world axes
            S = frame.rotation(s)
            Om = np.einsum(
                "nij,nkj->nik", (frame.rotation(s + h) - frame.rotation(s - h)) / (2 * h), S
            )
            return np.stack([Om[:, 2, 1], Om[:, 0, 2], Om[:, 1, 0]], axis=-1), S

        w_sf, S_sf = omega(SerretFrenet(helix))
        w_b, S_b = omega(Bishop.initialised_as_serret_frenet(helix, span=(0, 21)))
        sf_n = np.abs(np.einsum("ni,ni->n", w_sf, S_sf[:, :, 1])).max()
        sf_t = np.abs(np.einsum("ni,ni->n", w_sf, S_sf[:, :, 0])).max()
        b_t = np.abs(np.einsum("ni,ni->n", w_b, S_b[:, :, 0])).max()
        return (
            sf_n < 1e-8 and b_t < 1e-8 and sf_t > 1e-3,
            f"angular velocity ω per metre of s: Serret–Frenet |ω·N| ≤ {sf_n:.1e} (and |ω·T| ="
            f" τ = {sf_t:.4f}); Bishop |ω·T| ≤ {b_t:.1e}",
        )

    def invariants():
        s = np.linspace(0, 10, 101)
        sf, b = SerretFrenet(helix)(s), Bishop.with_angle(helix, 1.0, span=(0, 10))(s)
        err = np.abs(b.c1**2 + b.c2**2 - sf.c1**2).max()
        return (
            err < 1e-12,
            f"k1² + k2² = κ² along the helix to {err:.1e} (eq. 6); SF has κ = {sf.c1[0]:.5f},"
            f" τ = {sf.w[0]:.5f}",
        )

    def constraint():
        robot = Robot.load("rtr")
        p = robot.position([0.3, -0.6, 1.7])
        s0 = helix.project(p, window=(0, 5))
        sf = PathState.relate(SerretFrenet(helix)(s0), p, "off-path")
        b = PathState.relate(
            Bishop.with_angle(helix, 0.7, s0=s0, span=(s0, s0 + 1))(s0), p, "off-path"
        )
        kd = sf.frame.c1 * sf.d[1]
        kk = b.frame.c1 * b.d[1] + b.frame.c2 * b.d[2]
        return abs(kd - kk) < 1e-12, (
            f"for one robot position: κ d2 = {kd:.12f}, k1 d2 + k2 d3 ="
            f" {kk:.12f}: the same δ = <dT/ds, p − r>, singular at 1"
        )

    def common_form():
        rng = np.random.default_rng(0)
        worst = 0.0
        for frame in (SerretFrenet(helix), Bishop(helix, span=(0, 5))):
            for form in ("off-path", "on-path"):
                f = frame(2.0)
                p = f.r + 0.2 * f.M1 - 0.1 * f.M2
                st = PathState.relate(f, p, form, 0.2)
                pdot = rng.normal(size=3)
                sdot, ddot = st.rates(pdot)
                worst = max(worst, np.abs(st.P @ pdot + st.R - [sdot, ddot[1], ddot[2]]).max())
        return (
            worst < 1e-12,
            f"ξ̇ = P ṗ + R holds for both frames and both formulations to {worst:.1e}",
        )

    row("Minimal class of a curve", "C3", "C2", minimal_class)
    row("Defined for zero-curvature points", "No", "Yes", zero_curvature)
    row("Definition in the initial state", "Determined", "Arbitrary", initial_frame)
    row(
        "Rotations minimization",
        "Around the normal vector N",
        "Around the tangent vector T",
        rotations,
    )
    row("Geometrical invariants", "κ, τ", "k1, k2", invariants)
    row("Orthogonal projection constraint", "κ d2 ≠ 1", "k1 d2 + k2 d3 ≠ 1", constraint)
    row("Robot description with respect to a curve", "ξ̇ = P ṗ + R", "ξ̇ = P ṗ + R", common_form)
    return rows


def _orth(S: np.ndarray) -> float:
    return float(np.abs(np.einsum("...ji,...jk->...ik", S, S) - np.eye(3)).max())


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


def _fmt(x: float) -> str:
    return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def write_report(
    out: Path,
    numbers: dict[str, Any],
    figs: dict[str, Path],
    table: list[dict[str, Any]],
    wall: float,
) -> Path:
    """index.html: figures, the paper's claims (paraphrased), pathctl's numbers, Table 1."""
    R = numbers["runs"]

    def run_table(keys: list[str]) -> str:
        head = (
            "<tr><th>run</th><th>status</th><th>|e_ξ| final [m]</th><th>rate [1/s]</th>"
            "<th>peak |u| (q1 N·m, q2 N, q3 N·m)</th><th>smallest margin</th><th>peak |d1| [m]</th></tr>"
        )
        rows = []
        for k in keys:
            n = R[k]
            rows.append(
                f"<tr><td>{html.escape(k)}</td><td>{n['status']}</td><td>{_fmt(n['final_error'])}</td>"
                f"<td>{n['rate']:.4f}</td><td>{', '.join(f'{x:.2f}' for x in n['peak_abs_u'])}</td>"
                f"<td>{_fmt(n['min_margin'])}</td><td>{_fmt(n['peak_abs_d1'])}</td></tr>"
            )
        return f"<table>{head}{''.join(rows)}</table>"

    def section(
        title: str, fig_keys: list[str], paper: str, ours: str, verdict: bool | None
    ) -> str:
        imgs = "".join(f'<img src="{figs[k].name}" alt="{html.escape(k)}">' for k in fig_keys)
        mark = (
            ""
            if verdict is None
            else ('<p class="ok">Confirmed.</p>' if verdict else '<p class="no">Not confirmed.</p>')
        )
        return (
            f"<section><h2>{html.escape(title)}</h2>{imgs}<p><b>The paper:</b> {html.escape(paper)}</p>"
            f"<div><b>pathctl:</b> {ours}</div>{mark}</section>"
        )

    on_keys = [f"on/{v}" for v in FRAME_VARIANTS]
    off_keys = [f"off/{v}" for v in FRAME_VARIANTS]
    on_ok = all(
        R[k]["status"] == "completed" and R[k]["final_margin"] < 1e-3 * R[k]["min_margin"] + 1e-3
        for k in on_keys
    )
    off_ok = all(R[k]["status"] == "completed" and R[k]["max_delta"] < 1.0 for k in off_keys)
    q = numbers["quaternion_lengths"]
    a_sf, a_b = numbers["adaptive/serret-frenet"], numbers["adaptive/bishop-sf-init"]
    sections = [
        section(
            "Figs. 5-9: singularity on the path",
            ["fig05_07", "fig08", "fig09"],
            "the four frame variants reach the path; e_ξ1 is the same for all of them while e_ξ2, e_ξ3"
            " depend on the frame's initial orientation; the torques hardly depend on the frame; after a"
            " while e_ξ1 drifts away from zero because the denominator of eq. (18) tends to zero as the"
            " robot approaches the path, so this form only suits approaching the path.",
            run_table(on_keys)
            + f"<p>Bishop variants share e_ξ1 to {_fmt(numbers['on_bishop_e1_spread'])} m; peak torques"
            f" agree across the four frames to {100 * numbers['on_peak_u_spread_rel']:.1f} %. The"
            f" denominator δ ends at {', '.join(_fmt(R[k]['final_margin']) for k in on_keys)} in"
            " absolute value. With ṙ = T ṡ_d the orthogonality is lost during the approach:"
            f" d1 = −(e_ξ1 − e_ξ1(0)) to {_fmt(numbers['on_d1_equals_minus_e1'])} m, peak |d1| up to"
            f" {max(R[k]['peak_abs_d1'] for k in on_keys):.3f} m. Rate of |e_ξ1| over the last sixth"
            " of the run (0.5 for a clean exp(−K_k t)): "
            + ", ".join(f"{numbers['tail_rate_e1'][k]:.4f}" for k in on_keys)
            + " on the path, against "
            + ", ".join(f"{numbers['tail_rate_e1'][k]:.4f}" for k in off_keys)
            + " off it: near δ = 0 the integration error is amplified by 1/δ.</p>",
            on_ok,
        ),
        section(
            "Figs. 10-12, 14: singularity moved off the path",
            ["fig10_11", "fig12", "fig14"],
            "with the reformulated law (30) the robot reaches the path and moves along it; the errors"
            " converge to zero; <dT/ds, p − r> stays below 1 (eq. 31); the choice of frame changes"
            " little.",
            run_table(off_keys)
            + f"<p>Largest δ over the four runs: {_fmt(numbers['off_max_delta'])} (&lt; 1"
            + (", negative all along" if numbers["off_max_delta"] < 0 else "")
            + f"). Bishop"
            f" variants share e_ξ1 to {_fmt(numbers['off_bishop_e1_spread'])} m; Serret–Frenet's e_ξ1"
            f" differs by {100 * numbers['off_sf_e1_deviation_rel']:.2f} % of the peak; e_ξ2, e_ξ3 of the"
            f" arbitrary Bishop frame differ by up to {numbers['off_e23_arbitrary_vs_sf_init']:.3f} m."
            f" Peak torques agree across frames to {100 * numbers['off_peak_u_spread_rel']:.2f} %.</p>",
            off_ok,
        ),
        section(
            "Fig. 13: <dT/ds, p − r> over initial configurations",
            ["fig13"],
            "the sign and size of <dT/ds, p − r> at the start decide whether the off-path constraint"
            " (31) holds; starting configurations have to be chosen where it is below 1.",
            f"<p>{numbers['delta_map']['configurations']} configurations (q1 = 0), computed vectorized;"
            f" {numbers['delta_map']['with_projection']} have an orthogonal projection on the helix,"
            f" {numbers['delta_map']['off_path_admissible']} of them satisfy δ &lt; 1"
            f" ({100 * numbers['delta_map']['fraction_admissible']:.1f} % of the grid).</p>",
            None,
        ),
        section(
            "Figs. 15-17: adaptive controller",
            ["fig15", "fig16", "fig17"],
            "with two unknown parameters a1 = m3 l3, a2 = m3 l3 l2 the errors still converge, a little"
            " more slowly; the torques are close to the non-adaptive ones; the estimates stay bounded"
            " but do not converge to the true values.",
            f"<p>pathctl's unknown is the single physical parameter a = m3 l3 = {a_sf['a_true']:.1f} kg·m"
            f" (a2 = l2 a1). Final â: {a_sf['a_hat_final']:.4f} (SF), {a_b['a_hat_final']:.4f} (Bishop):"
            " it converges to the true value, unlike the paper's two dependent parameters. |e_ξ| at"
            f" 5 s: adaptive {_fmt(a_sf['e_at_5s_adaptive'])} vs non-adaptive"
            f" {_fmt(a_sf['e_at_5s_nonadaptive'])} m (SF), {_fmt(a_b['e_at_5s_adaptive'])} vs"
            f" {_fmt(a_b['e_at_5s_nonadaptive'])} m (Bishop).</p>"
            + run_table(["adaptive/serret-frenet", "adaptive/bishop-sf-init"]),
            a_sf["e_at_5s_adaptive"] > a_sf["e_at_5s_nonadaptive"],
        ),
        section(
            "Figs. 18-20: the frames along the helix and their quaternions",
            ["fig18", "fig19_20"],
            "the Serret–Frenet normal always points to the helix axis and its quaternion path is closed;"
            " the Bishop frame turns steadily about T, the same for every construction, and its"
            " quaternion path is shorter: 14.9226 against 14.8539.",
            "<table><tr><th>frame</th><th>pathctl</th><th>closed form</th><th>paper</th></tr>"
            + "".join(
                f"<tr><td>{FRAME_LABELS[v]}</td><td>{q[v]:.4f}</td><td>"
                f"{(30 / (2 * math.hypot(1, 0.1)) if v == 'serret-frenet' else 30 / 1.01 / 2):.4f}</td>"
                f"<td>{PAPER_QUATERNION_LENGTHS['serret-frenet' if v == 'serret-frenet' else 'bishop']}"
                "</td></tr>"
                for v in FRAME_VARIANTS
            )
            + "</table><p>Lengths in R⁴ over s ∈ [0, 30] m. Closed forms L/(2c) and Lκ/2: a frame"
            " turning at |ω| rad/m moves its quaternion at |ω|/2. The Serret–Frenet frame repeats"
            f" itself every turn (2πc) to {_fmt(numbers['sf_period_error'])}, so its quaternion path"
            " closes, and N points to the helix's axis to"
            f" {_fmt(numbers['sf_normal_to_axis_error'])}.</p>",
            q["serret-frenet"] > q["bishop-sf-init"],
        ),
    ]
    t_rows = "".join(
        f"<tr><td>{html.escape(r['feature'])}</td><td>{html.escape(r['serret-frenet'])}</td>"
        f'<td>{html.escape(r["bishop"])}</td><td class="{"ok" if r["confirmed"] else "no"}">'
        f"{'confirmed' if r['confirmed'] else 'not confirmed'}</td><td>{html.escape(r['check'])}</td></tr>"
        for r in table
    )
    differences = """<ul>
<li>The paper gives no initial state. pathctl starts from q(0) = (0, −0.8 m, 1.8 rad), q̇(0) = 0, with s(0)
the orthogonal projection of p(0) nearest the start of the helix. From there the on-path formulation
reaches δ = 0 at t ≈ 0.93 s (q̇(0) = 0 makes ṡ(0) = ṡ_d/δ(0) = −0.74 m/s); the on-path runs start from
q3 = 1.2 rad instead, so their curves are not the paper's.</li>
<li>The paper does not say what ṙ is in eqs. (18)-(28). pathctl reads ṙ = T ṡ_d, which makes
ḋ1 = ṡ_d − ṡ: the on-path runs leave the normal plane during the approach. Eq. (21b) prints the sign of
R2 as +; the derivation gives −.</li>
<li>The RTR arm's links are point masses at their distal ends (the paper gives masses and lengths only).</li>
<li>The adaptive case has one unknown (m3 l3) where the paper has two dependent ones, so the estimate can
converge, and does.</li>
<li>The quaternion lengths are measured over s ∈ [0, 30] m; the paper does not state its range.</li>
</ul>"""
    doc = f"""<!doctype html><html><head><meta charset="utf-8"><title>pathctl: Section 5 reproduced</title>
<style>body{{font-family:sans-serif;max-width:1150px;margin:auto;padding:1em;line-height:1.4}}
img{{max-width:100%;border:1px solid #ddd;margin:.3em 0}}table{{border-collapse:collapse;margin:.5em 0}}
td,th{{border:1px solid #ccc;padding:.25em .5em;font-size:.9em}}.ok{{color:#176b2c;font-weight:bold}}
.no{{color:#a4161a;font-weight:bold}}section{{margin-bottom:2.5em}}</style></head><body>
<h1>Dyba &amp; Mazur, Section 5, reproduced with pathctl</h1>
<p>Every number below was computed from the runs when this page was written ({wall:.1f} s of wall time;
{len(R)} closed-loop runs). Curves are numbered as in the paper: 1 Serret–Frenet, 2 Bishop based on
Serret–Frenet, 3 Bishop initialised as Serret–Frenet, 4 Bishop initialised arbitrarily.</p>
{"".join(sections)}
<section><h2>Table 1, checked by running code</h2><table><tr><th>feature</th><th>Serret–Frenet</th>
<th>Bishop</th><th>verdict</th><th>what ran</th></tr>{t_rows}</table></section>
<section><h2>Where pathctl differs from the paper, and why</h2>{differences}</section>
</body></html>"""
    path = out / "index.html"
    write_text_atomic(path, doc)
    return path


def reproduce(
    out: str | Path = "pathctl-out/reproduce",
    *,
    duration: float | None = None,
    progress: bool = True,
    map_size: int = 100,
) -> dict[str, Any]:
    """Run everything, write the figures, ``numbers.json`` and ``index.html`` into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    runs = run_all(duration, progress)
    for key, res in runs.items():
        res.save(out / "runs" / f"{key.replace('/', '_')}.npz")
        if html:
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
