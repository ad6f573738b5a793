"""Shared fixtures: the paper's helix (a = 1, b = 0.1) and its closed-form frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pathctl.paths import Helix

A, B = 1.0, 0.1


@pytest.fixture
def helix() -> Helix:
    return Helix(A, B)


def helix_closed_form(s: np.ndarray, a: float = A, b: float = B) -> dict[str, np.ndarray]:
    """T, N, B, κ, τ of the helix of eq. (57), derived by hand from r(s)."""
    c = np.hypot(a, b)
    phi = s / c
    z = np.zeros_like(s)
    t = np.stack([-a / c * np.sin(phi), a / c * np.cos(phi), z + b / c], axis=-1)
    n = np.stack([-np.cos(phi), -np.sin(phi), z], axis=-1)
    bn = np.stack([b / c * np.sin(phi), -b / c * np.cos(phi), z + a / c], axis=-1)
    return {"T": t, "N": n, "B": bn, "kappa": a / c**2, "tau": b / c**2}


DATA = Path(__file__).resolve().parent / "data"

#: Nine points winding around the RTR arm (the rtr-bspline scenario's control points, m): what a
#: user's waypoint path looks like, its first span turning sharply.
WAYPOINTS = [
    [1.35, 0.0, 0.0],
    [0.921, 0.503, 0.21],
    [0.729, 1.136, 0.227],
    [0.074, 1.047, 0.035],
    [-0.562, 1.228, -0.189],
    [-0.841, 0.628, -0.24],
    [-1.336, 0.191, -0.07],
    [-0.983, -0.368, 0.164],
    [-0.882, -1.022, 0.247],
]
#: A hand-written four-joint arm (yaw + three pitch joints, 0.9 m from the shoulder at z = 0.4 m).
ARM4 = DATA / "arm4.urdf"


@pytest.fixture
def arm4():
    from pathctl.robot import Robot

    return Robot.from_urdf(ARM4, "tip")


#: Test files that are end-to-end by nature (the installed CLI, signals and processes, sweeps, the
#: docs build, the examples, the wheel, a browser): every test in them is ``slow``. Elsewhere a
#: test that runs whole scenarios carries ``@pytest.mark.slow`` itself.
END_TO_END = (
    "faults/",
    "viz/",
    "app/test_cli.py",
    "app/test_sweep.py",
    "app/test_reproduce.py",
    "app/test_notebook.py",
    "test_docs.py",
    "test_examples.py",
    "test_packaging.py",
)


def pytest_collection_modifyitems(config, items):
    root = Path(__file__).resolve().parent
    for item in items:
        where = Path(str(item.fspath)).resolve().relative_to(root).as_posix()
        if where.startswith(END_TO_END):
            item.add_marker(pytest.mark.slow)
