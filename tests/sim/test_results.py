"""Results: stacking records, saving and loading one npz that plain numpy opens, the summary."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pathctl.exceptions import PathctlError
from pathctl.sim.recorder import stack_records
from pathctl.sim.results import Results
from pathctl.sim.summary_text import summary_text


def _results() -> Results:
    t = np.linspace(0.0, 1.0, 5)
    records = [
        {
            "t": ti,
            "e_xi": np.array([0.0, np.exp(-ti), 0.0]),
            "u": np.array([1.0, -2.0 * (1 + ti)]),
            "margin": 1.0 - 0.1 * ti,
            "d": np.array([1e-9 * ti, 0.0, 0.0]),
        }
        for ti in t
    ]
    return Results(stack_records(records), {"status": "completed", "joint_names": ["a", "b"]})


def test_records_stack_into_arrays_over_time():
    r = _results()
    assert r["t"].shape == (5,) and r["e_xi"].shape == (5, 3) and r["u"].shape == (5, 2)
    assert stack_records([]) == {}


def test_save_and_load_round_trip_and_plain_numpy_reads_it(tmp_path):
    r = _results()
    path = r.save(tmp_path / "sub" / "run.npz")
    back = Results.load(path)
    for key, value in r.arrays.items():
        np.testing.assert_array_equal(back[key], value)
    assert back.meta == r.meta
    with np.load(path, allow_pickle=False) as f:
        assert json.loads(str(f["meta"]))["joint_names"] == ["a", "b"]


def test_summary_reads_the_signals():
    s = _results().summary()
    assert s["final_error"] == pytest.approx(np.exp(-1.0))
    assert s["peak_error"] == pytest.approx(1.0)
    assert s["peak_abs_u"] == pytest.approx([1.0, 4.0])
    assert s["min_margin"] == pytest.approx(0.9)
    assert s["peak_abs_d1"] == pytest.approx(1e-9)
    assert "a: 1 N·m, b: 4 N·m" in summary_text(_results())


def test_missing_signal_and_missing_file_name_the_problem(tmp_path):
    with pytest.raises(PathctlError, match="recorded: t, e_xi"):
        _results()["nope"]
    with pytest.raises(PathctlError, match="no results file"):
        Results.load(tmp_path / "none.npz")
