"""Matplotlib figures (written as PNG files, Agg backend: no display needed)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FuncFormatter, NullFormatter, ScalarFormatter  # noqa: E402

from pathctl.files import atomic_path  # noqa: E402
from pathctl.frames import Frame  # noqa: E402
from pathctl.frames.orientation import frame_quaternions  # noqa: E402

#: Margins (inches) of :func:`save`'s fixed layout: left, right, bottom, top, and the gaps between
#: panels (inches); room for tick labels, axis labels and titles at the sizes these figures use.
MARGINS = {"left": 0.95, "right": 0.2, "bottom": 0.55, "top": 0.35, "wgap": 0.75, "hgap": 0.45}


def _log_label(y: float, _pos=None) -> str:
    """A log axis' tick label as plain text (1e-06): no mathtext to typeset at every draw."""
    if not (y > 0 and math.isfinite(y)):
        return ""
    e = math.log10(y)
    return f"1e{round(e):d}" if abs(e - round(e)) < 1e-9 else ""


def _layout(fig) -> None:
    """A fixed layout in inches (:data:`MARGINS`) instead of tight_layout, which renders the whole
    figure once more to measure it; log axes get plain tick labels."""
    w, h = fig.get_size_inches()
    grids = {ax.get_subplotspec().get_gridspec() for ax in fig.axes if ax.get_subplotspec()}
    rows = max((g.nrows for g in grids), default=1)
    cols = max((g.ncols for g in grids), default=1)
    m = MARGINS
    top = m["top"]
    fig.subplots_adjust(
        left=m["left"] / w,
        right=1.0 - m["right"] / w,
        bottom=m["bottom"] / h,
        top=1.0 - top / h,
        wspace=m["wgap"] * cols / max(w - m["left"] - m["right"] - m["wgap"] * (cols - 1), 1e-3),
        hspace=m["hgap"] * rows / max(h - m["bottom"] - top - m["hgap"] * (rows - 1), 1e-3),
    )
    for ax in fig.axes:
        if ax.get_title():  # a title at a set height is not moved at draw time (which measures
            # the whole axes once more to clear its tick labels)
            ax.set_title(ax.get_title(), y=1.0, fontsize=ax.title.get_fontsize())
        if ax.get_yscale() == "log":
            ax.yaxis.set_major_formatter(FuncFormatter(_log_label))
            ax.yaxis.set_minor_formatter(NullFormatter())
        elif ax.name != "3d" and isinstance(ax.yaxis.get_major_formatter(), ScalarFormatter):
            # no "1e-10+1" offsets; -0.000150 as -1.5 with a x1e-4 at the top
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)


def save(fig, path: Path) -> Path:
    """Lay out (:func:`_layout`), write as PNG (atomically: :func:`pathctl.files.atomic_path`) and
    close ``fig``."""
    _layout(fig)
    try:
        with atomic_path(path, suffix=".png") as tmp:
            # zlib level 1: a quarter of the encoding time of the default 6, files ~20% larger
            fig.savefig(tmp, dpi=110, format="png", pil_kwargs={"compress_level": 1})
    finally:
        plt.close(fig)
    return Path(path)


#: Colours of the frame axes, as in the paper's Fig. 18: T red, first normal blue, second green.
AXIS_COLOURS = ("tab:red", "tab:blue", "tab:green")


def plot_frames_3d(
    frames: Mapping[str, Frame], s: np.ndarray, path: Path, *, triads: int = 24, scale: float = 0.3
) -> Path:
    """Fig. 18: the curve with the frame's triads drawn at ``triads`` values of s, one panel each."""
    n = len(frames)
    fig = plt.figure(figsize=(4.2 * n, 4.6))
    marks = np.linspace(s[0], s[-1], triads)
    for k, (label, frame) in enumerate(frames.items()):
        ax = fig.add_subplot(1, n, k + 1, projection="3d")
        r = frame.curve(s)
        ax.plot(*r.T, color="0.3", lw=1.0)
        f = frame(marks)
        for axis in range(3):
            ax.quiver(
                *f.r.T,
                *(scale * f.S[:, :, axis]).T,
                color=AXIS_COLOURS[axis],
                lw=1.2,
                label=frame.axis_names[axis],
            )
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(loc="upper left", fontsize=8)
    return save(fig, path)


def plot_quaternions(frames: Mapping[str, Frame], s: np.ndarray, path: Path) -> Path:
    """Figs. 19-20: quaternion trajectories in the unit ball (real part dropped) and components."""
    fig = plt.figure(figsize=(13, 5.5))
    grid = fig.add_gridspec(2, 4)
    ball = fig.add_subplot(grid[:, :2], projection="3d")
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, np.pi, 20))
    ball.plot_wireframe(
        np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", lw=0.4
    )
    comps = [fig.add_subplot(grid[j // 2, 2 + j % 2]) for j in range(4)]
    for k, (label, frame) in enumerate(frames.items()):
        q = frame_quaternions(frame, s)
        ball.plot(*q[:, 1:].T, lw=1.5, color=f"C{k}", label=_label(k, label, frames))
        for j, ax in enumerate(comps):
            ax.plot(s, q[:, j], color=f"C{k}", lw=1.0, ls=("-", "--", "-.", ":")[k % 4])
    ball.set_title("quaternion vector part (x, y, z)")
    ball.legend(fontsize=8, loc="upper left")
    for j, ax in enumerate(comps):
        ax.set_ylabel(f"q_{'wxyz'[j]}")
        ax.set_ylim(-1.05, 1.05)
        ax.grid(alpha=0.3)
        if j >= 2:
            ax.set_xlabel("s [m]")
    return save(fig, path)


def _label(k: int, label: str, runs: Mapping) -> str:
    """A run's legend entry: its name, numbered when several runs share the figure."""
    return f"{k + 1} – {label}" if len(runs) > 1 else label


def _runs(runs) -> dict:
    from pathctl.sim.results import Results

    return {"run": runs} if isinstance(runs, Results) else dict(runs)


def _zoom_limits(t: np.ndarray, y: np.ndarray, t_from: float) -> tuple[float, float]:
    tail = y[t >= t_from]
    lo, hi = float(tail.min()), float(tail.max())
    pad = 0.1 * (hi - lo) + 1e-12
    return lo - pad, hi + pad


def plot_errors(runs, path: Path, *, zoom_from: float | None = None) -> Path:
    """Figs. 5-7 and 10: e_ξ1 = s - s_d, e_ξ2, e_ξ3 over time, with a zoomed view of the tail."""
    runs = _runs(runs)
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex="col")
    names = ("e_ξ1 = s − s_d [m]", "e_ξ2 = d2 − d2d [m]", "e_ξ3 = d3 − d3d [m]")
    for k, (label, res) in enumerate(runs.items()):
        t, e = res["t"], res["e_xi"]
        t0 = zoom_from if zoom_from is not None else t[-1] / 3
        for i in range(3):
            for ax in axes[i]:
                ax.plot(t, e[:, i], color=f"C{k}", lw=1.2, label=_label(k, label, runs))
            if k == 0 and t[-1] > t0:  # a run stopped at its start has no tail to zoom on
                axes[i, 1].set_xlim(t0, t[-1])
            lo, hi = _zoom_limits(t, e[:, i], t0)
            cur = axes[i, 1].get_ylim() if k else (lo, hi)
            axes[i, 1].set_ylim(min(cur[0], lo), max(cur[1], hi))
    for i in range(3):
        axes[i, 0].set_ylabel(names[i])
        for ax in axes[i]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("path following errors")
    axes[0, 1].set_title("zoomed view")
    axes[2, 0].set_xlabel("t [s]")
    axes[2, 1].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    return save(fig, path)


def _per_joint(runs, path: Path, key: str, kind: str, unit, title: str) -> Path:
    """``key`` (t x nv) per joint over time, one panel each, with the arm's ``kind`` limits
    (dashed) where the data come within half of them; ``unit(joint_unit)`` names the unit."""
    runs = _runs(runs)
    first = next(iter(runs.values()))
    n = first[key].shape[1]
    joints = first.meta.get("joint_names") or [f"q{i + 1}" for i in range(n)]
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.1 * n + 0.6), sharex=True, squeeze=False)
    for k, (label, res) in enumerate(runs.items()):
        for i in range(n):
            axes[i, 0].plot(
                res["t"], res[key][:, i], color=f"C{k}", lw=1.2, label=_label(k, label, runs)
            )
    units = first.meta.get("joint_units") or ["rad"] * n
    limit = (first.meta.get("limits") or {}).get(kind) or [None] * n
    for i in range(n):
        peak = max(float(np.abs(res[key][:, i]).max()) for res in runs.values())
        if limit[i] is not None and peak > 0.5 * limit[i]:  # a limit near the data: drawn
            for bound in (-limit[i], limit[i]):
                axes[i, 0].axhline(bound, color="tab:red", ls="--", lw=0.9)
        axes[i, 0].set_ylabel(f"{key} {i + 1} ({joints[i]}) [{unit(units[i])}]", fontsize=8)
        axes[i, 0].grid(alpha=0.3)
    axes[0, 0].set_title(title)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    return save(fig, path)


def plot_controls(runs, path: Path) -> Path:
    """Figs. 8, 14 and 16: control forces u_i over time, one panel per joint, with the effort
    limits (dashed) where the forces come within half of them."""
    force = {"m": "N"}.get
    return _per_joint(
        runs, path, "u", "effort", lambda u: force(u, "N·m"), "control torques [N·m] and forces [N]"
    )


def plot_velocities(runs, path: Path) -> Path:
    """Joint velocities q̇_i over time, one panel per joint, with the velocity limits (dashed)
    where they come within half of them: what the limits' time scaling keeps."""
    return _per_joint(
        runs, path, "qdot", "velocity", lambda u: f"{u}/s", "joint velocities [rad/s] and [m/s]"
    )


def plot_singularity(runs, path: Path) -> Path:
    """Figs. 9 and 12: <dT/ds, p − r>, the margin to the orthogonal singularity, and |d1|."""
    runs = _runs(runs)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    on_path = any(res.meta.get("formulation") == "on-path" for res in runs.values())
    for k, (label, res) in enumerate(runs.items()):
        t = res["t"]
        kw = dict(color=f"C{k}", lw=1.2, label=_label(k, label, runs))
        axes[0].plot(t, res["delta"], **kw)
        if on_path:  # the margin |δ| goes to 0: a log scale shows how close
            axes[1].semilogy(t, np.maximum(res["margin"], 1e-300), **kw)
        else:  # 1 − δ from 0 (the singularity) up: an axis from 0, no offset to read
            axes[1].plot(t, res["margin"], **kw)
            top = float(np.nanmax(res["margin"])) if np.isfinite(res["margin"]).any() else 1.0
            axes[1].set_ylim(0.0, max(1.05 * top, 1.05, axes[1].get_ylim()[1] if k else 0.0))
        axes[2].semilogy(t, np.maximum(np.abs(res["d"][:, 0]), 1e-300), **kw)
    axes[0].set_ylabel("<dT/ds, p − r> [-]")
    axes[0].axhline(1.0, color="k", ls=":", lw=0.8)
    axes[0].axhline(0.0, color="k", lw=0.5)
    axes[1].set_ylabel("margin [-]")
    axes[1].set_title(
        "distance to the orthogonal singularity: 1 − δ (off-path), |δ| (on-path)", fontsize=9
    )
    axes[2].set_ylabel("|d1| = |<T, p − r>| [m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return save(fig, path)


def plot_convergence(runs, path: Path) -> Path:
    """|e_ξ| (m) on a log scale over time: an exponential convergence is a straight line, its
    slope the rate (eq. 41 with Kk = k I: e^(-k t)), and the floor shows the integrator's."""
    runs = _runs(runs)
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for k, (label, res) in enumerate(runs.items()):
        e = np.linalg.norm(res["e_xi"], axis=1)
        ax.semilogy(res["t"], np.maximum(e, 1e-300), color=f"C{k}", lw=1.2, label=f"{label}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|e_ξ| [m]")
    ax.set_title("path following error, log scale (exponential convergence: a straight line)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save(fig, path)


def plot_joints(results, path: Path) -> Path:
    """q_i(t) per joint against its position limits (dashed), in rad or m."""
    q, t = results["q"], results["t"]
    joints = results.meta.get("joint_names") or [f"q{i + 1}" for i in range(q.shape[1])]
    units = results.meta.get("joint_units") or ["rad"] * len(joints)
    limits = {name: (i, lo, hi) for name, i, lo, hi in results.meta.get("position_limits", [])}
    n = len(joints)
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for j, name in enumerate(joints):
        ax = axes[j, 0]
        i, lo, hi = limits.get(name, (j if q.shape[1] == n else None, None, None))
        if i is None:  # a continuous joint of a model with nq != nv: (cos, sin) are not plotted
            ax.text(0.5, 0.5, "continuous joint (no limits)", ha="center", transform=ax.transAxes)
        else:
            ax.plot(t, q[:, i], color="C0", lw=1.2)
            if lo is not None:
                for bound in (lo, hi):
                    ax.axhline(bound, color="tab:red", ls="--", lw=0.9)
                outside = (q[:, i] < lo) | (q[:, i] > hi)
                if outside.any():
                    ax.plot(t[outside], q[outside, i], ".", color="tab:red", ms=3)
        ax.set_ylabel(f"{name} [{units[j]}]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].set_title("joint positions and their limits (dashed; red dots: outside)")
    axes[-1, 0].set_xlabel("t [s]")
    return save(fig, path)


def plot_path(results, path: Path) -> Path:
    """The guidance point p(t) against the path points r(s(t)) it follows: a 3-D view and a top
    view (x, y), in m."""
    p, r = results["p"], results["r"]
    fig = plt.figure(figsize=(12, 5.2))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot(*r.T, color="0.3", lw=1.4, label="path r(s)")
    ax3.plot(*p.T, color="tab:orange", lw=1.0, label="guidance point p")
    ax3.plot(*p[0], "o", color="tab:orange", ms=5)
    both = np.vstack([r, p])
    centre = 0.5 * (both.min(axis=0) + both.max(axis=0))
    half = max(0.5 * float(np.ptp(both, axis=0).max()), 1e-3)
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        axis.get_major_formatter().set_useOffset(False)
    # equal scales on a cube around the points: a planar track stays flat
    ax3.set_xlim(centre[0] - half, centre[0] + half)
    ax3.set_ylim(centre[1] - half, centre[1] + half)
    ax3.set_zlim(centre[2] - half, centre[2] + half)
    ax3.set_box_aspect((1.0, 1.0, 1.0))
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title("3-D view")
    ax3.legend(fontsize=8, loc="upper left")
    top = fig.add_subplot(1, 2, 2)
    top.plot(r[:, 0], r[:, 1], color="0.3", lw=1.4, label="path r(s)")
    top.plot(p[:, 0], p[:, 1], color="tab:orange", lw=1.0, label="guidance point p")
    top.plot(p[0, 0], p[0, 1], "o", color="tab:orange", ms=5, label="p(0)")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("top view")
    top.grid(alpha=0.3)
    top.legend(fontsize=8)
    return save(fig, path)


def plot_tool(results, path: Path) -> Path:
    """Where the tool is against the path, after a run: the along-path offset d1 = <T, p − r>
    (mm, signed: negative behind the virtual object, as a tool that backs off at the start), and
    for a pose task the orientation error |e_o| (°)."""
    t = results["t"]
    pose = "e_o" in results.arrays
    fig, axes = plt.subplots(2 if pose else 1, 1, figsize=(10, 5.6 if pose else 3.2), sharex=True)
    axes = np.atleast_1d(axes)
    axes[0].plot(t, 1e3 * results["d"][:, 0], color="C0", lw=1.2)
    axes[0].axhline(0.0, color="k", lw=0.5)
    axes[0].set_ylabel("d1 = <T, p − r> [mm]")
    axes[0].set_title(
        "the tool along the path: ahead (+) or behind (−) the virtual object", fontsize=9
    )
    if pose:
        e_o = np.degrees(np.linalg.norm(results["e_o"], axis=1))
        axes[1].plot(t, e_o, color="C1", lw=1.2)
        axes[1].set_ylabel("|e_o| [°]")
        axes[1].set_title("the tool's orientation error", fontsize=9)
    axes[-1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    return save(fig, path)


def plot_run(results, out: Path, part: int = 0, parts: int = 1) -> list[Path]:
    """The standard figures of one run, written into ``out``: the errors (linear and log), the
    controls, the singularity margin, the joints against their limits, the path views, and the
    tool's along-path offset and orientation error. With
    ``parts`` > 1, only the ``part``-th share of them (k = 0 .. parts - 1; the shares take about
    the same time to draw), so that separate processes can draw them side by side."""
    if not (isinstance(parts, int) and parts >= 1 and 0 <= part < parts):
        raise ValueError(f"part must be in 0 .. parts - 1 with parts >= 1, got {part} of {parts}")
    out.mkdir(parents=True, exist_ok=True)
    label = str(results.meta.get("scenario_name", "run"))
    runs = {label: results}
    figures = {
        "errors.png": lambda path: plot_errors(runs, path),
        "convergence.png": lambda path: plot_convergence(runs, path),
        "controls.png": lambda path: plot_controls(runs, path),
        "velocities.png": lambda path: plot_velocities(runs, path),
        "singularity.png": lambda path: plot_singularity(runs, path),
        "joints.png": lambda path: plot_joints(results, path),
        "path.png": lambda path: plot_path(results, path),
        "tool.png": lambda path: plot_tool(results, path),
    }
    dealt = sorted(figures, key=lambda name: _SLOWEST_FIRST.index(name))  # the slowest first
    mine = set(dealt[part::parts])
    return [draw(out / name) for name, draw in figures.items() if name in mine]


#: plot_run's figures by the time they take to draw (a 30-s run), for dealing them out (a
#: figure missing here fails at once, in every call, rather than going undrawn in a share).
_SLOWEST_FIRST = (
    "errors.png",
    "singularity.png",
    "joints.png",
    "path.png",
    "convergence.png",
    "tool.png",
    "controls.png",
    "velocities.png",
)


def plot_signal(
    runs,
    path: Path,
    values,
    ylabel: str,
    title: str,
    *,
    zoom_from: float | None = None,
    hlines: tuple[float, ...] = (),
) -> Path:
    """One scalar signal per run over time (``values(results)`` gives it), with a zoomed view."""
    runs = _runs(runs)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for k, (label, res) in enumerate(runs.items()):
        t, y = res["t"], np.asarray(values(res))
        t0 = zoom_from if zoom_from is not None else t[-1] / 3
        for ax in axes:
            ax.plot(t, y, color=f"C{k}", lw=1.2, label=_label(k, label, runs))
        axes[1].set_xlim(t0, t[-1])
        lo, hi = _zoom_limits(t, y, t0)
        cur = axes[1].get_ylim() if k else (lo, hi)
        axes[1].set_ylim(min(cur[0], lo), max(cur[1], hi))
    for ax in axes:
        for h in hlines:
            ax.axhline(h, color="k", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
        ax.set_xlabel("t [s]")
    axes[0].set_ylabel(ylabel)
    axes[0].set_title(title, fontsize=10)
    axes[1].set_title("zoomed view", fontsize=10)
    axes[0].legend(fontsize=8)
    return save(fig, path)


def plot_delta_map(q2, q3, delta, path: Path, *, marks=None) -> Path:
    """Fig. 13: <dT/ds, p − r> over a grid of initial configurations (q2, q3), q1 = 0."""
    fig, ax = plt.subplots(figsize=(8, 6))
    finite = delta[np.isfinite(delta)]
    lim = float(np.nanpercentile(np.abs(finite), 99)) if finite.size else 1.0
    mesh = ax.pcolormesh(q3, q2, delta, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="auto")
    fig.colorbar(mesh, ax=ax, label="<dT/ds, p − r> (δ)")
    ax.contour(q3, q2, delta, levels=[0.0], colors="k", linewidths=1.0, linestyles="--")
    ax.contour(q3, q2, delta, levels=[1.0], colors="k", linewidths=1.6)
    for k, (label, (x, y)) in enumerate((marks or {}).items()):
        ax.plot(x, y, "o", ms=7, mfc="gold", mec="k")
        ax.annotate(
            label,
            (x, y),
            xytext=(8, 10 - 24 * k),
            textcoords="offset points",
            fontsize=9,
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8},
        )
    ax.set_xlabel("q3 [rad]")
    ax.set_ylabel("q2 [m]")
    ax.set_title(
        "δ at the start, q1 = 0 (dashed: δ = 0, singular on the path; solid: δ = 1,"
        " singular\noff the path; the pattern repeats with the helix's pitch)",
        fontsize=9,
    )
    return save(fig, path)
