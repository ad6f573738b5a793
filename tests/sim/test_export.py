"""A run's trajectory out (``pathctl export``): the CSV and the ROS 2 JointTrajectory fields against the
record itself, finite differences, a YAML parser, and a continuous joint's angle."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import yaml

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.sim.export import export, joint_positions, joint_trajectory
from pathctl.sim.results import Results
from tests.helpers import assert_bad_input, run_cli


@pytest.fixture(scope="module")
def run():
    return Scenario.load("default", ["simulation.duration=3.0"]).run()


def test_the_csv_at_the_records_instants_is_the_record(run, tmp_path):
    path = export(run, tmp_path / "t.csv", "csv")
    rows = list(csv.reader(path.open()))
    header, table = rows[0], np.array(rows[1:], dtype=float)
    assert header[:5] == ["t", "q1_position", "q1_velocity", "q1_acceleration", "q1_effort"]
    assert len(header) == 1 + 4 * 3 and len(table) == len(run["t"])
    np.testing.assert_allclose(table[:, 0], run["t"], atol=1e-12)
    for j in range(3):
        np.testing.assert_allclose(table[:, 1 + 4 * j], run["q"][:, j], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(table[:, 2 + 4 * j], run["qdot"][:, j], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(table[:, 4 + 4 * j], run["u"][:, j], rtol=1e-10, atol=1e-9)
    # q̈ of the interpolant against central differences of the recorded q̇ (100 Hz)
    t, v = run["t"], run["qdot"]
    fd = (v[2:] - v[:-2]) / (t[2:] - t[:-2])[:, None]
    acc = table[1:-1, 3::4]
    assert np.abs(acc - fd).max() < 1e-2 * np.abs(fd).max()


def test_the_joint_trajectory_resampled_is_consistent_and_yaml_reads_it(run, tmp_path):
    message = joint_trajectory(run, rate=20.0)
    assert message["joint_names"] == ["q1", "q2", "q3"]
    points = message["points"]
    times = [p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points]
    np.testing.assert_allclose(times, np.arange(len(points)) / 20.0, atol=1e-9)
    assert times[-1] == pytest.approx(3.0)
    assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in points)
    # between records the positions follow the record to the interpolation's order
    mid = np.array([p["positions"] for p in points])
    truth = np.column_stack([np.interp(times, run["t"], run["q"][:, j]) for j in range(3)])
    assert np.abs(mid - truth).max() < 1e-4
    written = export(run, tmp_path / "t.yaml", "jointtrajectory", rate=20.0)
    assert yaml.safe_load(written.read_text()) == json.loads(json.dumps(message))
    as_json = export(run, tmp_path / "t.json", "jointtrajectory", rate=20.0)
    assert json.loads(as_json.read_text()) == json.loads(json.dumps(message))


def test_a_continuous_joints_position_is_its_unwrapped_angle():
    t = np.linspace(0.0, 4.0, 401)
    angle = 2.5 * t  # ten radians: past ±π three times
    q = np.column_stack([np.cos(angle), np.sin(angle), 0.1 * t])
    res = Results(
        {"t": t, "q": q, "qdot": np.column_stack([2.5 + 0 * t, 0.1 + 0 * t]), "u": 0 * q[:, 1:]},
        {"joint_names": ["wrist", "slide"], "joint_nq": [2, 1]},
    )
    np.testing.assert_allclose(joint_positions(res)[:, 0], angle, atol=1e-12)
    stale = Results(res.arrays, {"joint_names": ["wrist", "slide"], "joint_nq": [1, 1]})
    with pytest.raises(InvalidParameterError, match="older pathctl"):
        joint_positions(stale)


@pytest.mark.slow
def test_the_command_writes_beside_the_results_and_refuses_bad_input(tmp_path):
    out = tmp_path / "run"
    assert run_cli("run", "--out", str(out), "--no-plots", "--no-html",
                   "--set", "simulation.duration=1.0").returncode == 0  # fmt: skip
    done = run_cli("export", str(out / "results.npz"))
    assert done.returncode == 0, done.stderr
    assert (out / "trajectory.csv").is_file()
    done = run_cli("export", str(out / "results.npz"), "--format", "jointtrajectory", "--rate", "5")
    assert done.returncode == 0 and (out / "trajectory.yaml").is_file()
    assert len(yaml.safe_load((out / "trajectory.yaml").read_text())["points"]) == 6
    assert_bad_input(run_cli("export", str(out / "results.npz"), "--format", "bag"), "bag")
    assert_bad_input(run_cli("export", str(out / "results.npz"), "--rate", "-1"), "rate")
    assert_bad_input(run_cli("export", str(tmp_path / "none.npz")), "none.npz")
    assert_bad_input(
        run_cli("export", str(out / "results.npz"), "--out", str(out / "results.npz")), "itself"
    )


def test_a_partial_run_or_one_beyond_its_limits_is_not_exported_for_an_arm(tmp_path):
    """A trajectory headed for a real controller: a run that stopped early, or whose arm broke
    a velocity limit (the loop not keeping them), is refused in one line naming the first
    problem (one CSV held panda's joint 4 at 3.4x its limit without a word); ``--unchecked``
    writes it with a warning per problem."""
    import warnings

    from pathctl.sim.export import ExportWarning

    fast = Scenario.load(
        "default",
        ["simulation.duration=1.0", "limits.enabled=false", "limits.velocity=[0.05, 0.05, 0.05]"],
    ).run()
    assert fast.status == "completed" and fast.limit_violations()
    with pytest.raises(InvalidParameterError, match=r"not exported for an arm: its velocity of"):
        export(fast, tmp_path / "fast.csv", "csv")
    assert not (tmp_path / "fast.csv").exists()
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        export(fast, tmp_path / "fast.csv", "csv", checked=False)
    assert (tmp_path / "fast.csv").is_file()
    assert said and all(issubclass(w.category, ExportWarning) for w in said)
    assert "exported unchecked: its velocity of" in str(said[0].message)
    stopped = Scenario.load("default", ["simulation.duration=1.0"]).run()
    stopped.meta["status"], stopped.meta["reason"] = "stopped", "the margin fell under 0.05"
    stopped.save(tmp_path / "stopped.npz")
    done = run_cli("export", str(tmp_path / "stopped.npz"), "--out", str(tmp_path / "s.csv"))
    assert_bad_input(done, "the run stopped at t = ", "(partial)", "--unchecked")
    done = run_cli(
        "export", str(tmp_path / "stopped.npz"), "--out", str(tmp_path / "s.csv"), "--unchecked"
    )
    assert done.returncode == 0 and (tmp_path / "s.csv").is_file()
    assert "pathctl: warning: s.csv exported unchecked: the run stopped" in done.stderr


def test_nan_or_inf_is_never_exported(run, tmp_path):
    """A record holding NaN or inf (a crafted or damaged results file) is not written as bare
    NaN/Infinity in JSON or 'nan' in YAML: refused, checked or not, naming the value."""
    crafted = Results.load(run.save(tmp_path / "r.npz"))
    crafted.arrays["u"][5, 1] = np.nan
    for fmt, name in (("csv", "t.csv"), ("jointtrajectory", "t.json")):
        for checked in (True, False):
            with pytest.raises(InvalidParameterError, match="effort of q2 is nan"):
                export(crafted, tmp_path / name, fmt, checked=checked)
        assert not (tmp_path / name).exists()


def test_an_export_rate_past_its_bound_is_refused(run, tmp_path):
    """``--rate 1e9`` tried 7.45 GiB: refused in one line, before any sample is made."""
    from pathctl.sim.export import MAX_SAMPLES

    with pytest.raises(InvalidParameterError, match=f"past the {MAX_SAMPLES:,} an export writes"):
        export(run, tmp_path / "t.csv", "csv", rate=1e9)
    assert not (tmp_path / "t.csv").exists()
