"""Untrusted results files: forged headers, zip bombs and a URDF that changed since the
run are refused before anything is read or shown.

From the third fault pass; each case runs what a user runs (the installed CLI, or pathctl's
functions) and checks what is left behind.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pathctl.exceptions import PathctlError
from pathctl.sim.results import Results
from tests.conftest import ARM4
from tests.helpers import (
    assert_bad_input,
    run_cli,
    write_scenario,
)

# -- 5. untrusted results files --------------------------------------------------------------


def _forged(path: Path, shape: tuple[int, ...], payload: bytes = b"\0" * 64) -> Path:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("t.npy", header.getvalue() + payload)
    return path


@pytest.mark.parametrize("command", ["plot", "view"])
def test_a_header_that_claims_a_huge_array_is_refused_unread(tmp_path, command):
    bad = _forged(tmp_path / "r.npz", (10**12,))
    assert bad.stat().st_size < 400
    args = [command, str(bad)] + (["--html", str(tmp_path / "v.html")] if command == "view" else [])
    assert_bad_input(run_cli(*args, timeout=60), "claims 8000000000000 bytes")


def test_a_zip_bomb_is_refused_before_decompressing(tmp_path):
    bomb = tmp_path / "bomb.npz"
    header = io.BytesIO()
    n = 150 * 2**20 // 8  # 150 MiB of zeros, a few hundred kB compressed
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (n,)}
    )
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        with archive.open("t.npy", "w", force_zip64=True) as fh:
            fh.write(header.getvalue())
            chunk = b"\0" * 2**20
            for _ in range(150):
                fh.write(chunk)
    assert bomb.stat().st_size < 2**20
    with pytest.raises(PathctlError, match="MiB bound"):
        Results.load(bomb, max_bytes=100 * 2**20)
    with pytest.raises(PathctlError, match="not numbers"):
        Results.load(_object_array(tmp_path / "o.npz"))


def _object_array(path: Path) -> Path:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "|O", "fortran_order": False, "shape": (1,)}
    )
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("t.npy", header.getvalue() + b"\0" * 8)
    return path


def _short_run(folder: Path) -> Path:
    """A real run's results file in ``folder`` (the arm of tests/data copied there, 0.5 s)."""
    (folder / "arm.urdf").write_text(ARM4.read_text())
    write_scenario(
        folder / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.5, 1.0, 0.5]},
        simulation={"duration": 0.5},
    )
    done = run_cli("run", "s.toml", "--out", "out", "--no-plots", "--no-html", cwd=folder)
    assert done.returncode == 0, done.stderr
    return folder / "out" / "results.npz"


def test_a_results_file_whose_urdf_changed_is_not_shown_on_it(tmp_path):
    _short_run(tmp_path)
    with (tmp_path / "arm.urdf").open("a") as fh:
        fh.write("<!-- edited -->\n")
    done = run_cli("view", "out/results.npz", "--html", "v.html", cwd=tmp_path)
    assert_bad_input(done, "SHA-256")
    assert not (tmp_path / "v.html").exists()


# -- results files edited by hand or by a tool: each damage named, never a traceback -------------


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """A real run's results file, shared by the damage cases."""
    return _short_run(tmp_path_factory.mktemp("recorded"))


def _edited(source: Path, target: Path, arrays=None, meta=None, raw_meta=None) -> Path:
    import json

    with np.load(source) as f:
        kept = {k: f[k] for k in f.files if k != "meta"}
        table = json.loads(str(f["meta"]))
    for key, value in (arrays or {}).items():
        kept[key] = value(kept[key])
    table.update(meta or {})
    text = (
        raw_meta
        if raw_meta is not None
        else json.dumps({k: v for k, v in table.items() if v is not None})
    )
    np.savez(target, meta=np.array(text), **kept)
    return target


def _nan_at_5(q):
    q = q.copy()
    q[5, 1] = np.nan
    return q


def _repeat_t(t):
    t = t.copy()
    t[10] = t[5]
    return t


DAMAGE = {
    "q holds NaN": ({"arrays": {"q": _nan_at_5}}, "q is not finite at t = 0.05 s"),
    "q is 1-D": ({"arrays": {"q": lambda q: q[:, 0].copy()}}, "q has the shape (51,), not (51, k)"),
    "s is 2-D": ({"arrays": {"s": lambda s: s[:, None]}}, "s has the shape (51, 1), not (51,)"),
    "t repeats": (
        {"arrays": {"t": _repeat_t}},
        "t does not increase at row 10 (0.09 s, then 0.05 s)",
    ),
    "t runs back": ({"arrays": {"t": lambda t: t[::-1].copy()}}, "t does not increase at row 1"),
    "q wider than its joints": (
        {"arrays": {"q": lambda q: np.hstack([q, q])}},
        "q has 8 columns, its joints 4 coordinates",
    ),
    "names a number": ({"meta": {"joint_names": 5}}, "its meta joint_names is not a list of names"),
    "one name for four joints": (
        {"meta": {"joint_names": ["yaw"]}},
        "joint_units has 4 entries for 1 joint_names",
    ),
    "status a table": ({"meta": {"status": {"a": 1}}}, "its meta status is not a string"),
    "limits a string": ({"meta": {"limits": "x"}}, "its meta limits is not a table of names"),
    "position limits of numbers": (
        {"meta": {"position_limits": [1, 2]}},
        "position_limits is not a list of",
    ),
    "meta nested 100,000 deep": (
        {"raw_meta": '{"a": ' + "[" * 100_000 + "]" * 100_000 + "}"},
        "its meta nests too deeply",
    ),
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_damaged_results_are_refused_naming_the_damage(recorded, tmp_path, case):
    """From the fault pass: NaN arrays, a 1-D q, names that disagree with q, a t that repeats,
    deep metadata: tracebacks (IndexError, KeyError, RecursionError, scipy's ValueError) in
    export, plot and view, or a page drawn from NaN. Each is now one line naming the damage."""
    edit, why = DAMAGE[case]
    bad = _edited(recorded, tmp_path / "bad.npz", **edit)
    with pytest.raises(PathctlError, match=None) as info:
        Results.load(bad)
    assert why in str(info.value) and "\n" not in str(info.value), str(info.value)


@pytest.mark.parametrize(
    ("command", "case"),
    [
        ("export", "q is 1-D"),
        ("plot", "one name for four joints"),
        ("view", "meta nested 100,000 deep"),
    ],
)
def test_each_command_refuses_a_damaged_file_in_one_line(recorded, tmp_path, command, case):
    edit, why = DAMAGE[case]
    bad = _edited(recorded, tmp_path / "bad.npz", **edit)
    args = {"export": ["--out", "t.csv"], "plot": ["--out", "p"], "view": ["--html", "v.html"]}[
        command
    ]
    assert_bad_input(run_cli(command, str(bad), *args, cwd=tmp_path, timeout=60), why)
    assert not any(p.name in ("t.csv", "p", "v.html") for p in tmp_path.iterdir())


def test_joint_names_the_arm_does_not_have_are_not_exported_or_shown(recorded, tmp_path):
    """An edited file naming joints a, b, c, d was exported under those names (a controller would
    drive joints it does not have) and shown on the arm."""
    from pathctl.sim.export import export

    bad = _edited(recorded, tmp_path / "bad.npz", meta={"joint_names": ["a", "b", "c", "d"]})
    with pytest.raises(
        PathctlError, match="its joint names 'a', 'b', 'c', 'd' are not joints of the URDF"
    ):
        export(Results.load(bad), tmp_path / "t.csv", "csv")
    done = run_cli("view", str(bad), "--html", "v.html", cwd=tmp_path, timeout=60)
    assert_bad_input(done, "the results name the joints 'a', 'b', 'c', 'd', but arm4's are 'yaw'")
    nameless = _edited(
        recorded,
        tmp_path / "none.npz",
        meta={"joint_names": None, "joint_units": None, "joint_nq": None},
    )
    with pytest.raises(PathctlError, match=r"the results name no joints \(meta joint_names\)"):
        export(Results.load(nameless), tmp_path / "t.csv", "csv")
    assert export(Results.load(recorded), tmp_path / "t.csv", "csv").is_file()  # the real one goes
