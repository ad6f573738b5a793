"""Global path following: the non-orthogonal formulation, and B-spline paths of chosen degree."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError, ProjectionError, SmoothnessError
from pathctl.frames import Bishop, SerretFrenet
from pathctl.paths.splines import BSplinePath
from pathctl.sim import RunConfig
from pathctl.sim.continuous import simulate

RNG = np.random.default_rng(9)
POINTS = Scenario.load("rtr-bspline")["path"]["points"]


def test_converges_from_a_start_the_orthogonal_formulations_refuse():
    for form in ("off-path", "on-path"):
        with pytest.raises(ProjectionError, match="no orthogonal projection"):
            Scenario.load(
                "rtr-helix-nonorthogonal",
                [f'control.formulation="{form}"', 'initial.start="projection"'],
            ).build()
    r = Scenario.load("rtr-helix-nonorthogonal").run()
    assert r.status == "completed"
    dist = np.linalg.norm(r["d"], axis=1)  # all three components of d are controlled
    assert dist[0] > 0.5 and dist[-1] < 1e-5
    assert abs(r["sdot"][-1] - 0.2) < 1e-4  # the virtual object ends at the prescribed pace
    t = r["t"]
    m = (t > 10) & (t < 25)
    assert -np.polyfit(t[m], np.log(dist[m]), 1)[0] == pytest.approx(0.5, rel=0.02)  # ḋ = -K_k d
    assert np.all(np.isnan(r["margin"]))  # no orthogonal singularity to measure


@pytest.mark.slow
def test_beyond_the_orthogonal_bound():
    over = ["initial.q=[0.0, -0.6601, 1.8]", "initial.start=3.1573"]
    with pytest.raises(InvalidParameterError, match="orthogonal singularity"):
        Scenario.load("default", over).build()  # κ d2 = 2.25 > 1
    # the formulation's reach, with the arm's limits off as in the paper (it needs 7.7 kN on q2),
    # in the paper's idealized continuous loop (a 1-kHz controller diverges on such torques)
    free = [
        'control.formulation="non-orthogonal"',
        "limits.enabled=false",
        "simulation.loop=continuous",
    ]
    r = Scenario.load("default", over + free).run()
    assert r.status == "completed" and np.linalg.norm(r["d"][-1]) < 1e-4


def test_on_the_path_the_formulations_agree():
    """Started on the path and at the pace, off-path and non-orthogonal stay on it identically
    (the on-path formulation cannot start there: δ = 0 is its singularity)."""
    q0 = np.array([0.0, -0.8660254037844386, 2.0943951023931957])  # p(0) = r(0) = (1, 0, 0)
    runs = {}
    for form in ("off-path", "non-orthogonal"):
        b = Scenario.load(
            "default",
            [
                f'control.formulation="{form}"',
                "initial.start=0.0",
                f"initial.q={q0.tolist()}",
                "simulation.duration=5.0",
            ],
        ).build()
        robot = b.robot
        qdot0 = np.linalg.solve(robot.jacobian(q0), b.frame.at(0.0).T * 0.2)  # moving at the pace
        b.follower.reset(b.follower.q0, qdot0, s=0.0)
        runs[form] = simulate(b.follower, RunConfig(duration=5.0))
    a, c = runs["off-path"], runs["non-orthogonal"]
    np.testing.assert_allclose(a["q"], c["q"], atol=1e-7)
    assert np.abs(a["e_xi"]).max() < 1e-7 and np.abs(c["d"]).max() < 1e-7
    with pytest.raises(InvalidParameterError, match="orthogonal singularity"):
        Scenario.load(
            "default",
            ['control.formulation="on-path"', "initial.start=0.0", f"initial.q={q0.tolist()}"],
        ).build()


@pytest.mark.parametrize("variant", ["serret-frenet", "bishop-sf-init"])
def test_qddot_ref_is_exact_non_orthogonal(variant):
    b = Scenario.load("rtr-helix-nonorthogonal", [f'frame.variant="{variant}"']).build()
    kin = b.follower.kinematics
    q = b.follower.q0 + RNG.uniform(-0.1, 0.1, 3)
    qdot = RNG.normal(scale=0.3, size=3)
    out = kin(0.4, q, qdot, b.s0 + 0.2)
    h = 1e-6
    plus = kin(0.4 + h, q + h * qdot, qdot, b.s0 + 0.2 + h * out.sdot).qdot_ref
    minus = kin(0.4 - h, q - h * qdot, qdot, b.s0 + 0.2 - h * out.sdot).qdot_ref
    fd = (plus - minus) / (2 * h)
    np.testing.assert_allclose(out.qddot_ref, fd, atol=1e-6 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("degree", [2, 3, 4, 5])
def test_bspline_degree_class_and_arc_length(degree):
    path = BSplinePath(POINTS, degree)
    assert path.smoothness == degree - 1
    s = np.linspace(0.0, path.length, 1001)
    assert np.abs(np.linalg.norm(path(s, 1), axis=1) - 1.0).max() < 1e-12
    # Arc length against an adaptive quadrature of |g'(u)|, knot span by knot span.
    g1 = path._g.derivative(1)
    knots = np.unique(path._g.t)
    total = sum(
        quad(lambda u: np.linalg.norm(g1(u)), a, b, epsabs=1e-13, epsrel=1e-13)[0]
        for a, b in zip(knots[:-1], knots[1:], strict=True)
    )
    assert abs(total - path.length) < 1e-10
    np.testing.assert_allclose(path(0.0), POINTS[0], atol=1e-12)  # clamped ends
    np.testing.assert_allclose(path(path.length), POINTS[-1], atol=1e-12)
    Bishop(path)  # every degree: C2, or C1 made of polynomial pieces
    if degree >= 4:
        SerretFrenet(path)
    else:
        with pytest.raises(SmoothnessError, match="C3"):
            SerretFrenet(path)


def test_bspline_bad_input():
    with pytest.raises(
        InvalidParameterError, match=r"degree = 6 is out of range: give a whole number in \[2, 5\]"
    ):
        BSplinePath(POINTS, 6)
    with pytest.raises(InvalidParameterError, match="at least 4 control points"):
        BSplinePath(POINTS[:3], 3)


@pytest.mark.slow
def test_higher_degree_smooths_the_forces():
    from pathctl.app.compare import degree_table

    rows = {r["degree"]: r for r in degree_table(duration=10.0)}
    # A degree-2 path has curvature jumps: its torque rate is far above a quintic's.
    assert max(rows[2]["peak_du"]) > 10 * max(rows[5]["peak_du"])
    assert max(rows[3]["peak_du"]) > max(rows[5]["peak_du"])
