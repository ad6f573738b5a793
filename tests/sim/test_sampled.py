"""The sampled (digital, zero-order hold) controller against the continuous one."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import InvalidParameterError
from pathctl.sim import IntegratorConfig, RunConfig
from pathctl.sim.continuous import simulate
from pathctl.sim.sampled import NonIdeal, simulate_sampled


@pytest.fixture(scope="module")
def built():
    return Scenario.load("default", ["simulation.duration=5.0"]).build()


@pytest.mark.slow
def test_high_rate_sampling_matches_the_continuous_loop(built):
    cont = simulate(
        built.follower, RunConfig(duration=5.0), IntegratorConfig(rtol=1e-10, atol=1e-12)
    )
    errors = {}
    for rate in (200.0, 1000.0):
        samp = simulate_sampled(built.follower, NonIdeal(rate=rate), run=RunConfig(duration=5.0))
        assert samp.status == "completed"
        np.testing.assert_allclose(samp["t"], cont["t"], atol=1e-12)
        errors[rate] = np.abs(samp["e_xi"] - cont["e_xi"]).max()
    # the command evaluated half a period ahead (pathctl.control.hold): the hold's error is
    # second order in the period, 5x the rate about 25x smaller
    assert errors[1000.0] < 1e-6
    assert 15.0 < errors[200.0] / errors[1000.0] < 40.0


def test_sampled_arguments_are_checked(built):
    with pytest.raises(InvalidParameterError, match="rate"):
        NonIdeal(rate=0.0)
    with pytest.raises(InvalidParameterError, match="delay"):
        NonIdeal(delay=-1)


def test_the_record_holds_the_references_the_step_sent():
    """A stepped run under binding velocity limits records q̇_ref and q̈_ref as the step sent
    them: a user's own loop (the same plant, the same follower stepped by hand) gets the same
    commands at the recorded samples, to rounding, and every recorded q̇_ref is within the
    limits the limiter keeps (the true state's re-evaluation, recorded before, was not the
    command)."""
    from pathctl.sim.plant import PinocchioPlant

    built = Scenario.load(
        "default", ["simulation.duration=0.5", "limits.velocity=[0.1, 0.1, 0.1]"]
    ).build()
    follower, robot = built.follower, built.robot
    run = RunConfig(duration=0.5, output_rate=100.0)
    res = simulate_sampled(follower, NonIdeal(rate=500.0), PinocchioPlant(robot), run)
    assert res.status == "completed"
    follower.reset()
    plant = PinocchioPlant(robot)
    plant.reset(*follower.reset_state)
    sent = {}
    for k in range(251):
        _, q, v = plant.state()
        cmd = follower.step(k / 500.0, q, v)
        if k % 5 == 0:
            sent[k // 5] = (cmd.qdot_ref, cmd.qddot_ref)
        plant.apply(cmd.u)
        plant.advance(1 / 500.0)
    for i, (qd, qdd) in sent.items():
        np.testing.assert_allclose(res["qdot_ref"][i], qd, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(res["qddot_ref"][i], qdd, rtol=1e-9, atol=1e-9)
    assert np.all(np.abs(res["qdot_ref"]) <= 0.98 * 0.1 * (1 + 1e-9))
    assert np.any(res["scale"] < 1.0)  # the limits bound


def test_a_continuous_run_after_a_stepped_one_starts_at_the_reset():
    """One follower, a stepped run, then the idealized continuous run: the second starts where
    the reset put the arm and the virtual object (it read the stepped run's last s, 6 m along,
    and recorded e_ξ(0) = 6 m), and is the run a fresh follower gives."""
    built = Scenario.load("default", ["simulation.duration=1.0"]).build()
    run = RunConfig(duration=1.0)
    simulate_sampled(built.follower, NonIdeal(rate=1000.0), run=run)
    after = simulate(built.follower, run)
    fresh = simulate(Scenario.load("default", ["simulation.duration=1.0"]).build().follower, run)
    assert after["s"][0] == pytest.approx(fresh["s"][0], abs=1e-12)
    np.testing.assert_allclose(after["e_xi"], fresh["e_xi"], atol=1e-12)
