"""The reproduction's ``index.html``: the page is ``templates/report.html`` (the paper's claims,
paraphrased, and where pathctl differs), filled with the figures and the numbers measured."""

from __future__ import annotations

import html
import math
from pathlib import Path
from string import Template
from typing import Any

from pathctl.files import write_text_atomic
from pathctl.frames import FRAME_LABELS, FRAME_VARIANTS

PAPER_QUATERNION_LENGTHS = {"serret-frenet": 14.9226, "bishop": 14.8539}
"""Section 5.4's lengths of the frames' quaternion trajectories."""

RUN_COLUMNS = (
    "run",
    "status",
    "|e_ξ| final [m]",
    "rate [1/s]",
    "peak |u| (q1 N·m, q2 N, q3 N·m)",
    "smallest margin",
    "peak |d1| [m]",
)


def _fmt(x: float) -> str:
    return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def _row(cells: list[str], tag: str = "td") -> str:
    return "<tr>" + "".join(f"<{tag}>{c}</{tag}>" for c in cells) + "</tr>"


def _table(head: list[str], rows: list[list[str]]) -> str:
    return (
        "<table>"
        + _row([html.escape(h) for h in head], "th")
        + "".join(map(_row, rows))
        + "</table>"
    )


def _runs_table(runs: dict[str, Any], keys: list[str]) -> str:
    rows = []
    for k in keys:
        n = runs[k]
        rows.append(
            [
                html.escape(k),
                n["status"],
                _fmt(n["final_error"]),
                f"{n['rate']:.4f}",
                ", ".join(f"{x:.2f}" for x in n["peak_abs_u"]),
                _fmt(n["min_margin"]),
                _fmt(n["peak_abs_d1"]),
            ]
        )
    return _table(list(RUN_COLUMNS), rows)


def _verdict(ok: bool) -> str:
    return '<p class="ok">Confirmed.</p>' if ok else '<p class="no">Not confirmed.</p>'


def _images(figs: dict[str, Path], keys: list[str]) -> str:
    return "".join(f'<img src="{figs[k].name}" alt="{html.escape(k)}">' for k in keys)


def _on_path(numbers: dict[str, Any]) -> tuple[str, bool]:
    R = numbers["runs"]
    on = [f"on/{v}" for v in FRAME_VARIANTS]
    off = [f"off/{v}" for v in FRAME_VARIANTS]
    rates = numbers["tail_rate_e1"]
    text = (
        _runs_table(R, on)
        + f"<p>Bishop variants share e_ξ1 to {_fmt(numbers['on_bishop_e1_spread'])} m; peak torques"
        f" agree across the four frames to {100 * numbers['on_peak_u_spread_rel']:.1f} %. The"
        f" denominator δ ends at {', '.join(_fmt(R[k]['final_margin']) for k in on)} in absolute"
        " value. With ṙ = T ṡ_d the orthogonality is lost during the approach:"
        f" d1 = −(e_ξ1 − e_ξ1(0)) to {_fmt(numbers['on_d1_equals_minus_e1'])} m, peak |d1| up to"
        f" {max(R[k]['peak_abs_d1'] for k in on):.3f} m. Rate of |e_ξ1| over the last sixth of the"
        " run (0.5 for a clean exp(−K_k t)): "
        + ", ".join(f"{rates[k]:.4f}" for k in on)
        + " on the path, against "
        + ", ".join(f"{rates[k]:.4f}" for k in off)
        + " off it: near δ = 0 the integration error is amplified by 1/δ.</p>"
    )
    ok = all(
        R[k]["status"] == "completed" and R[k]["final_margin"] < 1e-3 * R[k]["min_margin"] + 1e-3
        for k in on
    )
    return text, ok


def _off_path(numbers: dict[str, Any]) -> tuple[str, bool]:
    R = numbers["runs"]
    off = [f"off/{v}" for v in FRAME_VARIANTS]
    largest = numbers["off_max_delta"]
    text = (
        _runs_table(R, off)
        + f"<p>Largest δ over the four runs: {_fmt(largest)} (&lt; 1"
        + (", negative all along" if largest < 0 else "")
        + f"). Bishop variants share e_ξ1 to {_fmt(numbers['off_bishop_e1_spread'])} m;"
        f" Serret–Frenet's e_ξ1 differs by {100 * numbers['off_sf_e1_deviation_rel']:.2f} % of the"
        " peak; e_ξ2, e_ξ3 of the arbitrary Bishop frame differ by up to"
        f" {numbers['off_e23_arbitrary_vs_sf_init']:.3f} m. Peak torques agree across frames to"
        f" {100 * numbers['off_peak_u_spread_rel']:.2f} %.</p>"
    )
    ok = all(R[k]["status"] == "completed" and R[k]["max_delta"] < 1.0 for k in off)
    return text, ok


def _delta_map(numbers: dict[str, Any]) -> str:
    m = numbers["delta_map"]
    return (
        f"<p>{m['configurations']} configurations (q1 = 0), computed vectorized;"
        f" {m['with_projection']} have an orthogonal projection on the helix,"
        f" {m['off_path_admissible']} of them satisfy δ &lt; 1"
        f" ({100 * m['fraction_admissible']:.1f} % of the grid).</p>"
    )


def _adaptive(numbers: dict[str, Any]) -> tuple[str, bool]:
    sf, b = numbers["adaptive/serret-frenet"], numbers["adaptive/bishop-sf-init"]
    text = (
        f"<p>pathctl's unknown is the single physical parameter a = m3 l3 = {sf['a_true']:.1f} kg·m"
        f" (a2 = l2 a1). Final â: {sf['a_hat_final']:.4f} (SF), {b['a_hat_final']:.4f} (Bishop):"
        " it converges to the true value, unlike the paper's two dependent parameters. |e_ξ| at"
        f" 5 s: adaptive {_fmt(sf['e_at_5s_adaptive'])} vs non-adaptive"
        f" {_fmt(sf['e_at_5s_nonadaptive'])} m (SF), {_fmt(b['e_at_5s_adaptive'])} vs"
        f" {_fmt(b['e_at_5s_nonadaptive'])} m (Bishop).</p>"
        + _runs_table(numbers["runs"], ["adaptive/serret-frenet", "adaptive/bishop-sf-init"])
    )
    return text, sf["e_at_5s_adaptive"] > sf["e_at_5s_nonadaptive"]


def _frames(numbers: dict[str, Any]) -> tuple[str, bool]:
    q = numbers["quaternion_lengths"]
    rows = []
    for v in FRAME_VARIANTS:
        sf = v == "serret-frenet"
        closed = 30 / (2 * math.hypot(1, 0.1)) if sf else 30 / 1.01 / 2
        paper = PAPER_QUATERNION_LENGTHS["serret-frenet" if sf else "bishop"]
        rows.append([FRAME_LABELS[v], f"{q[v]:.4f}", f"{closed:.4f}", f"{paper}"])
    text = (
        _table(["frame", "pathctl", "closed form", "paper"], rows)
        + "<p>Lengths in R⁴ over s ∈ [0, 30] m. Closed forms L/(2c) and Lκ/2: a frame turning at"
        " |ω| rad/m moves its quaternion at |ω|/2. The Serret–Frenet frame repeats itself every"
        f" turn (2πc) to {_fmt(numbers['sf_period_error'])}, so its quaternion path closes, and N"
        f" points to the helix's axis to {_fmt(numbers['sf_normal_to_axis_error'])}.</p>"
    )
    return text, q["serret-frenet"] > q["bishop-sf-init"]


def _table1_rows(table: list[dict[str, Any]]) -> str:
    rows = []
    for r in table:
        mark = "ok" if r["confirmed"] else "no"
        rows.append(
            f"<tr><td>{html.escape(r['feature'])}</td><td>{html.escape(r['serret-frenet'])}</td>"
            f'<td>{html.escape(r["bishop"])}</td><td class="{mark}">'
            f"{'confirmed' if r['confirmed'] else 'not confirmed'}</td>"
            f"<td>{html.escape(r['check'])}</td></tr>"
        )
    return "\n".join(rows)


def write_report(
    out: Path,
    numbers: dict[str, Any],
    figs: dict[str, Path],
    table: list[dict[str, Any]],
    wall: float,
) -> Path:
    """Write ``out/index.html``: the figures, the paper's claims, pathctl's numbers, Table 1.

    Args:
        out: the reproduction's folder (the figures are already in it).
        numbers: what :func:`pathctl.app.reproduce.measure` measured on the runs.
        figs: figure key -> PNG file.
        table: the rows of :func:`pathctl.app.table1.table1_checks`.
        wall: the reproduction's wall time, s.

    Returns:
        The page's path.
    """
    on, on_ok = _on_path(numbers)
    off, off_ok = _off_path(numbers)
    adaptive, adaptive_ok = _adaptive(numbers)
    frames, frames_ok = _frames(numbers)
    page = Template((Path(__file__).with_name("templates") / "report.html").read_text("utf-8"))
    doc = page.substitute(
        wall=f"{wall:.1f}",
        n_runs=len(numbers["runs"]),
        on_figures=_images(figs, ["fig05_07", "fig08", "fig09"]),
        on_measured=on,
        on_verdict=_verdict(on_ok),
        off_figures=_images(figs, ["fig10_11", "fig12", "fig14"]),
        off_measured=off,
        off_verdict=_verdict(off_ok),
        map_figures=_images(figs, ["fig13"]),
        map_measured=_delta_map(numbers),
        adaptive_figures=_images(figs, ["fig15", "fig16", "fig17"]),
        adaptive_measured=adaptive,
        adaptive_verdict=_verdict(adaptive_ok),
        frames_figures=_images(figs, ["fig18", "fig19_20"]),
        frames_measured=frames,
        frames_verdict=_verdict(frames_ok),
        table1_rows=_table1_rows(table),
    )
    path = out / "index.html"
    write_text_atomic(path, doc)
    return path
