"""Steps that meet a path's breakpoints instead of straddling them (``sim.seams.Seams``): a
hand-written arm on a polyline with rounded corners, whose curvature jumps at each of the joins."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.paths import Helix
from pathctl.sim import continuous, seams
from tests.conftest import ARM4

CORNERS = """
[robot]
name = "arm4.urdf"
frame = "tip"

[path]
type = "polyline"
points = [[0.25, -0.15, 0.75], [0.35, 0.0, 0.75], [0.35, 0.1, 0.65], [0.25, 0.2, 0.65]]
blend_radius = 0.04

[frame]
variant = "bishop-arbitrary"
n1_0 = [1.0, 0.0, 0.0]

[control]
Kk = 1.0

[pace]
sdot = 0.06

[initial]
q = [0.0, 0.5, 1.0, 0.5]
window = [0.0, 0.3]

[simulation]
duration = 4.0
"""


BACKWARD = [  # the arm starts near the path's end and s_d runs back towards its start
    "pace.sdot=-0.06",
    "initial.window=[0.2, 0.4557]",
    "initial.q=[0.631, -0.279, 1.819, 1.020]",
    "frame.n1_0=[0.0, 0.0, 1.0]",
]


#: The integrator's seams are the continuous run's (the digital controller steps at its rate).
IDEALIZED = "simulation.loop=continuous"


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [[], BACKWARD], ids=["forward", "backward"])
def test_a_run_meets_every_join_it_passes_and_keeps_its_accuracy(tmp_path, monkeypatch, overrides):
    shutil.copy(ARM4, tmp_path / "arm4.urdf")
    (tmp_path / "corners.toml").write_text(CORNERS)
    scenario = str(tmp_path / "corners.toml")
    overrides = [*overrides, IDEALIZED]
    run = Scenario.load(scenario, overrides).run()
    breaks = Scenario.load(scenario).make_curve().breakpoints
    lo, hi = sorted((run["s"][0], run["s"][-1]))
    passed = int(np.sum((breaks > lo) & (breaks < hi)))
    assert passed == 2  # (forward, s first moves back a little: the arm starts 0.33 m off the path)
    assert run.status == "completed" and run.meta["breakpoints_met"] == passed
    # the reference: tight tolerances, and steps that straddle the joins as they come
    monkeypatch.setattr(seams.Seams, "aim", lambda self, solver, duration: None)
    tight = Scenario.load(
        scenario, [*overrides, "simulation.rtol=1e-12", "simulation.atol=1e-14"]
    ).run()
    assert tight.meta["breakpoints_met"] == 0
    # measured: s and e_xi within 4e-12, q within 5e-11 rad (a restart moves s by < atol)
    assert np.abs(run["s"] - tight["s"]).max() < 1e-10
    assert np.abs(run["e_xi"] - tight["e_xi"]).max() < 1e-10
    assert np.abs(run["q"] - tight["q"]).max() < 1e-9
    assert run.meta["rhs_evaluations"] < tight.meta["rhs_evaluations"]


def test_a_smooth_path_has_no_seams():
    assert Scenario.load("paper-off-bishop-sf-init").run().meta["breakpoints_met"] == 0


@pytest.mark.slow
def test_restarts_only_where_the_right_hand_side_loses_smoothness():
    """A quintic spline is C4: under Bishop (which reads r''') the right-hand side stays C1 at
    its knots, so the integrator does not restart there; a cubic spline's knots (C2) and a
    line-arc path's joins (C1) still restart it."""
    from pathctl.app.scenario import Scenario
    from pathctl.sim.base import joins

    quintic = Scenario.load("rtr-bspline", ['path.type="waypoints"', "path.degree=5"]).follower()
    cubic = Scenario.load("rtr-bspline", ['path.type="waypoints"', "path.degree=3"]).follower()
    linearc = Scenario.load("panda-linearc").follower()
    assert quintic.path.breakpoints.size and not joins(quintic)[0].size
    assert np.array_equal(joins(cubic)[0], cubic.path.breakpoints)
    assert np.array_equal(joins(linearc)[0], linearc.path.breakpoints)
    run = Scenario.load("rtr-bspline", ['path.type="waypoints"', "path.degree=5", IDEALIZED]).run()
    assert run.meta["breakpoints_met"] == 0


@pytest.mark.slow
def test_long_steps_end_just_past_a_smooth_knot(monkeypatch):
    """The default helix as 81 quintic waypoints: once the steps grow to half a knot interval
    (0.5 s at 0.2 m/s), each ends just past the knot ahead instead of straddling it. The run
    meets the same trajectory as straddling (to well under the tolerances' effect, 1e-8 rad), with
    no restart, and takes at least a tenth fewer right-hand sides (2252 -> 1901 when written)."""
    knots = Helix(1.0, 0.1).jet(np.linspace(0.0, 8.0, 81), 0)[0].tolist()
    overrides = ['path.type="waypoints"', f"path.points={knots}", "path.degree=5", IDEALIZED]
    aimed = Scenario.load("default", overrides).run()
    rough_only = continuous.joins

    def straddled(follower):
        return rough_only(follower)[0], np.empty(0)

    monkeypatch.setattr(continuous, "joins", straddled)
    plain = Scenario.load("default", overrides).run()
    assert aimed.meta["breakpoints_met"] == plain.meta["breakpoints_met"] == 0
    np.testing.assert_allclose(aimed["q"], plain["q"], atol=1e-8)
    np.testing.assert_allclose(aimed["s"], plain["s"], atol=1e-9)
    assert aimed.meta["rhs_evaluations"] < 0.9 * plain.meta["rhs_evaluations"]
