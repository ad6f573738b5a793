"""The paths layer loads only what it uses: numpy, not scipy.optimize, scipy.interpolate or
Pinocchio (0.35 s and 0.5 s of import each), until a spline or a projection needs them."""

from __future__ import annotations

import subprocess
import sys


def _loaded(code: str) -> set[str]:
    probe = "import sys; " + code + "; print(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_import_pathctl_paths_loads_no_scipy_solvers_nor_pinocchio():
    mods = _loaded("import pathctl.paths")
    assert "pathctl.paths" in mods
    for heavy in ("scipy.optimize", "scipy.interpolate", "pinocchio", "pathctl.app"):
        assert heavy not in mods, heavy


def test_a_spline_still_loads_them_when_used():
    mods = _loaded(
        "import numpy as np; from pathctl.paths import WaypointSpline;"
        " c = WaypointSpline(np.array([[0,0,0],[1,0,0],[1,1,0],[0,1,1.0]]), 3); c.project(np.zeros(3) + 0.5)"
    )
    assert "scipy.interpolate" in mods
