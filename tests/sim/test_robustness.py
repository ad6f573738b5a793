"""Non-ideal runs: noise, quantisation, delay, saturation, model mismatch, singularity guard."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.sim import NonIdeal, RunConfig, scaled_model, simulate_sampled

SHORT = ["nonideal.enabled=true", "simulation.duration=2.0"]


def run(*overrides: str):
    return Scenario.load("default", [*SHORT, *overrides]).run()


def test_saturation_respects_the_limits_exactly():
    limit = [20.0, 395.0, 60.0]
    r = run(f"nonideal.torque_limit={limit}")
    u = np.abs(r["u"])
    assert np.all(u <= np.array(limit))  # exactly: the applied torque is clipped
    assert np.any(np.isclose(u, np.array(limit), rtol=0, atol=0))  # and the limits were reached


@pytest.mark.slow
def test_the_same_seed_reproduces_the_run_bit_for_bit():
    over = ("nonideal.noise_q=1e-3", "nonideal.noise_v=1e-2", "nonideal.seed=7")
    a, b = run(*over), run(*over)
    for key in ("q", "qdot", "u", "e_xi"):
        assert np.array_equal(a[key], b[key])
    c = run("nonideal.noise_q=1e-3", "nonideal.noise_v=1e-2", "nonideal.seed=8")
    assert not np.array_equal(a["u"], c["u"])


def test_noise_quantisation_and_delay_degrade_gracefully():
    ideal = run()
    noisy = run("nonideal.noise_q=1e-4", "nonideal.encoder=1e-4", "nonideal.delay=2")
    assert noisy.status == "completed"
    gap = np.abs(noisy["e_xi"] - ideal["e_xi"]).max()
    assert 0 < gap < 0.02


@pytest.mark.slow
def test_model_mismatch_and_the_adaptive_scale():
    """The plant 20 % heavier: the computed-torque cascade keeps a large error; the adaptive law
    with the scale of every inertial parameter unknown finds 1.2 and converges."""
    plain = Scenario.load(
        "default", ["nonideal.enabled=true", "nonideal.mass_factor=1.2", "simulation.duration=20.0"]
    ).run()
    adaptive = Scenario.load(
        "default",
        [
            "nonideal.enabled=true",
            "nonideal.mass_factor=1.2",
            "simulation.duration=20.0",
            'control.dynamic="adaptive"',
            'control.unknown="scale"',
            "control.a0=[1.0]",
            "control.Gamma=1e-3",
        ],
    ).run()
    assert np.linalg.norm(plain["e_xi"][-1]) > 0.1
    assert np.linalg.norm(adaptive["e_xi"][-1]) < 1e-3
    assert adaptive["a_hat"][-1, 0] == pytest.approx(1.2, abs=1e-3)


def test_scaled_model():
    robot = Scenario.load("default").make_robot()
    plant = scaled_model(robot.model, 1.5)
    pi = np.concatenate([plant.inertias[i].toDynamicParameters() for i in range(1, plant.njoints)])
    np.testing.assert_allclose(pi, 1.5 * robot.parameters, atol=1e-12)


@pytest.mark.slow
def test_singularity_guard_slows_the_pace():
    """On-path formulation near the path: the guard scales the pace down as |δ| falls."""
    r = Scenario.load(
        "paper-on-sf",
        [
            "nonideal.enabled=true",
            "simulation.duration=6.0",
            "nonideal.guard_margin=0.2",
            "nonideal.guard_stop=0.01",
        ],
    ).run()
    guard = r["guard"]
    assert guard[0] == 1.0 and guard.min() < 0.5  # recorded: when and how much
    assert np.all(np.diff(r["xi_d"][:, 0]) >= -1e-12)  # s_d only slows, never reverses
    plain = Scenario.load("paper-on-sf", ["nonideal.enabled=true", "simulation.duration=6.0"]).run()
    assert r["xi_d"][-1, 0] < plain["xi_d"][-1, 0]
    bad = ["nonideal.enabled=true", "nonideal.guard_margin=0.1", "nonideal.guard_stop=0.2"]
    with pytest.raises(InvalidParameterError, match="guard"):  # the follower's guard is checked
        Scenario.load("paper-on-sf", bad).build()


def test_direct_sampled_call_validates():
    b = Scenario.load("default").build()
    with pytest.raises(InvalidParameterError, match="torque_limit"):
        simulate_sampled(b.follower, NonIdeal(torque_limit=(1.0, 2.0)), run=RunConfig(duration=0.1))
