"""The ``pathctl`` command line: run, plot, scenarios, frames."""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pathctl.exceptions import PathctlError
from pathctl.files import OutputSet, check_output_file, check_writable, write_text_atomic
from pathctl.frames import FRAME_LABELS, FRAME_VARIANTS, make_frame
from pathctl.frames.orientation import frame_quaternions, trajectory_length
from pathctl.paths import Helix


def _number(kind: type, lo: float, what: str, strict: bool = True):
    """An argparse type: a finite number of ``kind`` above ``lo`` (or at least, if not strict)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if (
            not (value > lo if strict else value >= lo)
            or value != value
            or value
            in (
                float("inf"),
                float("-inf"),
            )
        ):
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
        return value

    return parse


POSITIVE_INT = _number(int, 0, "a whole number >= 1")
POSITIVE_FLOAT = _number(float, 0.0, "a positive number")
COUNT = _number(int, 0, "a whole number >= 0", strict=False)


def _import_plots() -> None:
    import pathctl.viz.plots  # noqa: F401  (matplotlib: half a second, done while the run runs)


def _plot_job(folder: Path):
    def job(results_file: str) -> None:
        from pathctl.sim.results import Results
        from pathctl.viz.plots import plot_run

        plot_run(Results.load(results_file), folder)

    return job


def _cmd_run(args: argparse.Namespace) -> int:
    from pathctl.app.background import Background
    from pathctl.app.scenario import Scenario

    scenario = Scenario.load(args.scenario, args.set)
    out = Path(args.out) if args.out else Path("pathctl-out") / scenario.name
    print(f"scenario {scenario.name}: {scenario.config.get('description', '').strip()}")
    # The run's files are staged and moved into `out` together once all are written: a run that
    # fails or is interrupted leaves the previous run's files as they were.
    with OutputSet(out) as files, contextlib.ExitStack() as stack:
        # The plots are drawn by a forked child that imports matplotlib during the run and draws
        # while this process writes animation.html (the files are the same if it cannot).
        plots = None
        if not args.no_plots:
            plots = stack.enter_context(Background(_import_plots, _plot_job(files.staging)))
        results = scenario.run(progress=not args.no_progress)
        if results.status == "interrupted":
            partial = results.save(out / "interrupted-results.npz")
            print(
                f"pathctl: {results.reason}; what was computed is in {partial}, the folder's"
                " previous results are untouched",
                file=sys.stderr,
            )
            raise _Interrupted(int(_SIGNAL))
        print(results.format_summary())
        try:
            saved = results.save(files.path("results.npz"))
            write_text_atomic(files.path("summary.json"), json.dumps(results.summary(), indent=2))
            if plots is not None:
                plots.submit(str(saved))
            if not args.no_html:
                from pathctl.app.scene import write_html

                write_html(results, files.path("animation.html"))
            if plots is not None:
                plots.join()
        except OSError as exc:
            raise PathctlError(
                f"cannot write the run's files into {out}: {exc.strerror or exc}; the folder's"
                " previous results are untouched"
            ) from exc
        staged = sorted(p.name for p in files.staging.iterdir())
    print(f"results written to {out / 'results.npz'}")
    plots = [n for n in staged if n.endswith(".png")]
    if plots:
        print("plots written to " + ", ".join(str(out / n) for n in plots))
    if "animation.html" in staged:
        print(f"3-D playback written to {out / 'animation.html'} (open it in a browser)")
    if results.status != "completed":
        print(f"pathctl: the run stopped early: {results.reason}", file=sys.stderr)
        return 1
    return 0


class _Interrupted(Exception):
    """A run ended by Ctrl-C or a termination signal (its number)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = int(signum)


def _cmd_plot(args: argparse.Namespace) -> int:
    from pathctl.sim.results import Results
    from pathctl.viz.plots import plot_run

    results = Results.load(args.result)
    out = check_writable(Path(args.out) if args.out else Path(args.result).parent)
    print(results.format_summary())
    files = plot_run(results, out)
    print("plots written to " + ", ".join(str(f) for f in files))
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from pathctl.app.scene import serve, write_html
    from pathctl.sim.results import Results

    results = Results.load(args.result)
    if args.html:
        check_output_file(args.html)
        path = write_html(
            results, args.html, robot=args.robot, frame=args.frame, speed=args.speed, fps=args.fps
        )
        print(f"3-D playback written to {path}")
        return 0
    serve(
        results,
        robot=args.robot,
        frame=args.frame,
        speed=args.speed,
        fps=args.fps,
        open_browser=args.open,
        duration=args.seconds,
    )
    return 0


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from pathctl.app.scenario import SCENARIO_DIR, Scenario, scenario_names

    if args.keys:
        from pathctl.app.reference import scenario_reference

        print(scenario_reference())
        return 0

    for name in scenario_names():
        desc = " ".join(str(Scenario.load(name).config.get("description", "")).split())
        print(f"{name:<28s} {desc}")
    print(f"\n(files in {SCENARIO_DIR}; copy one to start your own)")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from pathctl.app.reproduce import reproduce, reproduce_group

    if args.group:
        figures = reproduce_group(
            args.group, args.out, duration=args.duration, progress=not args.no_progress
        )
        for path in figures.values():
            print(path)
        return 0
    result = reproduce(
        args.out, duration=args.duration, progress=not args.no_progress, map_size=args.map_size
    )
    n = result["numbers"]
    failed = [r["feature"] for r in n["table1"] if not r["confirmed"]]
    print(f"{len(n['runs'])} runs, {len(result['figures'])} figures in {n['wall_time']:.1f} s")
    print(f"report: {result['report']}")
    print(
        "Table 1: "
        + ("every row confirmed" if not failed else "not confirmed: " + ", ".join(failed))
    )
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from pathctl.app import compare as cmp

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tables = {
        "pose": (cmp.compare, cmp.markdown),
        "formulations": (cmp.formulation_table, cmp.formulation_markdown),
        "degrees": (cmp.degree_table, cmp.degree_markdown),
        "paces": (cmp.pace_table, cmp.pace_markdown),
        "plants": (cmp.plant_table, cmp.plant_markdown),
    }
    for name in [args.only] if args.only else [t for t in tables if t != "plants"]:
        run, render = tables[name]
        rows = run(args.duration)
        text = render(rows)
        print(f"\n{name}:\n{text}")
        write_text_atomic(out / f"{name}.md", text + "\n")
        write_text_atomic(out / f"{name}.json", json.dumps(rows, indent=2))
    print(f"\ntables written to {out}/")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathctl.app.sweep import SUCCESS_RULE, parse_params, sweep

    params = parse_params(args.param)
    if args.out is None:
        args.out = str(Path("pathctl-out") / "sweep" / f"{Path(args.scenario).stem}.csv")
    table = sweep(
        args.scenario,
        params,
        args.out,
        seeds=args.seeds,
        fixed=args.set,
        workers=args.workers,
        scheduler=args.dask,
        limit=args.limit,
        progress=not args.no_progress,
    )
    done = [row for row in table if row["status"] != "failed"]
    ok = sum(row["success"] == "True" for row in done)
    failed = len(table) - len(done)
    print(
        f"{len(table)} runs in {args.out}: {len(done)} ran ({ok} met the success criterion:"
        f" {SUCCESS_RULE}), {failed} failed to run"
    )
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from pathctl.app.study import markdown, study

    summary = study(
        args.out,
        duration=args.duration,
        seeds=args.seeds,
        workers=args.workers,
        scheduler=args.dask,
        progress=not args.no_progress,
    )
    print(markdown(summary))
    print(f"study written to {args.out}/ (study.csv, study.md, study.json, study.png)")
    return 0


def frames_report(
    a: float,
    b: float,
    s_max: float,
    out: Path,
    *,
    html: bool = True,
    view: bool = False,
    seconds: float | None = None,
) -> dict[str, float]:
    """Frames of the helix (eq. 57) over s in [0, s_max]: figures, quaternion lengths, and a
    meshcat scene of the triads (frames.html, or served live with ``view``)."""
    from pathctl.viz.plots import plot_frames_3d, plot_quaternions
    from pathctl.viz.static import recording_visualizer, static_html
    from pathctl.viz.viewer import frames_scene, hold, meshcat_server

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
    if html:
        vis = recording_visualizer()
        frames_scene(vis, frames, np.linspace(0.0, s_max, 1501))
        write_text_atomic(out / "frames.html", static_html(vis))
        print(f"3-D frames written to {out}/frames.html")
    if view:
        with meshcat_server() as vis:
            frames_scene(vis, frames, np.linspace(0.0, s_max, 1501))
            hold(vis, "the four frames along the helix", duration=seconds)
    return lengths


def _cmd_frames(args: argparse.Namespace) -> int:
    frames_report(
        args.a,
        args.b,
        args.s_max,
        Path(args.out),
        html=not args.no_html,
        view=args.view,
        seconds=args.seconds,
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pathctl",
        description="Path following for robot manipulators (Dyba & Mazur): curves, local frames,"
        " orthogonal projection, cascaded and adaptive control.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser(
        "run",
        help="simulate a scenario; writes results.npz, summary.json and plots",
        description="Simulate a scenario (a shipped name or a TOML file; default: the paper's"
        " recommended case, RTR arm on the helix, Bishop frame, singularity moved off the path)."
        " Prints a summary and writes results.npz, summary.json and PNG plots of e_ξ, u and the"
        " singularity margin. Exit status 1 if the run stopped early (its record is kept).",
    )
    run.add_argument(
        "scenario",
        nargs="?",
        default="default",
        help="shipped scenario name (see `pathctl scenarios`) or path to a .toml file",
    )
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scenario key, value in TOML syntax, e.g. --set"
        " control.Kk=1.0 --set frame.variant='\"serret-frenet\"'; repeatable",
    )
    run.add_argument("--out", help="output folder (default: pathctl-out/<scenario>)")
    run.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    run.add_argument(
        "--no-html",
        action="store_true",
        help="skip the 3-D playback (animation.html, a self-contained meshcat page)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(func=_cmd_run)

    plot = sub.add_parser(
        "plot",
        help="redraw the plots of a results file",
        description="Redraw the PNG plots (and print the summary) of a results"
        " file written by `pathctl run`.",
    )
    plot.add_argument("result", help="results.npz written by `pathctl run`")
    plot.add_argument("--out", help="output folder (default: the results file's folder)")
    plot.set_defaults(func=_cmd_plot)

    view = sub.add_parser(
        "view",
        help="play a run back in a meshcat viewer (browser), or write it as one HTML file",
        description="Play a results file back in 3-D: the robot from its URDF, the path, the local"
        " frame at the virtual object (T red, first normal blue, second green), the guidance point,"
        " its trace and the projection segment p -> r(s). Without --html, a meshcat server starts"
        " on 127.0.0.1 (a free port), its URL is printed, and it runs until Ctrl-C; play, pause,"
        " scrub and loop with the page's animation controls.",
    )
    view.add_argument("result", help="results.npz written by `pathctl run`")
    view.add_argument(
        "--html",
        metavar="FILE",
        help="write a self-contained HTML file (no server or network needed)",
    )
    view.add_argument(
        "--robot",
        metavar="NAME_OR_URDF",
        help="the run's robot: checked against a scenario run's, required for a run made from"
        " Python (a URDF path, a shipped or an example-robot-data name)",
    )
    view.add_argument(
        "--frame", help="with --robot: its guidance frame (default: the one recorded, or the last)"
    )
    view.add_argument(
        "--speed", type=POSITIVE_FLOAT, default=1.0, help="playback speed factor (default 1)"
    )
    view.add_argument(
        "--fps", type=POSITIVE_INT, default=30, help="keyframes per second (default 30)"
    )
    view.add_argument("--open", action="store_true", help="also open the page in a web browser")
    view.add_argument(
        "--seconds", type=POSITIVE_FLOAT, help="stop the server after this many seconds"
    )
    view.set_defaults(func=_cmd_view)

    scen = sub.add_parser(
        "scenarios",
        help="list the shipped scenarios",
        description="List the scenarios shipped with pathctl (the paper's Section 5 cases, a"
        " straight line, panda) with their descriptions. Run one with `pathctl run NAME`; copy"
        " its TOML file (the folder is printed) to start your own.",
    )
    scen.add_argument(
        "--keys",
        action="store_true",
        help="print every section and key a scenario accepts (default, unit, accepted values)",
    )
    scen.set_defaults(func=_cmd_scenarios)

    rep = sub.add_parser(
        "reproduce",
        help="regenerate the paper's Section 5 (Figs. 5-20, Table 1) with a report",
        description="Run the paper's ten Section-5 scenarios, draw Figs. 5-20 as PNG files, check"
        " Table 1 by running code, and write DIR/index.html pairing each figure with the paper's"
        " claim and the numbers pathctl measured (also DIR/numbers.json and DIR/runs/*.npz).",
    )
    rep.add_argument(
        "--out",
        default="pathctl-out/reproduce",
        help="output folder (default pathctl-out/reproduce)",
    )
    rep.add_argument(
        "--duration", type=POSITIVE_FLOAT, help="shorten every run to this many seconds"
    )
    rep.add_argument(
        "--map-size",
        type=_number(int, 1, "a whole number >= 2"),
        default=100,
        help="Fig. 13 grid: N x N configurations (default 100)",
    )
    rep.add_argument(
        "--group",
        choices=["on-path", "off-path", "adaptive", "map", "frames"],
        help="draw one figure group only (5-9, 10-12 and 14, 15-17, 13, 18-20), no report",
    )
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.set_defaults(func=_cmd_reproduce)

    swp = sub.add_parser(
        "sweep",
        help="run a grid of scenario variants in parallel into one CSV table (resumable)",
        description="Run SCENARIO for every combination of --param values (x --seeds, set as"
        " nonideal.seed) in parallel — a local process pool on all cores, or a Dask cluster with"
        " --dask ADDRESS ('local' for a two-worker local cluster) — and append each run's row to"
        " --out as it finishes. Started again on the same file, it skips the runs already there."
        " A run that fails is recorded with its reason.",
    )
    swp.add_argument("scenario", help="shipped scenario name or .toml file")
    swp.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="SECTION.KEY=V1,V2,...",
        help="a swept key and its values (TOML syntax; lists in brackets); repeatable",
    )
    swp.add_argument(
        "--seeds", type=POSITIVE_INT, default=1, help="seeds per combination (default 1)"
    )
    swp.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="a fixed override for every run; repeatable",
    )
    swp.add_argument(
        "--out",
        help="the CSV table, appended to (default pathctl-out/sweep/<scenario>.csv)",
    )
    swp.add_argument("--workers", type=POSITIVE_INT, help="local processes (default: all cores)")
    swp.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler address, or 'local'")
    swp.add_argument("--limit", type=COUNT, help="run at most this many of the missing runs")
    swp.add_argument("--no-progress", action="store_true", help="no progress bar")
    swp.set_defaults(func=_cmd_sweep)

    std = sub.add_parser(
        "study",
        help="the robustness study: noise, control rate, torque limit, mass mismatch",
        description="Sweep noise on q, control rate, torque limit and plant mass mismatch for the"
        " computed-torque and adaptive controllers with Serret–Frenet and Bishop frames (RTR,"
        " helix), and write study.csv (resumable), study.md, study.json and study.png.",
    )
    std.add_argument(
        "--out", default="pathctl-out/study", help="output folder (default pathctl-out/study)"
    )
    std.add_argument(
        "--duration", type=POSITIVE_FLOAT, default=30.0, help="seconds per run (default 30)"
    )
    std.add_argument("--seeds", type=POSITIVE_INT, default=2, help="seeds per setting (default 2)")
    std.add_argument("--workers", type=POSITIVE_INT, help="local processes (default: all cores)")
    std.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler address, or 'local'")
    std.add_argument("--no-progress", action="store_true", help="no progress bar")
    std.set_defaults(func=_cmd_study)

    cmp = sub.add_parser(
        "compare",
        help="comparison tables: pose task SF vs Bishop, formulations, B-spline degrees, paces",
        description="Regenerate the comparison tables of the docs: (pose) panda holding its tool"
        " relative to Serret–Frenet or Bishop references on a helix and a line-arc path; "
        "(formulations) off-path, on-path and non-orthogonal from four starts, two beyond the"
        " orthogonal formulations' reach; (degrees) the RTR arm on B-spline paths of degree 2-5;"
        " (paces) constant, trapezoid and toppra paces for the RTR on the helix and panda on the"
        " line-arc path; (plants, only with --only plants) every shipped scenario on Pinocchio's"
        " plant and on MuJoCo's. Each is printed and written as OUT/<table>.md and .json.",
    )
    cmp.add_argument(
        "--out", default="pathctl-out/compare", help="output folder (default pathctl-out/compare)"
    )
    cmp.add_argument(
        "--duration", type=POSITIVE_FLOAT, help="shorten the runs to this many seconds"
    )
    cmp.add_argument(
        "--only",
        choices=["pose", "formulations", "degrees", "paces", "plants"],
        help="one table only (default: the first four; plants, every shipped scenario on"
        " Pinocchio and on MuJoCo, takes a few minutes and runs only when named)",
    )
    cmp.set_defaults(func=_cmd_compare)

    frames = sub.add_parser(
        "frames",
        help="the Serret–Frenet and Bishop frames along the helix, as PNG figures",
        description="Draw the four frame variants along the helix (Fig. 18), their quaternion"
        " trajectories (Figs. 19-20), print the trajectories' lengths (Section 5.4), and write"
        " frames.html: a meshcat scene with one copy of the path per frame, triads along it and"
        " one triad travelling along s (no robot).",
    )
    frames.add_argument(
        "--a", type=POSITIVE_FLOAT, default=1.0, help="helix radius a in m (default 1)"
    )
    frames.add_argument(
        "--b",
        type=_number(float, -1e300, "a finite number"),
        default=0.1,
        help="helix pitch b in m (default 0.1)",
    )
    frames.add_argument(
        "--s-max", type=POSITIVE_FLOAT, default=30.0, help="arc length in m (default 30)"
    )
    frames.add_argument("--out", default="pathctl-out/frames", help="output folder")
    frames.add_argument("--no-html", action="store_true", help="skip frames.html (meshcat scene)")
    frames.add_argument(
        "--view", action="store_true", help="serve the 3-D frames on 127.0.0.1 until Ctrl-C"
    )
    frames.add_argument(
        "--seconds", type=POSITIVE_FLOAT, help="with --view: stop after this many seconds"
    )
    frames.set_defaults(func=_cmd_frames)
    return parser


def _on_signal(signum, frame) -> None:
    """SIGTERM / SIGHUP end pathctl like Ctrl-C: through the same clean-up (a run keeps what it
    computed, a viewer's server is stopped, a sweep cancels its queue)."""
    global _SIGNAL
    _SIGNAL = signum
    raise KeyboardInterrupt


_SIGNAL = signal.SIGINT


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    handlers = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        with contextlib.suppress(ValueError, OSError):  # not the main thread: leave them
            handlers[sig] = signal.signal(sig, _on_signal)
    try:
        return int(args.func(args))
    except PathctlError as exc:
        print(f"pathctl: error: {exc}", file=sys.stderr)
        return 2
    except _Interrupted as exc:
        return 128 + exc.signum
    except KeyboardInterrupt:
        print(f"pathctl: interrupted ({signal.Signals(_SIGNAL).name})", file=sys.stderr)
        return 128 + int(_SIGNAL)
    except OSError as exc:  # a full disk, a folder that vanished...
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"pathctl: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)


if __name__ == "__main__":
    raise SystemExit(main())
