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
