"""Sweeps: parameter parsing, the grid, resuming, failures recorded, local pool and Dask alike."""

from __future__ import annotations

import pytest

from pathctl.app.sweep import (
    comparable,
    grid,
    parse_params,
    read_table,
    run_id,
    split_values,
    sweep,
)
from pathctl.exceptions import InvalidParameterError

SHORT = ["nonideal.enabled=true", "simulation.duration=2.0"]


def test_param_parsing():
    assert split_values("0,1e-3,[1.0, 2.0],'a,b'") == ["0", "1e-3", "[1.0, 2.0]", "'a,b'"]
    assert parse_params(["a.b=1,2"]) == {"a.b": ["1", "2"]}
    with pytest.raises(InvalidParameterError, match="section.key"):
        parse_params(["nothing"])
    runs = grid("default", {"a.b": ["1", "2"], "c.d": ["3"]}, seeds=3)
    assert len(runs) == 6 and len({r["id"] for r in runs}) == 6


PARAMS = {"nonideal.noise_q": ["0.0", "1e-3"], "control.Kk": ["0.5", "1.0"]}
FIXED = [*SHORT[:1], "simulation.duration=1.0"]


def test_interrupted_sweep_resumes_and_failures_are_recorded(tmp_path):
    out = tmp_path / "sweep.csv"
    first = sweep("default", PARAMS, out, fixed=FIXED, workers=2, limit=3)
    assert len(first) == 3  # "interrupted" after three runs
    full = sweep("default", PARAMS, out, fixed=FIXED, workers=2)
    assert len(full) == 4 and {r["id"] for r in first} <= {r["id"] for r in full}
    bad = sweep("default", {"control.Kk": ["-1.0"]}, tmp_path / "bad.csv", fixed=FIXED, workers=1)
    assert bad[0]["status"] == "failed" and "Kk = -1.0 is not a positive" in bad[0]["reason"]


def test_dask_local_cluster_gives_the_same_table(tmp_path):
    pytest.importorskip("distributed")
    local = sweep("default", PARAMS, tmp_path / "local.csv", fixed=FIXED, workers=2)
    dask = sweep("default", PARAMS, tmp_path / "dask.csv", fixed=FIXED, scheduler="local")
    assert comparable(local) == comparable(dask)
    assert len(read_table(tmp_path / "dask.csv")) == 4


def test_run_ids_name_the_run_not_the_order():
    a = run_id("default", ["control.Kk=0.5", "nonideal.seed=1"])
    assert a == run_id("default", ["control.Kk=0.5", "nonideal.seed=1"])
    assert a != run_id("default", ["control.Kk=1.0", "nonideal.seed=1"])
    assert a != run_id("rtr-helix-trapezoid", ["control.Kk=0.5", "nonideal.seed=1"])


def test_read_table_of_a_missing_file_is_empty(tmp_path):
    assert read_table(tmp_path / "none.csv") == []
