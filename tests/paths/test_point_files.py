"""Point files as users have them: a header or none, any common delimiter, NPY; errors that name
the line and the word; file values from the command line resolved from the working directory."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.registry import load_points

POINTS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.5]])


@pytest.mark.parametrize(
    "text",
    [
        "x,y,z\n0,0,0\n1,0,0\n1,1,0\n0,1,0.5\n",  # on main: "could not convert string 'x'"
        "X, Y, Z\n0, 0, 0\n1, 0, 0\n1, 1, 0\n0, 1, 0.5\n",
        "# a measurement\n0 0 0\n1 0 0\n1 1 0\n0 1 0.5\n",
        "0;0;0\n1;0;0\n1;1;0\n0;1;0.5\n",
        "0\t0\t0\n1\t0\t0\n1\t1\t0\n0\t1\t0.5\n",
        "t,x,y,z,quality\n0,0,0,0,1\n1,1,0,0,1\n2,1,1,0,1\n3,0,1,0.5,1\n",
        '"z","y","x"\n0,0,0\n0,0,1\n0,1,1\n0.5,1,0\n',
    ],
)
def test_point_files_with_and_without_headers(tmp_path, text):
    file = tmp_path / "points.csv"
    file.write_text(text)
    assert np.array_equal(load_points(str(file)), POINTS)


def test_npy(tmp_path):
    np.save(tmp_path / "p.npy", POINTS)
    assert np.array_equal(load_points(str(tmp_path / "p.npy")), POINTS)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("0 0 0\n1 0 0\n1 abc 0\n", "line 3: 'abc' is not a number"),
        ("0,0,0\n1,0\n", "line 2: 2 columns"),
        ("a,b,c,d\n0,0,0,0\n", "line 1: the header 'a,b,c,d' names no x, y, z"),
        ("# nothing\n", "it holds no rows"),
    ],
)
def test_unreadable_point_files_name_the_line(tmp_path, text, fragment):
    file = tmp_path / "bad.txt"
    file.write_text(text)
    with pytest.raises(InvalidParameterError, match=fragment):
        load_points(str(file))


def test_a_five_thousand_point_csv_reads(tmp_path):
    t = np.linspace(0.0, 1.0, 5000)
    pts = np.column_stack([np.cos(t), np.sin(t), t])
    file = tmp_path / "track.csv"
    file.write_text("x,y,z\n" + "\n".join(",".join(f"{v:.17g}" for v in p) for p in pts))
    assert np.array_equal(load_points(str(file)), pts)


def test_set_file_values_resolve_from_the_working_directory(tmp_path, monkeypatch):
    folder, elsewhere = tmp_path / "scenarios", tmp_path / "work"
    folder.mkdir()
    elsewhere.mkdir()
    (folder / "pts.csv").write_text("0 0 0\n1 0 0\n1 1 0\n0 1 0\n")
    (elsewhere / "pts.csv").write_text("x,y,z\n0,0,0\n2,0,0\n2,2,0\n0,2,0\n")
    (folder / "s.toml").write_text(
        'extends = "rtr-bspline"\n[path]\ntype = "waypoints"\npoints = "pts.csv"\n'
    )
    monkeypatch.chdir(elsewhere)
    own = Scenario.load(folder / "s.toml")
    assert own["path"]["points"] == str(folder / "pts.csv")
    over = Scenario.load(folder / "s.toml", ['path.points="pts.csv"'])
    assert over["path"]["points"] == str(elsewhere / "pts.csv")  # absolute, kept in the results
    monkeypatch.chdir(tmp_path)  # the resolved scenario does not depend on where it runs from
    curve = over.make_curve()
    assert np.allclose(curve(curve.s_max), [0.0, 2.0, 0.0])
