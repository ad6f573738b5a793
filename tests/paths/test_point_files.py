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


def test_a_byte_order_mark_is_not_part_of_the_first_point(tmp_path):
    """A CSV saved with a UTF-8 byte-order mark (spreadsheets write one) before a numeric first
    row: that row is a point (it was taken for a header and dropped)."""

    path = tmp_path / "bom.csv"
    path.write_text("1,2,3\n4,5,6\n7,8,9\n", encoding="utf-8-sig")
    assert path.read_bytes().startswith(b"\xef\xbb\xbf")
    np.testing.assert_array_equal(load_points(str(path)), [[1, 2, 3], [4, 5, 6], [7, 8, 9]])


def test_npy_files_of_complex_numbers_or_a_lying_header_are_refused(tmp_path):
    """A complex ``.npy`` was cast to real with only numpy's warning; one whose header claims
    (1e11, 3) tried to allocate 2.2 TiB. Both are refused in one line, before any allocation;
    integers are read as numbers."""
    import numpy.lib.format as fmt

    np.save(tmp_path / "complex.npy", np.array([[1 + 1j, 2, 3], [4, 5, 6]]))
    with pytest.raises(InvalidParameterError, match="complex128 values; give real numbers"):
        load_points(str(tmp_path / "complex.npy"))
    with open(tmp_path / "huge.npy", "wb") as fh:
        fmt.write_array_header_1_0(
            fh, {"descr": "<f8", "fortran_order": False, "shape": (100_000_000_000, 3)}
        )
        fh.write(b"\0" * 48)
    with pytest.raises(InvalidParameterError, match=r"header claims shape \(100000000000, 3\)"):
        load_points(str(tmp_path / "huge.npy"))
    np.save(tmp_path / "ints.npy", np.array([[0, 0, 0], [1, 0, 0]]))
    assert load_points(str(tmp_path / "ints.npy")).shape == (2, 3)


@pytest.mark.parametrize(
    ("row", "why"),
    [
        ("1e308,0,0", r"row 1 of the waypoints lies 1e\+308 m out, past the 10000 m"),
        ("9" * 400 + ",0,0", r"waypoints must be finite numbers; row 1 is \[inf"),
    ],
)
def test_a_row_that_overflows_is_named(tmp_path, row, why):
    """A 1e308 row was refused as "waypoints 0 and 1 coincide", a 400-digit one as not finite
    without saying where."""
    from pathctl.paths.splines import WaypointSpline

    table = tmp_path / "p.csv"
    table.write_text(f"0,0,0\n{row}\n1,1,0\n0,1,0\n")
    with pytest.raises(InvalidParameterError, match=why):
        WaypointSpline(load_points(str(table)), 3)
