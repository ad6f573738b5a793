"""Matplotlib figures (written as PNG files, Agg backend: no display needed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pathctl.frames import Frame  # noqa: E402
from pathctl.orientation import frame_quaternions  # noqa: E402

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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
        ball.plot(*q[:, 1:].T, lw=1.5, color=f"C{k}", label=f"{k + 1} – {label}")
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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
