"""The ``pathctl`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pathctl.curves import Helix
from pathctl.errors import PathctlError
from pathctl.frames import FRAME_VARIANTS, make_frame
from pathctl.orientation import frame_quaternions, trajectory_length

FRAME_LABELS = {
    "serret-frenet": "Serret–Frenet",
    "bishop-from-sf": "Bishop from Serret–Frenet",
    "bishop-sf-init": "Bishop initialised as Serret–Frenet",
    "bishop-arbitrary": "Bishop initialised arbitrarily",
}


def frames_report(a: float, b: float, s_max: float, out: Path) -> dict[str, float]:
    """Frames of the helix (eq. 57) over s in [0, s_max]: figures and quaternion lengths."""
    from pathctl.plots import plot_frames_3d, plot_quaternions

    helix = Helix(a, b)
    frames = {FRAME_LABELS[v]: make_frame(v, helix, span=(0.0, s_max)) for v in FRAME_VARIANTS}
    s = np.linspace(0.0, s_max, max(2, int(s_max * 1000) + 1))
    lengths = {label: trajectory_length(frame_quaternions(f, s)) for label, f in frames.items()}
    out.mkdir(parents=True, exist_ok=True)
    plot_frames_3d(frames, np.linspace(0.0, s_max, 2001), out / "frames_3d.png")
    plot_quaternions(frames, s, out / "frames_quaternions.png")
    print(f"helix a = {a:g} m, b = {b:g} m, s in [0, {s_max:g}] m")
    print("length of the frame's quaternion trajectory (Section 5.4):")
    for label, length in lengths.items():
        print(f"  {label:<38s} {length:.4f}")
    print(f"figures written to {out}/frames_3d.png and {out}/frames_quaternions.png")
    return lengths


def _cmd_frames(args: argparse.Namespace) -> int:
    frames_report(args.a, args.b, args.s_max, Path(args.out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pathctl",
        description="Path following for robot manipulators (Dyba & Mazur): curves, local frames,"
        " orthogonal projection, cascaded and adaptive control.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_text in [
        ("run", "run the main job (for now: the helix's frames and quaternion lengths)"),
        ("frames", "the Serret–Frenet and Bishop frames along the helix, as PNG figures"),
    ]:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--a", type=float, default=1.0, help="helix radius a in m (default 1)")
        p.add_argument("--b", type=float, default=0.1, help="helix pitch b in m (default 0.1)")
        p.add_argument("--s-max", type=float, default=30.0, help="arc length in m (default 30)")
        p.add_argument("--out", default="pathctl-out", help="output folder (default pathctl-out)")
        p.set_defaults(func=_cmd_frames)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except PathctlError as exc:
        print(f"pathctl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
