"""The reproduction, shortened: every figure and the report are written, the numbers the report
quotes are recomputed here from the saved runs, and Table 1's checks pass."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pathctl.app.cli import main
from pathctl.app.report import _fmt
from pathctl.app.reproduce import decay_rate, scenario_list
from pathctl.sim.results import Results

EXPECTED = [
    "fig05-07_on_path_errors.png",
    "fig08_on_path_controls.png",
    "fig09_on_path_denominator.png",
    "fig10-11_off_path_errors.png",
    "fig12_off_path_delta.png",
    "fig13_delta_map.png",
    "fig14_off_path_controls.png",
    "fig15_adaptive_errors.png",
    "fig16_adaptive_controls.png",
    "fig17_estimation_error.png",
    "fig18_frames.png",
    "fig19-20_quaternions.png",
    "index.html",
    "numbers.json",
]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert (
        main(
            ["reproduce", "--out", str(out), "--duration", "3", "--map-size", "20", "--no-progress"]
        )
        == 0
    )
    return out


def test_every_file_is_written(reproduced):
    for name in EXPECTED:
        assert (reproduced / name).stat().st_size > 1000, name
    for key in scenario_list():
        assert (reproduced / "runs" / f"{key.replace('/', '_')}.npz").is_file()


def test_report_numbers_come_from_the_runs(reproduced):
    page = (reproduced / "index.html").read_text()
    numbers = json.loads((reproduced / "numbers.json").read_text())
    for key in scenario_list():
        res = Results.load(reproduced / "runs" / f"{key.replace('/', '_')}.npz")
        assert res["t"][-1] == pytest.approx(3.0)
        final = float(np.linalg.norm(res["e_xi"][-1]))
        assert numbers["runs"][key]["final_error"] == pytest.approx(final, rel=1e-12)
        row = page[page.index(f"<td>{key}</td>") :]
        row = row[: row.index("</tr>")]
        assert f"<td>{_fmt(final)}</td>" in row
        assert f"<td>{decay_rate(res):.4f}</td>" in row
        peak = np.abs(res["u"]).max(axis=0)
        assert ", ".join(f"{x:.2f}" for x in peak) in row
    q = numbers["quaternion_lengths"]
    assert f"<td>{q['serret-frenet']:.4f}</td>" in page
    assert q["serret-frenet"] == pytest.approx(30 / (2 * np.hypot(1.0, 0.1)), abs=1e-5)


def test_table1_every_row_confirmed(reproduced):
    numbers = json.loads((reproduced / "numbers.json").read_text())
    rows = numbers["table1"]
    assert len(rows) == 7
    assert all(r["confirmed"] for r in rows), [r for r in rows if not r["confirmed"]]
    page = (reproduced / "index.html").read_text()
    assert page.count('class="ok">confirmed') == 7


def test_one_figure_group_from_the_command_line(tmp_path, capsys):
    """`pathctl reproduce --group` replaces the former figure scripts: the group's files only."""
    out = tmp_path / "frames"
    assert main(["reproduce", "--group", "frames", "--out", str(out), "--no-progress"]) == 0
    written = sorted(p.name for p in out.iterdir())
    assert written == ["fig18_frames.png", "fig19-20_quaternions.png"]
    assert str(out / "fig18_frames.png") in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--group", "nope"])
    assert exc.value.code == 2
