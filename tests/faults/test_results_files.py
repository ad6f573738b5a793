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


def test_a_results_file_whose_urdf_changed_is_not_shown_on_it(tmp_path):
    (tmp_path / "arm.urdf").write_text(ARM4.read_text())
    write_scenario(
        tmp_path / "s.toml",
        robot={"name": "arm.urdf", "frame": "tip"},
        path={"type": "circle", "center": [0.3, 0.0, 0.7], "radius": 0.15},
        initial={"q": [0.0, 0.5, 1.0, 0.5]},
        simulation={"duration": 0.5},
    )
    done = run_cli("run", "s.toml", "--out", "out", "--no-plots", "--no-html", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    with (tmp_path / "arm.urdf").open("a") as fh:
        fh.write("<!-- edited -->\n")
    done = run_cli("view", "out/results.npz", "--html", "v.html", cwd=tmp_path)
    assert_bad_input(done, "SHA-256")
    assert not (tmp_path / "v.html").exists()
