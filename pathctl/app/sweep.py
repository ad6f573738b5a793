"""Parameter sweeps: a grid of scenario overrides x seeds, run in parallel, streamed into one CSV.

Each run is one scenario with ``section.key=value`` overrides; its row holds the overrides, the seed,
the outcome (status, reason, success), the error at the end, the peak |u| per joint, the wall time, the
arm's limits the run broke (``limits_broken``), the smallest time scale the limits set (``min_scale``)
and the smallest distance between the arm and itself or an obstacle (``min_clearance``, m).
Rows are appended to the CSV as runs finish, so an interrupted sweep keeps them, and a sweep started
again on the same file skips the runs already in it (matched by a run id hashed from the overrides).
A run that fails is a row with status "failed" and its reason. Runs execute in a local process pool
(all cores by default) or on a Dask distributed cluster (``scheduler``: an address, or "local" for a
two-worker local cluster).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import os
import sys
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

from pathctl.app.sweep_table import Table
from pathctl.exceptions import InvalidParameterError, PathctlError

FIELDS = [
    "id",
    "scenario",
    "overrides",
    "seed",
    "status",
    "success",
    "final_error",
    "peak_abs_u",
    "t_final",
    "reason",
    "wall_time",
    "limits_broken",
    "min_scale",
    "min_clearance",
]


def split_values(text: str) -> list[str]:
    """``v1,v2,[a, b]`` -> ["v1", "v2", "[a, b]"]: commas inside brackets or quotes stay."""
    out, depth, quote, cur = [], 0, "", ""
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
            continue
        cur += ch
    if cur.strip():
        out.append(cur.strip())
    return out


def parse_params(items: Iterable[str]) -> dict[str, list[str]]:
    """``["nonideal.noise_q=0,1e-3", ...]`` -> {"nonideal.noise_q": ["0", "1e-3"], ...}."""
    params: dict[str, list[str]] = {}
    for item in items:
        if "=" not in item:
            raise InvalidParameterError(f"--param {item!r} must look like section.key=v1,v2,...")
        key, values = item.split("=", 1)
        params[key.strip()] = split_values(values)
        if not params[key.strip()]:
            raise InvalidParameterError(f"--param {key} has no values")
    return params


def run_id(scenario: str, overrides: list[str]) -> str:
    """A stable identifier of one run of a sweep: the scenario and its sorted overrides, hashed."""
    return hashlib.sha1(json.dumps([scenario, overrides]).encode()).hexdigest()[:12]


def grid(
    scenario: str, params: dict[str, list[str]], seeds: int = 1, fixed: list[str] | None = None
) -> list[dict[str, Any]]:
    """Every combination of the parameter values, times ``seeds`` (set as nonideal.seed)."""
    if seeds < 1:
        raise InvalidParameterError(f"seeds must be >= 1, got {seeds}")
    keys = list(params)
    runs = []
    for combo in itertools.product(*(params[k] for k in keys)):
        for seed in range(seeds):
            overrides = [
                *(fixed or []),
                *(f"{k}={v}" for k, v in zip(keys, combo, strict=True)),
                f"nonideal.seed={seed}",
            ]
            runs.append(
                {
                    "id": run_id(scenario, overrides),
                    "scenario": scenario,
                    "overrides": overrides,
                    "seed": seed,
                }
            )
    return runs


#: Success tolerance on the final |e_ξ| (m).
SUCCESS_TOL = 1e-3
#: What a row's ``success`` means, as the summary prints it.
SUCCESS_RULE = f"completed with final |e_xi| < {SUCCESS_TOL:g} m, within the arm's limits"


def run_one(scenario: str, overrides: list[str], tol: float = SUCCESS_TOL) -> dict[str, Any]:
    """Run one scenario; never raises: a failure is a row with its reason."""
    from pathctl.app.scenario import Scenario

    row: dict[str, Any] = {
        "id": run_id(scenario, overrides),
        "scenario": scenario,
        "overrides": json.dumps(overrides),
    }
    wall = time.perf_counter()
    try:
        res = Scenario.load(scenario, overrides).run()
        error = float(np.linalg.norm(res["e_xi"][-1]))
        summary = res.summary()
        broken = [f"position {j}" for j in summary["joint_limit_violations"]] + [
            f"{kind} {j}" for kind, joints in summary["limit_violations"].items() for j in joints
        ]
        row.update(
            status=res.status,
            reason=res.reason,
            final_error=error,
            success=bool(res.status == "completed" and error < tol and not broken),
            limits_broken="; ".join(broken),
            min_scale=summary["min_scale"],
            min_clearance=summary.get("min_clearance", ""),
            peak_abs_u=json.dumps(np.round(np.abs(res["u"]).max(axis=0), 9).tolist()),
            t_final=float(res["t"][-1]),
        )
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure, whatever it is
        row.update(
            status="failed",
            reason=f"{type(exc).__name__}: {exc}",
            success=False,
            final_error="",
            peak_abs_u="",
            t_final="",
            limits_broken="",
            min_scale="",
            min_clearance="",
        )
    row["wall_time"] = time.perf_counter() - wall
    return row


def read_table(path: Path) -> list[dict[str, str]]:
    """The whole rows of a sweep table (a torn last line or a repeated header left out)."""
    return Table(path, FIELDS).read()


def _worker_init() -> None:
    """Pool workers end with the sweep: a parent-death signal (Linux), and Ctrl-C is the
    parent's to handle (the worker ignores SIGINT; the parent cancels and terminates).

    A forked worker inherits the CLI's handlers that turn SIGTERM and SIGHUP into Ctrl-C; they
    are put back to the default (the worker dies at once) so that a worker whose parent died, or
    that the parent terminates, cannot catch the signal as an interrupted run and wait on the call
    queue for ever, holding the table's lock."""
    import signal

    from pathctl.viz.meshcat_server import die_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    die_with_parent()


def sweep(
    scenario: str,
    params: dict[str, list[str]],
    out: str | Path,
    *,
    seeds: int = 1,
    fixed: list[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    limit: int | None = None,
    progress: bool = False,
) -> list[dict[str, str]]:
    """Run the grid's runs missing from ``out`` (at most ``limit`` of them); returns the table.

    The table is locked for the sweep (:class:`pathctl.app.sweep_table.Table`); rows are written whole
    as runs finish. Ctrl-C (or SIGTERM through the CLI) cancels the queued runs at once and keeps
    the finished rows. A worker process that dies (killed, out of memory, a crash in native code)
    breaks the pool: the runs it left unfinished are run again one by one, each in a fresh worker,
    and the one that kills its worker again becomes a "failed" row with that reason.
    """
    if workers is not None and workers < 1:
        raise InvalidParameterError(f"workers must be >= 1, got {workers}")
    if limit is not None and limit < 0:
        raise InvalidParameterError(f"limit must be >= 0, got {limit}")
    runs = grid(scenario, params, seeds, fixed)
    seen: set[str] = set()
    for r in runs:
        seed_key = json.dumps(r["overrides"])
        if seed_key in seen:
            raise InvalidParameterError(f"the grid repeats a run: {r['overrides']}")
        seen.add(seed_key)
    table = Table(out, FIELDS)
    bar = None
    with table:
        for note in table.repairs:
            print(f"pathctl: {table.path}: {note}", file=sys.stderr)
        done = {row["id"] for row in table.read()}
        todo = [r for r in runs if r["id"] not in done][: limit if limit is not None else None]

        def write(row: dict[str, Any], run: dict[str, Any]) -> None:
            row["seed"] = run["seed"]
            table.append(row)
            if bar is not None:
                bar.update()

        if progress and todo:
            from tqdm import tqdm

            bar = tqdm(total=len(todo), desc="sweep", unit="run")
        try:
            if scheduler:
                _on_dask(todo, scheduler, write)
            elif todo:
                broken = _on_pool(todo, workers or os.cpu_count() or 1, write)
                for run in broken:  # one at a time: find the run that kills its worker
                    if _on_pool([run], 1, write):
                        write(_crashed_row(run), run)
        finally:
            if bar is not None:
                bar.close()
    return read_table(Path(out))


def _crashed_row(run: dict[str, Any]) -> dict[str, Any]:
    return {
        "id": run["id"],
        "scenario": run["scenario"],
        "overrides": json.dumps(run["overrides"]),
        "status": "failed",
        "reason": "its worker process died while running it (killed, out of memory, or a crash)",
        "success": False,
        "final_error": "",
        "peak_abs_u": "",
        "t_final": "",
        "wall_time": "",
        "limits_broken": "",
        "min_scale": "",
        "min_clearance": "",
    }


def _on_pool(todo: list[dict[str, Any]], workers: int, write) -> list[dict[str, Any]]:
    """Run ``todo`` on a process pool, writing each row as it comes; returns the runs left
    unfinished by a broken pool (a worker died)."""
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), initializer=_worker_init)
    futures = {pool.submit(run_one, r["scenario"], r["overrides"]): r for r in todo}
    broken: list[dict[str, Any]] = []
    try:
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except BrokenProcessPool:
                broken.append(futures[fut])
                continue
            write(row, futures[fut])
    except BaseException:
        # Ctrl-C / SIGTERM: drop the queue now, end the workers, keep the rows written so far.
        # The workers are listed first: shutdown() forgets them.
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.terminate()
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.join(5.0)
        raise
    pool.shutdown(wait=True)
    return broken


def _on_dask(todo: list[dict[str, Any]], scheduler: str, write) -> None:
    from distributed import Client, LocalCluster
    from distributed import as_completed as dask_completed

    cluster = (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        if scheduler == "local"
        else None
    )
    try:
        client = Client(cluster if cluster is not None else scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        if cluster is not None:
            cluster.close()
        raise PathctlError(
            f"cannot reach the Dask scheduler at {scheduler!r} ({type(exc).__name__}: {exc}); give"
            " a reachable address such as tcp://127.0.0.1:8786, or 'local'"
        ) from exc
    try:
        futures = {
            client.submit(run_one, r["scenario"], r["overrides"], pure=False): r for r in todo
        }
        try:
            for fut in dask_completed(list(futures)):
                write(fut.result(), futures[fut])
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def comparable(table: list[dict[str, str]]) -> list[tuple]:
    """The table without wall times, sorted by run id: what two executions must agree on."""
    keys = [f for f in FIELDS if f != "wall_time"]
    return sorted(tuple(row[k] for k in keys) for row in table)
