"""Closed-loop runs of the shipped scenarios, checked against what the theory predicts (Sections
3.3-5): exponential decay at K_k, orthogonality kept, Lyapunov functions (46), (54) non-increasing,
the on-path formulation's singularity, frame (in)dependence, lines, panda, clean failures."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from pathctl.app.scenario import Scenario, scenario_names
from pathctl.exceptions import (
    InvalidParameterError,
    PathctlError,
    UnknownNameError,
)
from pathctl.sim.results import Results


@functools.cache
def run(name: str, *overrides: str) -> Results:
    return Scenario.load(name, list(overrides)).run()


def fitted_rate(t, e, t0=10.0, t1=30.0):
    m = (t >= t0) & (t <= t1)
    return -np.polyfit(t[m], np.log(np.linalg.norm(e[m], axis=1)), 1)[0]


def test_default_run_decays_at_kk():
    r = run("default")
    assert r.status == "completed"
    t, e = r["t"], r["e_xi"]
    assert t[-1] == pytest.approx(30.0)
    # Once the dynamic loop has settled, ė = -K_k e (eq. 43): rate 0.5 1/s.
    assert fitted_rate(t, e) == pytest.approx(0.5, rel=0.02)
    assert np.linalg.norm(e[-1]) < 1e-5
    assert np.abs(r["d"][:, 0]).max() < 1e-8  # the orthogonality d1 is kept (eq. 30)
    assert np.all(r["delta"] < 0.0)  # Fig. 12: <dT/ds, p - r> < 0 all along
    # V2 of eq. (46) does not increase (up to the integration tolerance).
    assert np.diff(r["V"]).max() < 1e-9 * r["V"][0]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper-adaptive-sf", "paper-adaptive-bishop"])
def test_adaptive_runs_converge_with_bounded_estimates(name):
    r = run(name)
    assert r.status == "completed"
    e = np.linalg.norm(r["e_xi"], axis=1)
    assert e[-1] < 1e-4 * e.max()
    a_true = np.array(r.meta["a_true"])
    assert np.all(np.abs(r["a_hat"]) < 10 * np.abs(a_true).max())  # â bounded
    assert np.diff(r["V"]).max() < 1e-9 * r["V"][0]  # V2a of eq. (54) does not increase
    assert r["a_hat"].shape == (len(r["t"]), 1)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["sf", "bishop-sf-init"])
def test_on_path_formulation_approaches_its_singularity(variant):
    on = run(f"paper-on-{variant}")
    off = run(f"paper-off-{variant}", "initial.q=[0.0, -0.8, 1.2]")
    assert on.status == "completed"
    margin = on["margin"]
    # The singularity is on the path: |<dT/ds, p - r>| -> 0 as the robot reaches it (Fig. 9).
    assert margin[-1] < 1e-5 * margin[0]
    assert np.all(np.diff(margin[on["t"] > 10.0]) < 0)
    # With ṙ = T ṡ_d, ḋ1 = ṡ_d - ṡ: the orthogonality drifts by d1 = -(e_ξ1 - e_ξ1(0)) and the
    # robot leaves the normal plane during the approach, unlike the off-path run.
    e1, d1 = on["e_xi"][:, 0], on["d"][:, 0]
    np.testing.assert_allclose(d1, -(e1 - e1[0]), atol=1e-8)
    assert np.abs(d1).max() > 0.1
    assert np.abs(off["d"][:, 0]).max() < 1e-8
    assert np.abs(on["e_xi"][:, 0]).max() > 2 * np.abs(off["e_xi"][:, 0]).max()


def test_on_path_from_the_default_start_stops_cleanly(tmp_path):
    """From q3 = 1.8 rad the on-path loop reaches δ = 0 before settling: a clean, saved stop."""
    r = run("paper-on-sf", "initial.q=[0.0, -0.8, 1.8]")
    assert r.status == "stopped"
    assert 0.5 < r["t"][-1] < 2.0
    assert "t = " in r.reason
    path = r.save(tmp_path / "stopped.npz")
    with np.load(path) as f:  # plain numpy reads it
        assert f["t"].shape == f["e_xi"].shape[:1]
        meta = json.loads(str(f["meta"]))
        assert np.all(np.isfinite(f["u"]))
    assert meta["status"] == "stopped"


@pytest.mark.slow
def test_frames_share_e_xi1_and_differ_in_e_xi2_e_xi3():
    runs = {
        v: run(f"paper-off-{v}")
        for v in ("sf", "bishop-from-sf", "bishop-sf-init", "bishop-arbitrary")
    }
    ref = runs["bishop-sf-init"]["e_xi"]
    peak = np.abs(ref[:, 0]).max()
    for v in ("bishop-from-sf", "bishop-arbitrary"):
        assert np.abs(runs[v]["e_xi"][:, 0] - ref[:, 0]).max() < 1e-9
    sf = runs["sf"]["e_xi"]
    dev = np.abs(sf[:, 0] - ref[:, 0]).max()
    assert 0.0 < dev < 0.005 * peak  # the frames rotate relative to each other at τ ṡ
    # e_ξ2, e_ξ3: Serret–Frenet, Bishop (2 and 3 are the same frame) and Bishop arbitrary differ.
    arb = runs["bishop-arbitrary"]["e_xi"]
    assert np.abs(arb[:, 1:] - ref[:, 1:]).max() > 0.05
    assert np.abs(sf[:, 1:] - ref[:, 1:]).max() > 1e-4
    assert np.abs(runs["bishop-from-sf"]["e_xi"][:, 1:] - ref[:, 1:]).max() < 1e-8


@pytest.mark.slow
def test_straight_line_bishop_follows_serret_frenet_refuses():
    r = run("rtr-line-bishop", "simulation.loop=continuous")  # the law's own rate
    assert r.status == "completed"
    e = np.linalg.norm(r["e_xi"], axis=1)
    assert e[-1] < 0.01 * e.max()
    assert fitted_rate(r["t"], r["e_xi"], 6.0, 12.0) == pytest.approx(0.5, rel=0.02)
    # Frames that need N(s0) name the way out on a line: bishop-arbitrary with an n1_0 that works.
    for variant in ("serret-frenet", "bishop-sf-init", "bishop-from-sf"):
        with pytest.raises(
            InvalidParameterError, match=r'"bishop-arbitrary" with n1_0 = \[1\.0, 0'
        ):
            Scenario.load("rtr-line-bishop", [f'frame.variant="{variant}"']).build()
    fixed = run("rtr-line-bishop", 'frame.variant="bishop-arbitrary"', "frame.n1_0=[1.0, 0, 0]")
    assert fixed.status == "completed"


@pytest.mark.slow
def test_panda_follows_a_small_helix():
    r = run("panda-helix", "simulation.duration=8.0")
    assert r.status == "completed"
    e = np.linalg.norm(r["e_xi"], axis=1)
    assert e[-1] < 0.05 * e[0]
    assert np.abs(r["d"][:, 0]).max() < 1e-8
    assert r["q"].shape == (len(r["t"]), 7)


@pytest.mark.slow
def test_every_shipped_scenario_builds():
    for name in scenario_names():
        Scenario.load(name).build()


@pytest.mark.parametrize(
    "overrides, error, match",
    [
        (['frame.variant="frenet"'], UnknownNameError, "bishop-sf-init"),
        (['control.formulation="moved"'], InvalidParameterError, "'off-path', 'on-path'"),
        (['control.dynamic="pid"'], UnknownNameError, "computed-torque, adaptive"),
        (["control.Kk=-0.5"], InvalidParameterError, r"Kk = -0.5 is not a positive"),
        (["control.Kd=[100.0, 0.0, 100.0]"], InvalidParameterError, "positive definite"),
        (
            ["initial.q=[0.0, -0.8, 0.0]", "initial.start=0.0"],
            InvalidParameterError,
            "kinematic singularity",
        ),
        (
            ["path.offset=[5.0, 0.0, 0.0]", "initial.window=[0.0, 5.0]"],
            PathctlError,
            "reach|projection",
        ),
        (
            [
                "initial.start=0.0",
                'control.formulation="on-path"',
                "initial.q=[0.0, -0.8660254037844386, 2.0943951023931957]",
            ],
            InvalidParameterError,
            "orthogonal singularity",
        ),
        (['robot.frame="hand"'], UnknownNameError, "tip"),
        (["pace.speed=1.0"], UnknownNameError, "sdot"),
    ],
)
def test_bad_scenarios_fail_before_simulating(overrides, error, match):
    with pytest.raises(error, match=match):
        Scenario.load("default", overrides).build()


def test_unknown_scenario_lists_the_shipped_ones():
    with pytest.raises(UnknownNameError, match="default"):
        Scenario.load("defualt")


@pytest.mark.parametrize("name", ["default", "paper-adaptive-bishop", "panda-linearc-pose"])
def test_recorded_lyapunov_function_equals_its_definition(name):
    """V as recorded (the velocity term from Pinocchio's kinetic energy) against eq. (46) / (54)
    written out with M(q) from the composite rigid-body algorithm (+ |e_o|²/2 for a pose task)."""
    r = run(name, "simulation.duration=2.0")
    robot = Scenario.load(name).build().robot
    a_true = np.array(r.meta.get("a_true", []))
    for i in range(0, len(r["t"]), 37):
        e_q = r["qdot"][i] - r["qdot_ref"][i]
        V = 0.5 * r["e_xi"][i] @ r["e_xi"][i] + 0.5 * e_q @ robot.mass_matrix(r["q"][i]) @ e_q
        if a_true.size:  # Γ = 50 I in these scenarios: ½ ãᵀ Γ⁻¹ ã
            a_err = r["a_hat"][i] - a_true
            V += 0.5 * a_err @ a_err / 50.0
        if "e_o" in r.arrays:
            V += 0.5 * r["e_o"][i] @ r["e_o"][i]
        assert r["V"][i] == pytest.approx(V, rel=1e-12, abs=1e-15)
