"""pathctl's speed: the control step against its Pinocchio floor, the closed loop, whole runs.

Usage: python scripts/bench.py [--json FILE] [--quick]

Each per-call figure is the best of 5 batches (µs per call). The "floor" of a step is the sum of the
bare Pinocchio calls that the step makes, timed alone on the same inputs.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import time

import numpy as np
import pinocchio as pin

from pathctl.app.reproduce import delta_map
from pathctl.app.scenario import Scenario
from pathctl.control import AdaptiveController
from pathctl.robot.parameters import UnknownParameters
from pathctl.sim import NonIdeal, PinocchioPlant, simulate_sampled
from pathctl.sim.continuous import ContinuousLoop, simulate

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def per_call(f, n: int) -> float:
    """Best of 5 batches of n calls, in µs per call."""
    f()
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t) / n)
    return best * 1e6


def best_of(f, repeats: int = 3) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def control_step_rows(name: str, n: int) -> list[dict]:
    built = Scenario.load(name).build()
    follower, robot = built.follower, built.robot
    m, d, fid = robot.model, robot.data, robot.frame_id
    q, qd = follower.q0, np.full(robot.nv, 0.05)
    dyn = follower.dynamic

    def kin(t, q, qd, s):
        return follower.kinematics(t, q, qd, s)

    out = kin(0.1, q, qd, built.s0)
    zero = np.zeros(0)
    unknown = UnknownParameters.select(robot, [f"{robot.joint_names[-1]}.mcx"])
    adaptive = AdaptiveController(unknown)
    a_hat = unknown.a_true * 0.5

    floor_kin = per_call(
        lambda: (
            pin.computeJointJacobiansTimeVariation(m, d, q, qd),
            pin.updateFramePlacement(m, d, fid),
            pin.getFrameJacobian(m, d, fid, LWA),
            pin.getFrameJacobianTimeVariation(m, d, fid, LWA),
        ),
        n,
    )
    floor_dyn = per_call(
        lambda: (pin.rnea(m, d, q, qd, qd), pin.computeCoriolisMatrix(m, d, q, qd)), n
    )
    floor_reg = per_call(
        lambda: [pin.computeJointTorqueRegressor(m, d, q, qd, qd) for _ in range(3)], n
    )
    floor_aba = per_call(lambda: pin.aba(m, d, q, qd, qd), n)

    def step():
        o = kin(0.1, q, qd, built.s0)
        return dyn(q, qd, o.qdot_ref, o.qddot_ref, zero)

    def step_adaptive():
        o = kin(0.1, q, qd, built.s0)
        return adaptive(q, qd, o.qdot_ref, o.qddot_ref, a_hat)

    loop = ContinuousLoop(follower, PinocchioPlant(robot))
    x = loop.pack(q, qd, built.s0, zero)
    clock = itertools.count(0.0, 1e-3)
    follower.reset(q, qd)
    rows = [
        {
            "item": f"{name}: PathFollower.step (checks + eq. 41 + law + state update)",
            "us": per_call(lambda: follower.step(next(clock), q, qd), n),
            "floor_us": floor_kin + floor_dyn,
        },
        {
            "item": f"{robot.name}: control step (projection + eq. 41 + eq. 42)",
            "us": per_call(step, n),
            "floor_us": floor_kin + floor_dyn,
        },
        {
            "item": f"{robot.name}: control step, adaptive (eq. 41 + eqs. 51-52)",
            "us": per_call(step_adaptive, n),
            "floor_us": floor_kin + floor_reg,
        },
        {
            "item": f"{robot.name}: closed-loop right-hand side (step + ABA)",
            "us": per_call(lambda: loop.rhs(0.1, x), n),
            "floor_us": floor_kin + floor_dyn + floor_aba,
        },
    ]
    del out
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the table to this JSON file")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args()
    n = 300 if args.quick else 2000
    rows = [
        *control_step_rows("default", n),
        *control_step_rows("panda-helix", n),
        *control_step_rows("panda-helix-pose", n)[:1],
    ]

    ref = Scenario.load("default", ["simulation.rtol=1e-12", "simulation.atol=1e-14"]).run()
    wall, res = best_of(lambda: Scenario.load("default").run(), 1 if args.quick else 3)
    dev = float(np.linalg.norm(res["e_xi"][-1] - ref["e_xi"][-1]))
    rows.append(
        {
            "item": "paper's 30-s scenario, end to end (rtol 1e-9, 100 Hz record)",
            "s": wall,
            "realtime_x": 30.0 / wall,
            "detail": f"|e(30) - e_ref(30)| = {dev:.1e} m, {res.meta['rhs_evaluations']} RHS",
        }
    )

    map_time, dm = best_of(lambda: delta_map(100), 3)
    rows.append(
        {
            "item": "Fig. 13 map, 10,000 configurations",
            "s": map_time,
            "detail": f"{int(np.isfinite(dm['delta']).sum())} projections",
        }
    )

    built = Scenario.load("default").build()
    samp_time, samp = best_of(
        lambda: simulate_sampled(built.follower, NonIdeal(rate=1000.0), duration=30.0), 1
    )
    cont = simulate(built.follower, duration=30.0)
    gap = float(np.abs(samp["e_xi"] - cont["e_xi"]).max())
    rows.append(
        {
            "item": "sampled controller, 1 kHz ZOH, 30 s (RK4 x 2 per period)",
            "s": samp_time,
            "realtime_x": 30.0 / samp_time,
            "detail": f"max |e - e_continuous| = {gap:.1e} m",
        }
    )

    # Issue 15's bar: panda with one scalar Kd = 20 (a stiff closed loop: rates up to ~3000 1/s on
    # the wrist) over 20 s must finish in <= 30 s wall; the stiffness guard moves it to LSODA.
    stiff_time, stiff = best_of(lambda: Scenario.load("panda-helix", ["control.Kd=20.0"]).run(), 1)
    switch = stiff.meta.get("method_switch") or {}
    rows.append(
        {
            "item": "panda, scalar Kd = 20, 20 s (target <= 30 s wall)",
            "s": stiff_time,
            "realtime_x": 20.0 / stiff_time,
            "detail": f"{stiff.meta['method']}"
            + (f" at t = {switch['t']:.2f} s" if switch else "")
            + f", {stiff.meta['rhs_evaluations']} RHS,"
            f" |e(20)| = {np.linalg.norm(stiff['e_xi'][-1]):.2e} m",
        }
    )
    auto_time, auto = best_of(lambda: Scenario.load("panda-helix", ['control.Kd="auto"']).run(), 1)
    rows.append(
        {
            "item": 'panda, Kd = "auto" (20/s x M_ii), 20 s',
            "s": auto_time,
            "realtime_x": 20.0 / auto_time,
            "detail": f"{auto.meta['method']}, {auto.meta['rhs_evaluations']} RHS",
        }
    )

    machine = (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}"
    )
    print(f"machine: {machine}\n")
    print(f"{'item':<66s} {'time':>12s} {'floor':>10s} {'ratio':>7s}  detail")
    for r in rows:
        if "us" in r:
            r["ratio"] = r["us"] / r["floor_us"]
            print(
                f"{r['item']:<66s} {r['us']:>9.1f} µs {r['floor_us']:>7.1f} µs {r['ratio']:>6.1f}x"
            )
        else:
            extra = f"{r['realtime_x']:.0f}x real time, " if "realtime_x" in r else ""
            print(f"{r['item']:<66s} {r['s']:>10.3f} s {'':>10s} {'':>7s}  {extra}{r['detail']}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": machine, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
