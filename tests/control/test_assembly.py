"""A follower assembled from one config (PathFollower.from_config), configs as the only currency,
and the keyword forms of the last release still read with a warning."""

import numpy as np
import pytest

import pathctl
from pathctl import (
    DYNAMICS,
    FRAMES,
    PACES,
    CascadeConfig,
    ComputedTorqueConfig,
    FollowerConfig,
    Helix,
    KinematicConfig,
    PathFollower,
    Robot,
    RunConfig,
    Scenario,
)
from pathctl.control.pace import TrapezoidPace
from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.sim import NonIdeal, simulate, simulate_sampled

Q0 = np.array([0.0, -0.8, 1.8])


@pytest.fixture(scope="module")
def rtr():
    return Robot.load("rtr", "tip")


def paper_config(**changes) -> CascadeConfig:
    """The default scenario's cascade written in Python: what departs from the defaults only."""
    parts = {
        "dynamic": ComputedTorqueConfig(Kd=100.0),
        "follower": FollowerConfig(window=[0.0, 5.0], horizon=RunConfig.duration),
        **changes,
    }
    return CascadeConfig(**parts)


def test_from_config_is_the_scenario_follower_and_run_bit_for_bit(rtr):
    """A Python user who never touches a scenario gets what the default scenario gets."""
    scenario = Scenario.load("default")
    assert scenario.settings.cascade == paper_config()
    mine = PathFollower.from_config(rtr, Helix(), paper_config(), q0=Q0)
    theirs = scenario.follower()
    assert mine.s0 == theirs.s0 and mine.ready and theirs.ready
    run = RunConfig(duration=2.0)
    a, b = simulate(mine, run), simulate(theirs, run)
    for name in ("q", "qdot", "s", "u", "e_xi"):
        np.testing.assert_array_equal(a[name], b[name])


def test_the_scenario_run_resets_its_follower_once(monkeypatch):
    calls = []
    reset = PathFollower.reset

    def counted(self, *args, **kwargs):
        calls.append(args)
        return reset(self, *args, **kwargs)

    monkeypatch.setattr(PathFollower, "reset", counted)
    res = Scenario.load("default", values={"simulation": {"duration": 0.5}}).run()
    assert res.status == "completed" and len(calls) == 1
    calls.clear()
    sampled = Scenario.load(
        "default", ["nonideal.enabled=true"], {"simulation": {"duration": 0.2}}
    ).run()
    assert sampled.status == "completed" and len(calls) == 1


def test_a_second_sampled_run_of_one_follower_starts_where_the_first_did(rtr):
    follower = PathFollower.from_config(rtr, Helix(), paper_config(), q0=Q0)
    run = RunConfig(duration=0.3)
    first = simulate_sampled(follower, NonIdeal(rate=500.0), run=run)
    assert follower.s != follower.s0  # it stepped
    second = simulate_sampled(follower, NonIdeal(rate=500.0), run=run)
    np.testing.assert_array_equal(first["q"], second["q"])
    np.testing.assert_array_equal(first["s"], second["s"])


def test_the_parts_are_chosen_by_name_config_or_choice(rtr):
    config = CascadeConfig(
        frame=FRAMES.choose("bishop-arbitrary", angle=0.3),
        kinematic=KinematicConfig(Kk=1.0),
        dynamic="adaptive",
        pace=PACES.choose("trapezoid", v_max=0.1, a_max=0.2, length=0.5),
        follower=FollowerConfig(window=[0.0, 5.0]),
    )
    assert config.dynamic.kind == "adaptive" and config.frame.config.angle == 0.3
    follower = PathFollower.from_config(rtr, Helix(), config, q0=Q0)
    assert follower.n_params == 1 and isinstance(follower.pace, TrapezoidPace)
    assert follower.kinematic.config.Kk == 1.0
    # a config whose class one kind alone uses names that kind
    assert DYNAMICS.choose(ComputedTorqueConfig(Kd=5.0)).kind == "computed-torque"
    with pytest.raises(InvalidParameterError, match="does not name one frame"):
        FRAMES.choose(pathctl.config.NoSettings())
    with pytest.raises(UnknownNameError, match="'trapez'; valid: constant, trapezoid"):
        CascadeConfig(pace="trapez")
    with pytest.raises(InvalidParameterError, match="kinematic must be a KinematicConfig"):
        CascadeConfig(kinematic={"Kk": 1.0})
    with pytest.raises(InvalidParameterError, match="config must be a CascadeConfig"):
        PathFollower.from_config(rtr, Helix(), {"frame": "serret-frenet"})
    with pytest.raises(InvalidParameterError, match="run must be a RunConfig or None"):
        simulate(PathFollower(rtr, Helix(), q0=Q0), {"duration": 1.0})


def test_the_keyword_forms_of_the_last_release_still_work_with_a_warning(rtr):
    with pytest.warns(DeprecationWarning, match="PathFollower\\(\\*\\*settings\\)"):
        old = PathFollower(rtr, Helix(), q0=Q0, Kk=1.0, window=[0.0, 5.0], Kd=100.0)
    new = PathFollower(
        rtr,
        Helix(),
        q0=Q0,
        config=FollowerConfig(window=[0.0, 5.0]),
        kinematic=KinematicConfig(Kk=1.0),
        dynamic=ComputedTorqueConfig(Kd=100.0),
    )
    assert old.config == new.config and old.kinematic.config == new.kinematic.config
    np.testing.assert_array_equal(old.dynamic.Kd, new.dynamic.Kd)
    with pytest.warns(DeprecationWarning, match="frame_options"):
        PathFollower(rtr, Helix(), "bishop-arbitrary", frame_options={"angle": 0.2}, q0=Q0)
    with pytest.warns(DeprecationWarning, match="simulation's settings by keyword"):
        by_keyword = simulate(old, duration=0.5, rtol=1e-8)
    assert by_keyword.meta["rtol"] == 1e-8 and by_keyword["t"][-1] == 0.5
    with pytest.raises(UnknownNameError, match="durration.*duration"):
        simulate(old, durration=0.5)
    with pytest.warns(DeprecationWarning, match="ComputedTorqueConfig"):
        law = pathctl.ComputedTorque(rtr, Kd=50.0)
    assert law.config == ComputedTorqueConfig(Kd=50.0)


def test_a_tagged_choice_is_checked_once_and_carried_whole(rtr):
    chosen = FRAMES.choose("bishop-arbitrary", angle=0.7)
    with pytest.raises(InvalidParameterError, match="carries its config"):
        FRAMES.build(chosen, Helix(), None, None, angle=1.0)
    with pytest.raises(InvalidParameterError, match="n1_0"):
        FRAMES.choose("bishop-arbitrary", n1_0=[0.0, 1.0])
    follower = PathFollower(rtr, Helix(), chosen, q0=Q0).reset()
    s0 = follower.s0
    by_hand = pathctl.make_frame("bishop-arbitrary", Helix(), s0=s0, span=(s0, s0 + 1.0), angle=0.7)
    np.testing.assert_allclose(follower.frame.at(s0).S, by_hand.at(s0).S, atol=1e-12)


def test_a_reset_fixes_an_immutable_plan_for_the_kinematic_level():
    """The frame, the stops, the rest posture and the held tool rotation are one frozen object,
    replaced whole at each reset (no attribute of the kinematic level is set from outside)."""
    import dataclasses

    follower = Scenario.load("panda-helix-pose").follower()
    plan = follower.kinematic.plan
    q0 = follower.reset_state[0]
    np.testing.assert_array_equal(plan.q_rest, q0)  # a redundant arm keeps its start posture
    assert plan.frame is follower.frame and plan.R_rel is not None
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.q_rest = None
    moved = q0 + 0.01
    follower.reset(moved)
    assert follower.kinematic.plan is not plan
    np.testing.assert_array_equal(plan.q_rest, q0)  # the old plan is untouched
    np.testing.assert_array_equal(follower.kinematic.plan.q_rest, moved)
