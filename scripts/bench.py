"""pathctl's speed against its floors: the control step, frame evaluation, whole runs, `pathctl run`.

Usage: python scripts/bench.py [--quick] [--json FILE] [--write]

Each per-call figure is the best of 15 batches (µs per call). The Pinocchio floor of a step is the
same Pinocchio calls the step makes (kinematics with J and J̇, RNEA, the Coriolis matrix; ABA too
for a right-hand side), timed alone on the same inputs. ``--write`` puts the tables into
docs/benchmarks.md and README.md (between their ``bench:`` markers).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from pathctl.app.scenario import Scenario
from pathctl.frames import Bishop
from pathctl.paths import BlendedPolyline, BSplinePath, Helix, WaypointSpline
from pathctl.sim.continuous import ContinuousLoop, simulate
from pathctl.sim.plant import PinocchioPlant

ROOT = Path(__file__).resolve().parent.parent
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: |e_ξ(30 s)| of the default scenario on main before the speed work (commit 8ff0b6c), in m.
E_XI_30_BEFORE = np.array([-7.325089246279504e-08, -9.02823584045143e-08, 7.04947974023024e-08])

#: The RTR arm's B-spline scenario's control points, used as waypoints of a quintic spline.
WAYPOINT_OVERRIDES = ['path.type="waypoints"', "path.degree=5"]


def per_call(f, n: int, batches: int = 15) -> float:
    """Best of ``batches`` batches of n calls, in µs per call."""
    f()
    best = float("inf")
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t) / n)
    return best * 1e6


def best_of(f, repeats: int = 3) -> tuple[float, object]:
    """(the shortest wall time of ``repeats`` calls, that call's result)."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        result = f()
        wall = time.perf_counter() - t
        if wall < best:
            best, out = wall, result
    return best, out


def pinocchio_floor(robot, q, v, n: int, aba: bool = False, adaptive: bool = False) -> float:
    """The Pinocchio calls of one step (or one right-hand side with ``aba``), alone (µs): the
    kinematics, then RNEA and the Coriolis matrix (eq. 42) or three torque regressors (eq. 51)."""
    m, d, fid = robot.model, robot.data, robot.frame_id

    def calls():
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        pin.updateFramePlacement(m, d, fid)
        pin.getFrameJacobian(m, d, fid, LWA)
        pin.getFrameJacobianTimeVariation(m, d, fid, LWA)
        if adaptive:
            for _ in range(3):
                pin.computeJointTorqueRegressor(m, d, q, v, v)
        else:
            pin.rnea(m, d, q, v, v)
            pin.computeCoriolisMatrix(m, d, q, v)
        if aba:
            pin.aba(m, d, q, v, v)

    return per_call(calls, n)


# -- target 1: the control step --------------------------------------------------------------------


def step_rows(n: int) -> list[dict]:
    cases = [
        ("RTR, helix (default)", "default", []),
        ("RTR, quintic waypoint spline", "rtr-bspline", WAYPOINT_OVERRIDES),
        ("panda, pose task, line-arc path", "panda-linearc-pose", []),
        ("panda, helix (redundant, null space)", "panda-helix", []),
        ("RTR, adaptive law (51)-(52)", "paper-adaptive-bishop", []),
    ]
    rows = []
    for label, name, overrides in cases:
        built = Scenario.load(name, overrides).build()
        follower, robot = built.follower, built.robot
        q, v = follower.q0, np.full(robot.nv, 0.05)
        follower.reset(q, v)
        clock = itertools.count(0.0, 1e-9)  # s barely moves: every call at the same place
        step = per_call(lambda f=follower, c=clock, q=q, v=v: f.step(next(c), q, v), n)
        loop = ContinuousLoop(follower, PinocchioPlant(robot))
        x = loop.pack(q, v, follower.s, follower.a_hat)
        rhs = per_call(lambda lp=loop, x=x: lp.rhs(0.1, x), n)
        adaptive = follower.n_params > 0
        rows.append(
            {
                "item": label,
                "step_us": step,
                "floor_us": pinocchio_floor(robot, q, v, n, adaptive=adaptive),
                "rhs_us": rhs,
                "rhs_floor_us": pinocchio_floor(robot, q, v, n, aba=True, adaptive=adaptive),
            }
        )
    return rows


def limit_rows(n: int) -> list[dict]:
    """The step with the arm's limits ignored, kept but not binding, binding (a velocity limit
    at 30 % of the step's nominal |q̇_ref|, so every call scales), and one joint bound (its limit
    at 50 % of its |q̇_ref|, the others' at 3x: a redundant arm's QP absorbs it)."""
    from pathctl.robot.limits import LimitsConfig

    rows = []
    for label, name in (("RTR, helix", "default"), ("panda, helix (redundant)", "panda-helix")):
        times = {}
        for mode in ("off", "on", "binding", "one"):
            built = Scenario.load(name, ["limits.enabled=false"] if mode == "off" else []).build()
            follower, robot = built.follower, built.robot
            q, v = follower.q0, np.full(robot.nv, 0.05)
            if mode in ("binding", "one"):
                follower.reset(q, v)
                nominal = np.abs(follower.step(0.0, q, v).qdot_ref)
                limit = np.maximum(0.3 * nominal, 1e-6).tolist()
                if mode == "one":
                    one = 3.0 * nominal + 1e-6
                    one[int(np.argmax(nominal))] *= 0.5 / 3.0
                    limit = one.tolist()
                follower = type(follower)(
                    robot,
                    built.curve,
                    built.frame,
                    pace=follower.pace,
                    dynamic=follower.dynamic,
                    q0=q,
                    limits=LimitsConfig(velocity=limit, margin=0.0),
                )
            follower.reset(q, v)
            clock = itertools.count(0.0, 1e-9)
            times[mode] = per_call(lambda f=follower, c=clock, q=q, v=v: f.step(next(c), q, v), n)
        rows.append({"item": label, **{f"{m}_us": t for m, t in times.items()}})
    return rows


#: panda's 5-D task: the tool's z axis held down (``control.tool_axis``)
AXIS = ("control.tool_axis=[0.0, 0.0, -1.0]",)


def mode_rows(steps: int) -> list[dict]:
    """The step's time per mode, along a closed loop (an ideal velocity-controlled arm, q̇ =
    q̇_ref, at 250 Hz for ``steps`` steps, every step timed): its p50, p99 and max, and the mean
    and largest number of cascade evaluations a step took (`Command.evaluations`). The limits
    of a binding mode are set from the free loop's peak |q̇_ref| per joint: all at 30 % ("all"),
    or the fastest joint at 50 % and the others at 3x ("one": a redundant arm's QP absorbs it)."""
    cases = [
        ("RTR, nothing binding", "default", "free"),
        ("RTR, velocity limits binding", "default", "all"),
        ("ur5, pose task, nothing binding", "ur5-helix-pose", "free"),
        ("ur5, pose task, velocity limits binding", "ur5-helix-pose", "all"),
        ("panda, nothing binding", "panda-helix", "free"),
        ("panda, one joint bound: the QP active", "panda-helix", "one"),
        ("panda, all bound: the QP infeasible, the pace yields", "panda-helix", "all"),
        ("panda, a table within the influence distance", "panda-helix-table", "near"),
        ("panda, axis task, nothing binding", "panda-helix", "free", AXIS),
        ("panda, axis task, velocity limits binding", "panda-helix", "all", AXIS),
    ]

    def loop(follower, robot, n):
        follower.reset()
        q, v = follower.reset_state
        dt, times, counts, binding, peak = 1 / 250, [], [], 0, np.zeros(robot.nv)
        for k in range(n):
            t0 = time.perf_counter()
            cmd = follower.step(k * dt, q, v)
            times.append(time.perf_counter() - t0)
            counts.append(cmd.evaluations)
            binding += bool(cmd.binding)
            peak = np.maximum(peak, np.abs(cmd.qdot_ref))
            v = cmd.qdot_ref
            q = pin.integrate(robot.model, q, dt * v)
        return np.array(times) * 1e6, counts, binding, peak

    rows, free = [], {}  # free: the p50 with nothing binding, per scenario and overrides
    for label, name, mode, *more in cases:
        extra = list(more[0]) if more else []
        built = Scenario.load(name, extra).build()
        follower, robot = built.follower, built.robot
        if mode not in ("free", "near"):
            peak = loop(follower, robot, steps)[3]
            limit = 0.3 * peak + 1e-6
            if mode == "one":
                limit = 3.0 * peak + 1e-6
                limit[int(np.argmax(peak))] = 0.5 * peak.max()
            built = Scenario.load(name, [*extra, f"limits.velocity={limit.tolist()}"]).build()
            follower = built.follower
        us, counts, binding, _ = loop(follower, robot, steps)
        key = ("panda-helix", ()) if mode == "near" else (name, tuple(extra))
        if mode == "free":
            free[key] = float(np.median(us))
        rows.append(
            {
                "item": label,
                "free_p50_us": free.get(key, float(np.median(us))),
                "p50_us": float(np.median(us)),
                "p99_us": float(np.percentile(us, 99)),
                "max_us": float(us.max()),
                "evaluations": float(np.mean(counts)),
                "evaluations_max": int(max(counts)),
                "binding": binding / steps,
            }
        )
    return rows


# -- target 2: frame evaluation --------------------------------------------------------------------


def frame_rows(n: int) -> list[dict]:
    pts = Scenario.load("rtr-bspline").config["path"]["points"]
    corners = Scenario.load("panda-linearc").config["path"]["points"]
    cases = [
        ("helix (eq. 57)", Helix(1.0, 0.1), (0.0, 12.0)),
        ("quintic waypoint spline", WaypointSpline(pts, 5), None),
        ("cubic waypoint spline", WaypointSpline(pts, 3), None),
        ("cubic B-spline", BSplinePath(pts, 3), None),
        ("line-arc path", BlendedPolyline(corners, 0.05), None),
    ]
    rows = []
    for label, curve, span in cases:
        span = span or (curve.s_min, curve.s_max)
        frame = Bishop(
            curve, span=span
        )  # N1(s0): the default normal (the line-arc starts straight)
        grid = np.linspace(span[0], span[1], 997).tolist()
        t = time.perf_counter()
        for s in grid:  # the first visit builds the table
            frame.at(s)
        build = time.perf_counter() - t
        it = itertools.cycle(grid)
        at = min(per_call(lambda f=frame, it=it: f.at(next(it)), n, batches=5) for _ in range(3))
        rows.append(
            {
                "item": label,
                "at_us": at,
                "exact_us": per_call(lambda f=frame, it=it: f.at_exact(next(it)), max(n // 10, 50)),
                "build_ms": build * 1e3,
                "pieces": frame._table.pieces,
                "exact_pieces": frame._table.exact_pieces,
            }
        )
    helix = rows[0]["at_us"]
    for r in rows:
        r["ratio"] = r["at_us"] / helix
    return rows


# -- target 3: whole runs --------------------------------------------------------------------------


#: The paper's idealized continuous run (the default run is the digital controller).
IDEALIZED = "simulation.loop=continuous"


def run_rows(quick: bool) -> list[dict]:
    rows = []
    # the idealized continuous run (the default run is the digital controller: other_rows)
    ref = Scenario.load(
        "default", [IDEALIZED, "simulation.rtol=1e-12", "simulation.atol=1e-14"]
    ).run()
    cases = [
        ("default, 30 s, 100 Hz record", "default", []),
        ("default, 30 s, 25 Hz record", "default", ["simulation.output_rate=25.0"]),
        ("default, 30 s, 1 Hz record", "default", ["simulation.output_rate=1.0"]),
        ("quintic waypoint spline, 20 s", "rtr-bspline", WAYPOINT_OVERRIDES),
        ("panda pose, line-arc, 8 s", "panda-linearc-pose", []),
    ]
    cases = [(label, name, [IDEALIZED, *over]) for label, name, over in cases]
    for label, name, overrides in cases:
        wall, res = best_of(
            lambda n=name, o=overrides: Scenario.load(n, o).run(), 1 if quick else 3
        )
        built = Scenario.load(name, overrides).build()
        follower, robot = built.follower, built.robot
        q, v = follower.q0, np.full(robot.nv, 0.05)
        follower.reset(q, v)
        loop = ContinuousLoop(follower, PinocchioPlant(robot))
        x = loop.pack(q, v, follower.s, follower.a_hat)
        rhs = per_call(lambda lp=loop, x=x: lp.rhs(0.1, x), 300)
        floor = pinocchio_floor(robot, q, v, 300, aba=True, adaptive=follower.n_params > 0)
        nfev = int(res.meta["rhs_evaluations"])
        loop_wall = float(res.meta["wall_time"])  # the integration alone, without the setup
        row = {
            "item": label,
            "wall_s": wall,
            "loop_s": loop_wall,
            "rhs": nfev,
            "rhs_us": rhs,
            "records": len(res["t"]),
            "method": res.meta["method"],
            "vs_rhs": loop_wall / (nfev * rhs * 1e-6),
            "vs_floor": loop_wall / (nfev * floor * 1e-6),
        }
        if name == "default":
            row["dev_before"] = float(np.abs(res["e_xi"][-1] - E_XI_30_BEFORE).max())
            row["dev_ref"] = float(np.abs(res["e_xi"][-1] - ref["e_xi"][-1]).max())
        rows.append(row)
    return rows


def other_rows(quick: bool) -> list[dict]:
    """Earlier issues' bars: the stiff panda (issue 15: <= 30 s wall), the Fig. 13 map, the
    sampled controller."""
    from pathctl.app.reproduce import delta_map
    from pathctl.sim import NonIdeal, simulate_sampled

    rows = []
    wall, res = best_of(
        lambda: Scenario.load("panda-helix", [IDEALIZED, "control.Kd=20.0"]).run(), 1
    )
    switch = res.meta.get("method_switch") or {}
    rows.append(
        {
            "item": "panda, scalar Kd = 20, 20 s (stiff; bar: <= 30 s wall)",
            "wall_s": wall,
            "detail": f"{res.meta['method']}"
            + (f" at t = {switch['t']:.2f} s" if switch else "")
            + f", {res.meta['rhs_evaluations']} RHS",
        }
    )
    wall, res = best_of(
        lambda: Scenario.load("panda-helix", [IDEALIZED, 'control.Kd="auto"']).run(), 1
    )
    rows.append(
        {
            "item": 'panda, Kd = "auto", 20 s',
            "wall_s": wall,
            "detail": f"{res.meta['method']}, {res.meta['rhs_evaluations']} RHS",
        }
    )
    wall, dm = best_of(lambda: delta_map(100), 3)
    rows.append(
        {
            "item": "Fig. 13 map, 10,000 start configurations",
            "wall_s": wall,
            "detail": f"{int(np.isfinite(dm['delta']).sum())} projections",
        }
    )
    built = Scenario.load("default").build()
    wall, samp = best_of(
        lambda: simulate_sampled(built.follower, NonIdeal(rate=1000.0), run=built.run), 1
    )
    cont = simulate(built.follower, built.run)
    gap = float(np.abs(samp["e_xi"] - cont["e_xi"]).max())
    rows.append(
        {
            "item": "the default run: the digital controller, 1 kHz ZOH, 30 s (RK4 x 2)",
            "wall_s": wall,
            "detail": f"{30 / wall:.1f}x real time, max \\|e − e_continuous\\| = {gap:.1e} m",
        }
    )
    wall, table = best_of(lambda: Scenario.load("panda-helix-table").run(), 1)
    rows.append(
        {
            "item": "panda beside a table, the default run, 20 s (QP, damper rows)",
            "wall_s": wall,
            "detail": f"final \\|e\\| = {np.linalg.norm(table['e_xi'][-1]):.1e} m, clearance"
            f" {1000 * table.summary()['min_clearance']:.2f} mm",
        }
    )
    rows += collision_rows()
    rows += import_rows()
    from bench_speed import latency_rows, spline_rows, sweep_rows  # issue 29's figures

    rows += spline_rows(1 if quick else 5)
    rows += sweep_rows()
    rows += latency_rows(2.0 if quick else 5.0)
    return rows


def import_rows() -> list[dict]:
    """Issue 28's bars: a 10,000-line G-code program imports in under 2 s, a 5,000-point CSV in
    under 1 s."""
    import tempfile

    from pathctl.paths.gcode import read_gcode
    from pathctl.paths.registry import load_points

    turns = "\n".join(f"G3 X5 Y0 Z{-0.01 * (k + 1):.2f} I-5 J0 F500" for k in range(10_000))
    program = "G21 G90 G17\nG0 X5 Y0 Z0\n" + turns
    wall, path = best_of(lambda: read_gcode(program), 3)
    rows = [
        {
            "item": "G-code import, 10,000 lines (helical arcs)",
            "wall_s": wall,
            "detail": f"{len(path.pieces)} pieces, {path.s_max:.3f} m; bar: < 2 s",
        }
    ]
    with tempfile.TemporaryDirectory() as folder:
        t = np.linspace(0.0, 2 * np.pi, 5000)
        pts = np.column_stack([0.3 * np.cos(t), 0.2 * np.sin(t), 0.01 * t])
        file = Path(folder) / "track.csv"
        file.write_text("x,y,z\n" + "\n".join(",".join(f"{v:.9f}" for v in p) for p in pts))
        wall, _ = best_of(lambda: load_points(str(file)), 3)
    rows.append(
        {"item": "CSV import, 5,000 points with a header", "wall_s": wall, "detail": "bar: < 1 s"}
    )
    return rows


def collision_rows() -> list[dict]:
    """Issue 27's bar: the distance queries cost at most 30 µs per step on a 7-joint arm with one
    obstacle (the gate of every step, and the full query the damper and the record make)."""
    from pathctl.robot import Robot
    from pathctl.robot.collision import Collisions
    from pathctl.robot.obstacles import Obstacle

    robot = Robot.load("panda", frame="panda_hand_tcp")
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    far = Collisions(
        robot, [Obstacle(name="table", size=[0.3, 0.4, 0.02], position=[-0.6, 0, 0.69])]
    )
    near = Collisions(
        robot, [Obstacle(name="table", size=[0.3, 0.4, 0.02], position=[0.25, 0, 0.25])]
    )
    # a new q at each call, as a 1-kHz loop sees it: every joint swinging by 0.2 rad over 2 s
    # (up to 0.6 mrad per step)
    swing = np.sin(np.arange(7.0))
    jitter = [q + 0.2 * np.sin(2 * np.pi * k / 2000) * swing for k in range(2000)]
    rows = []
    for label, world, call, bar in (
        (
            "gate: a pair within the influence distance? (nothing near)",
            far,
            "near",
            "part of the next row",
        ),
        ("damper rows, nothing near (the step's cost)", far, "damper", "bar: <= 30 µs per step"),
        (
            "damper rows, the table within 8 cm (distances + Jacobians)",
            near,
            "damper",
            "bar: <= 30 µs per step",
        ),
        (
            "all pairs' distances (the record, per recorded instant)",
            far,
            "distances",
            "not in the step",
        ),
    ):
        f = getattr(world, call)
        box = iter(range(10**9))
        us = per_call(lambda f=f, box=box: f(jitter[next(box) % 2000]), 2000)
        rows.append(
            {
                "item": f"collisions, panda + 1 box, {len(world.pairs)} pairs: {label}",
                "us": us,
                "detail": bar,
            }
        )
    return rows


# -- target 4: pathctl run, end to end --------------------------------------------------------------


def cli_rows(repeats: int) -> list[dict]:
    exe = shutil.which("pathctl") or ""
    cmd = [exe] if exe else [sys.executable, "-c", "from pathctl.app.cli import main; main()"]
    rows = []
    for label, extra in (
        ("pathctl run (plots, animation.html)", []),
        ("--no-plots --no-html", ["--no-plots", "--no-html"]),
    ):
        best = float("inf")
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                t = time.perf_counter()
                subprocess.run(
                    [*cmd, "run", "--out", tmp, "--no-progress", *extra],
                    check=True,
                    capture_output=True,
                    cwd=tmp,
                )
                best = min(best, time.perf_counter() - t)
        rows.append({"item": label, "wall_s": best})

    # each subpackage's import in a fresh interpreter, less the bare interpreter's start (issue 29:
    # ``import pathctl.paths`` under 0.2 s)
    def fresh(code: str) -> float:
        best = float("inf")
        for _ in range(max(repeats, 3)):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
            best = min(best, time.perf_counter() - t)
        return best

    bare = fresh("pass")
    for module in ("pathctl", "pathctl.paths", "pathctl.frames", "pathctl.robot", "pathctl.control",
                   "pathctl.sim", "pathctl.viz", "pathctl.app.cli"):  # fmt: skip
        wall = fresh(f"import {module}") - bare
        rows.append(
            {"item": f"python -c 'import {module}' (less the interpreter's start)", "wall_s": wall}
        )
    helper = (
        "import sys; sys.argv = ['pathctl', '--help']; from pathctl.app.cli import main\n"
        "try: main()\nexcept SystemExit: pass"
    )
    rows.append(
        {"item": "pathctl --help (less the interpreter's start)", "wall_s": fresh(helper) - bare}
    )
    return rows


# -- tables ------------------------------------------------------------------------------------------


def markdown(machine: str, steps, frames, runs, cli, others, limits, modes) -> tuple[str, str]:
    """(the full tables for docs/benchmarks.md, the short one for the README)."""
    out = [f"Measured on {machine} with `python scripts/bench.py`.", ""]
    out += [
        "**Control step** (`PathFollower.step`: input checks, frame at s, eq. 41, the dynamic law, the",
        "command) and the closed-loop right-hand side (the step at given states + ABA), against the",
        "same Pinocchio calls alone:",
        "",
        "| case | step | Pinocchio floor | ratio | right-hand side | its floor | ratio |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in steps:
        out.append(
            f"| {r['item']} | {r['step_us']:.1f} µs | {r['floor_us']:.1f} µs |"
            f" {r['step_us'] / r['floor_us']:.1f}x | {r['rhs_us']:.1f} µs |"
            f" {r['rhs_floor_us']:.1f} µs | {r['rhs_us'] / r['rhs_floor_us']:.1f}x |"
        )
    out += [
        "",
        "**The step with the arm's limits** (`[limits]`): ignored, kept but not binding (the",
        "default), and binding at every call (a velocity limit at 30 % of the nominal |q̇_ref|: the",
        "cascade is evaluated four times to find the time scale, more when it bisects), and one",
        "joint bound (its limit at half its |q̇_ref|: the redundant arm's QP keeps the pace, the",
        "RTR's pace yields):",
        "",
        "| case | limits off | on, not binding | ratio | binding | ratio | one joint bound | ratio |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in limits:
        out.append(
            f"| {r['item']} | {r['off_us']:.1f} µs | {r['on_us']:.1f} µs |"
            f" {r['on_us'] / r['off_us']:.2f}x | {r['binding_us']:.1f} µs |"
            f" {r['binding_us'] / r['off_us']:.2f}x | {r['one_us']:.1f} µs |"
            f" {r['one_us'] / r['off_us']:.2f}x |"
        )
    out += ["", *mode_table(modes)]
    out += [
        "",
        "**Frame evaluation** (`Frame.at`, Bishop frame, 997 values of s across the span; the table is",
        "built on the first visit of each piece), against the helix's and against evaluating the",
        "curve's derivatives at every call (`Frame.at_exact`, the route before the tables):",
        "",
        "| path | Frame.at | vs helix | exact route | table build (997 s) | pieces (exact) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in frames:
        out.append(
            f"| {r['item']} | {r['at_us']:.1f} µs | {r['ratio']:.2f}x | {r['exact_us']:.1f} µs |"
            f" {r['build_ms']:.1f} ms | {r['pieces']} ({r['exact_pieces']}) |"
        )
    out += [
        "",
        "**Whole runs**: the wall time of `Scenario.run` (setup included: parsing, the reach check,",
        "the start projection) and of its integration loop alone (recording included), the latter",
        "against the right-hand-side count times one right-hand side as measured (t_RHS) and times",
        "its Pinocchio floor:",
        "",
        "| run | wall | integration | RHS | t_RHS | records | integrator | vs RHS x t_RHS |"
        " vs RHS x floor | notes |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in runs:
        notes = ""
        if "dev_before" in r:
            notes = (
                f"\\|e_ξ(30) − before\\| = {r['dev_before']:.1e} m,"
                f" vs rtol 1e-12: {r['dev_ref']:.1e} m"
            )
        out.append(
            f"| {r['item']} | {r['wall_s']:.3f} s | {r['loop_s']:.3f} s | {r['rhs']} |"
            f" {r['rhs_us']:.0f} µs | {r['records']} | {r['method']} |"
            f" {r['vs_rhs']:.1f}x | {r['vs_floor']:.1f}x | {notes} |"
        )
    out += ["", "**`pathctl run`**, a fresh process each time (best of 5):", ""]
    out += ["| command | wall |", "| --- | --- |"]
    out += [f"| {r['item']} | {r['wall_s']:.2f} s |" for r in cli]
    out += ["", "**Other runs:**", "", "| run | wall | notes |", "| --- | --- | --- |"]
    out += [
        f"| {r['item']} | "
        + (f"{r['us']:.1f} µs" if "us" in r else f"{r['wall_s']:.3f} s")
        + f" | {r['detail']} |"
        for r in others
    ]
    full = "\n".join(out)
    s, p, c = steps[0], steps[2], cli[0]
    worst = max(r["ratio"] for r in frames[1:])
    lines = [
        (f"measured on {machine.split(',')[0]}, 2 cores", ""),
        ("control step, RTR on the helix", _step(s)),
        ("control step, panda pose task on a line-arc path", _step(p)),
        (
            "frame at s, on splines and line-arc paths",
            f"at most {worst:.2f}x the helix's ({frames[0]['at_us']:.1f} µs)",
        ),
        *(
            (
                f"control step while a limit binds: {r['item']}",
                f"p50 {r['p50_us']:.0f} µs, {r['p50_us'] / free:.1f}x the same task free;"
                f" p99 {r['p99_us']:.0f} µs",
            )
            for r, free in _binding_rows(modes)
        ),
        ("the paper's 30-s scenario", f"{runs[0]['wall_s']:.2f} s"),
        ("`pathctl run`, end to end with plots and animation.html", f"{c['wall_s']:.1f} s"),
    ]
    short = "\n".join(
        [f"| {lines[0][0]} | |", "| --- | --- |", *(f"| {a} | {b} |" for a, b in lines[1:])]
    )
    return full, short


def _binding_rows(modes: list[dict]) -> list[tuple[dict, float]]:
    """Per arm (the RTR, panda), the binding mode with the largest p50 against the same
    scenario's with nothing binding, and that p50."""
    out = []
    for arm in ("RTR", "panda"):
        bound = [r for r in modes if r["item"].startswith(arm + ",") and r["binding"] > 0.5]
        if bound:
            worst = max(bound, key=lambda r: r["p50_us"] / r["free_p50_us"])
            out.append((worst, worst["free_p50_us"]))
    return out


def mode_table(modes: list[dict]) -> list[str]:
    """The per-mode table of :func:`mode_rows`, as markdown lines."""
    out = [
        "**The step per mode**, along a closed loop at 250 Hz (an ideal velocity-controlled arm),",
        "every step timed; the p50 against the same scenario's with nothing binding; the",
        "evaluations of the cascade a step took (`Command.evaluations`, at most 17: the",
        "time scale's `MAX_EVALUATIONS` and the slope in α), mean and largest, and the share of",
        "steps a limit bound. Compare within a row's arm: on",
        "a shared VM the whole table's speed varies by up to 2x from one run to the next.",
        "",
        "| case | p50 | vs free | p99 | max | evaluations (mean, max) | binding |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in modes:
        out.append(
            f"| {r['item']} | {r['p50_us']:.0f} µs | {r['p50_us'] / r['free_p50_us']:.1f}x |"
            f" {r['p99_us']:.0f} µs | {r['max_us']:.0f} µs |"
            f" {r['evaluations']:.1f}, {r['evaluations_max']} | {100 * r['binding']:.0f} % |"
        )
    return out


def _step(r: dict) -> str:
    return f"{r['step_us']:.0f} µs ({r['step_us'] / r['floor_us']:.1f}x its Pinocchio floor)"


def replace_between(path: Path, text: str) -> None:
    content = path.read_text(encoding="utf-8")
    pattern = re.compile(r"(<!-- bench:start -->\n).*?(<!-- bench:end -->)", re.S)
    if not pattern.search(content):
        raise SystemExit(f"{path} has no <!-- bench:start --> ... <!-- bench:end --> markers")
    path.write_text(
        pattern.sub(lambda m: m.group(1) + text + "\n" + m.group(2), content), encoding="utf-8"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument(
        "--write", action="store_true", help="update docs/benchmarks.md and README.md"
    )
    args = parser.parse_args()
    n = 300 if args.quick else 2000
    machine = (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}"
    )
    steps = step_rows(n)
    limits = limit_rows(n)
    modes = mode_rows(500 if args.quick else 2500)
    frames = frame_rows(n)
    runs = run_rows(args.quick)
    cli = cli_rows(1 if args.quick else 5)
    others = other_rows(args.quick)
    full, short = markdown(machine, steps, frames, runs, cli, others, limits, modes)
    print(full)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {
                    "machine": machine,
                    "steps": steps,
                    "limits": limits,
                    "modes": modes,
                    "frames": frames,
                    "runs": runs,
                    "cli": cli,
                    "others": others,
                },
                fh,
                indent=2,
            )
    if args.write:
        replace_between(ROOT / "docs" / "benchmarks.md", full)
        replace_between(ROOT / "README.md", short)


if __name__ == "__main__":
    main()
