"""The limits, each alone: the joint box's bounds (the position damper by hand), its fast check
against its bounds, the rows' bounds and names, and the limiter keeping whatever it is given."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.control.constraints import (
    ROW_TOL,
    AccelerationLimit,
    CollisionDamper,
    EffortLimit,
    Rows,
    VelocityLimit,
)
from pathctl.control.output import KinematicOutput
from pathctl.control.time_scaling import Limiter
from pathctl.robot.limits import JointLimits, LimitsConfig

NAMES = ("j1", "j2")
LIMITS = JointLimits(
    names=NAMES,
    lower=np.array([-1.0, -np.inf]),
    upper=np.array([1.0, np.inf]),
    velocity=np.array([2.0, 3.0]),
    acceleration=np.array([10.0, 20.0]),
    effort=np.array([5.0, 6.0]),
)


def _kin(qd, qdd=(0.0, 0.0)):
    return KinematicOutput(
        qdot_ref=np.array(qd, float), qddot_ref=np.array(qdd, float), p=np.zeros(3),
        pdot=[0.0] * 3, sdot=0.0, manipulability=1.0, damping=0.0, s=0.0, s_d=0.0,
        d=(0.0, 0.0, 0.0), frame=[0.0] * 18, rho=0.0, formulation="off-path",
    )  # fmt: skip


def test_velocity_limit_is_tightened_by_the_position_damper_near_a_limit():
    limit = VelocityLimit(LIMITS, position_gain=4.0)
    x = np.array([0.9, 100.0])  # 0.1 rad below j1's upper limit; j2 unlimited
    lo, hi = limit.bounds(x)
    np.testing.assert_allclose(hi, [4.0 * 0.1, 3.0])  # k (q_hi − x) is the tighter bound
    np.testing.assert_allclose(lo, [-2.0, -3.0])  # −k (x − q_lo) = −7.6: the velocity limit
    assert limit.name(0, lo, hi) == "position j1" and limit.name(1, lo, hi) == "velocity j2"
    np.testing.assert_allclose(limit.bounds(None)[1], [2.0, 3.0])


@pytest.mark.parametrize("seed", range(20))
def test_each_fast_check_agrees_with_its_bounds(seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, 2)
    kin = _kin(rng.uniform(-4, 4, 2), rng.uniform(-25, 25, 2))
    u = rng.uniform(-8, 8, 2)
    for c in (
        VelocityLimit(LIMITS, 3.0),
        AccelerationLimit(LIMITS.acceleration, NAMES),
        EffortLimit(LIMITS.effort, NAMES),
    ):
        lo, hi = c.bounds(x)
        y = c.values(kin, u)
        assert c.within(kin, u, x.tolist()) == bool(np.all((lo <= y) & (y <= hi)))


def test_rows_bound_g_qdot_and_name_their_pair():
    rows = Rows(np.array([[1.0, -1.0]]), np.array([0.5]), ["link - post"], 0.02, np.zeros((1, 2)))
    assert rows.within(_kin([1.0, 0.5]), np.zeros(2), None)
    assert not rows.within(_kin([1.0, 0.0]), np.zeros(2), None)
    lo, hi = rows.bounds(None)
    assert lo[0] == -np.inf and hi[0] == pytest.approx(0.5 + ROW_TOL)
    assert rows.name(0, lo, hi) == "collision link - post"
    assert CollisionDamper(None).rows(np.zeros(2)) is None


def test_the_limiter_keeps_rows_it_is_given_and_names_them():
    """q̇_ref = α (1, 0): the box allows α = 1, a row q̇_1 <= 0.25 allows α = 0.25."""
    limiter = Limiter(LIMITS, LimitsConfig(position_gain=0.0))

    def at(alpha):
        return _kin([alpha, 0.0]), np.zeros(2), np.zeros(0)

    assert limiter.scale(at).alpha == 1.0
    rows = Rows(np.array([[1.0, 0.0]]), np.array([0.25]), ["a - b"], 0.02, np.zeros((1, 2)))
    scaled = limiter.scale(at, rows=rows)
    assert scaled.alpha == pytest.approx(0.25, abs=1e-6)
    assert scaled.binding == "collision a - b"
