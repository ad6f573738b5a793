"""Issue 29's figures for scripts/bench.py: a sweep's per-run overhead, a spline against the
analytic path it samples, and the control step's latency in a 1-kHz loop on a busy machine."""

from __future__ import annotations

import multiprocessing
import time

import numpy as np

from pathctl.app import shared
from pathctl.app.scenario import Scenario
from pathctl.app.shared import clear
from pathctl.paths import Helix

#: The default helix as 81 quintic waypoints over its first 8 m (0.1 m apart).
HELIX_POINTS = Helix(1.0, 0.1).jet(np.linspace(0.0, 8.0, 81), 0)[0].tolist()
QUINTIC_HELIX = ['path.type="waypoints"', f"path.points={HELIX_POINTS}", "path.degree=5"]


def sweep_rows() -> list[dict]:
    """What each run of a sweep pays besides integrating: a worker's sequence of runs of one
    scenario with one setting varied (as :func:`pathctl.app.sweep.run_one` makes them: parse,
    build, run, summary), less each run's integration loop; with nothing shared between the runs
    and with the robot, path, frame and reach verdict shared (:mod:`pathctl.app.shared`)."""
    rows = []
    for name, runs, duration in (("default", 64, 1.0), ("panda-helix", 16, 0.2)):
        for label, size in (("nothing shared", 0), ("shared", shared.SIZE)):
            old, shared.SIZE = shared.SIZE, size
            clear()
            overhead = []
            try:
                for k in range(runs):
                    overrides = [
                        f"control.Kk={0.3 + 0.01 * k:.2f}",
                        f"simulation.duration={duration}",
                    ]
                    t = time.perf_counter()
                    res = Scenario.load(name, overrides).run()
                    res.summary()
                    overhead.append(time.perf_counter() - t - res.meta["wall_time"])
            finally:
                shared.SIZE = old
            rows.append(
                {
                    "item": f"a sweep's runs, {name} ({runs} runs of {duration:g} s, Kk varied),"
                    f" {label}: overhead per run",
                    "wall_s": float(np.mean(overhead)),
                    "detail": f"the first run's {overhead[0]:.3f} s, then median"
                    f" {np.median(overhead[1:]):.3f} s",
                }
            )
    return rows


def spline_rows(repeats: int = 5) -> list[dict]:
    """The default helix and the same helix as 81 quintic waypoints (the same curve to ~1e-7 m):
    the whole run (setup included) and its integration loop, best of ``repeats``."""
    best: dict[str, list[float]] = {}
    for _ in range(repeats):
        for label, overrides in (("analytic", []), ("quintic", QUINTIC_HELIX)):
            clear()  # each run builds its own robot, path and frame
            t = time.perf_counter()
            # the idealized continuous run, whose right-hand sides are counted
            res = Scenario.load("default", ["simulation.loop=continuous", *overrides]).run()
            wall = time.perf_counter() - t
            b = best.setdefault(label, [np.inf, np.inf, 0])
            b[0], b[1] = min(b[0], wall), min(b[1], res.meta["wall_time"])
            b[2] = res.meta["rhs_evaluations"]
    a, q = best["analytic"], best["quintic"]
    return [
        {
            "item": "the default helix as 81 quintic waypoints, against the analytic helix",
            "wall_s": q[0],
            "detail": f"run {q[0] / a[0]:.2f}x ({a[0]:.3f} s), integration {q[1] / a[1]:.2f}x"
            f" ({q[1]:.3f} s against {a[1]:.3f} s), {q[2]} RHS against {a[2]}; bar: <= 1.3x",
        }
    ]


def _burn(stop) -> None:  # pragma: no cover - a busy core for the latency figures
    while not stop.is_set():
        sum(i * i for i in range(10_000))


def latency_rows(seconds: float = 5.0) -> list[dict]:
    """The control step in a 1-kHz loop of one's own (the arm integrated at the velocity the
    step commands), on a busy machine (every core but one running another process at full
    load): the step's p50 and p99 and the periods whose step ended past its 1-ms deadline, with
    the limits' governor on (the default) and off."""
    rows = []
    stop = multiprocessing.Event()
    burners = [
        multiprocessing.Process(target=_burn, args=(stop,), daemon=True)
        for _ in range(max(1, multiprocessing.cpu_count() - 1))
    ]
    for p in burners:
        p.start()
    try:
        for label, overrides in (("governor on", []), ("governor off", ["limits.enabled=false"])):
            built = Scenario.load("default", overrides).build()
            follower, robot = built.follower, built.robot
            q, v = follower.q0.copy(), np.zeros(robot.nv)
            follower.reset(q, v)
            n, dt = int(seconds * 1000), 1e-3
            times, misses = np.empty(n), 0
            start = time.perf_counter()
            for k in range(n):
                t0 = time.perf_counter()
                cmd = follower.step(k * dt, q, v)
                t1 = time.perf_counter()
                times[k] = t1 - t0
                v = cmd.qdot_ref
                q = robot.integrate(q, v * dt)
                deadline = start + (k + 1) * dt
                misses += t1 > deadline
                while time.perf_counter() < deadline:  # wait for the next period
                    pass
            us = times * 1e6
            rows.append(
                {
                    "item": f"1-kHz loop on a busy machine, RTR step, {label}",
                    "us": float(np.percentile(us, 50)),
                    "detail": f"p99 {np.percentile(us, 99):.0f} µs, max {us.max():.0f} µs;"
                    f" {misses} of {n} periods missed their deadline",
                }
            )
    finally:
        stop.set()
        for p in burners:
            p.join(5)
            if p.is_alive():
                p.terminate()
    return rows
