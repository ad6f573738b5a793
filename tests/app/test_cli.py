"""The command line, run in-process: files written, exit codes, help texts."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pathctl.app.cli import build_parser, main
from tests.helpers import run_cli


def test_run_writes_results_summary_and_plots(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--set", "simulation.duration=3.0", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "|e_xi| final" in text and "peak |u|" in text and "smallest margin" in text
    for name in ("results.npz", "summary.json", "errors.png", "controls.png", "singularity.png"):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["t_final"] == pytest.approx(3.0)
    with np.load(out / "results.npz") as f:
        assert f["q"].shape[1] == 3
        assert json.loads(str(f["meta"]))["scenario"]["simulation"]["duration"] == 3.0
    (out / "errors.png").unlink()
    assert main(["plot", str(out / "results.npz")]) == 0
    assert (out / "errors.png").is_file()


def test_stopped_run_exits_1_and_keeps_its_record(tmp_path, capsys):
    out = tmp_path / "stopped"
    code = main(
        [
            "run",
            "paper-on-sf",
            "--set",
            "initial.q=[0.0, -0.8, 1.8]",
            "--no-plots",
            "--out",
            str(out),
        ]
    )
    assert code == 1
    assert "stopped early" in capsys.readouterr().err
    assert (out / "results.npz").is_file()


def test_bad_input_exits_2_with_the_valid_names(tmp_path, capsys):
    assert main(["run", "--set", 'frame.variant="frenet"', "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown frame 'frenet'" in err and "bishop-sf-init" in err
    assert main(["run", "no-such-scenario"]) == 2
    assert "default" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "missing.npz")]) == 2


def test_scenarios_lists_the_paper_cases(capsys):
    assert main(["scenarios"]) == 0
    text = capsys.readouterr().out
    for name in ("default", "paper-on-sf", "paper-off-bishop-arbitrary", "paper-adaptive-sf"):
        assert name in text


@pytest.mark.parametrize("command", ["run", "plot", "scenarios", "frames"])
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args([command, "--help"])
    assert exit_info.value.code == 0
    assert len(capsys.readouterr().out) > 200


def test_compare_prints_plain_bars_and_writes_markdown(tmp_path):
    done = run_cli("compare", "--only", "degrees", "--duration", "1", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "\\|" not in done.stdout and "|e_ξ|" in done.stdout
    assert "\\|e_ξ\\|" in (tmp_path / "degrees.md").read_text()


def test_a_reader_that_leaves_early_gets_no_error():
    import subprocess

    from tests.helpers import CLI

    for args in (["robot", "panda"], ["scenarios"]):
        proc = subprocess.Popen(
            [CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        proc.stdout.close()  # the reader is gone before the first line (`| head -0`)
        _, err = proc.communicate(timeout=60)
        assert err == "" and proc.returncode == 141, (args, proc.returncode, err)
