"""Controllers: q̈_ref is the exact time derivative of q̇_ref (eq. 41) along the closed loop; the
dynamic laws (42), (51) give the closed loops (48), (53); gains are checked."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.control import (
    AdaptiveConfig,
    AdaptiveController,
    ComputedTorque,
    ComputedTorqueConfig,
    KinematicConfig,
    KinematicController,
    gain_matrix,
)
from pathctl.control.pace import ConstantPace
from pathctl.exceptions import InvalidParameterError
from pathctl.frames import make_frame
from pathctl.paths import Helix, Shifted
from pathctl.robot import Robot
from pathctl.robot.parameters import UnknownParameters

RNG = np.random.default_rng(5)
RTR_Q0 = np.array([0.0, -0.8, 1.8])
PANDA_Q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="module")
def rtr():
    return Robot.load("rtr")


@pytest.fixture(scope="module")
def panda():
    return Robot.load("panda")


def rtr_controller(rtr, variant="bishop-sf-init", formulation="off-path", **kw):
    helix = Helix(1.0, 0.1)
    s0 = helix.project(rtr.position(RTR_Q0), window=(0.0, 5.0))
    frame = make_frame(variant, helix, s0=s0, span=(s0 - 3, s0 + 10))
    config = KinematicConfig(formulation=formulation, Kk=[0.5, 0.7, 0.9], **kw)
    return KinematicController(rtr, frame, ConstantPace(0.2, s0), config=config), s0


def fd_rate(kin, t, q, qdot, s, h=1e-6):
    """Central difference of q̇_ref along (1, q̇, ṡ)."""
    out = kin(t, q, qdot, s)
    plus = kin(t + h, kin.robot.integrate(q, qdot, h), qdot, s + h * out.sdot).qdot_ref
    minus = kin(t - h, kin.robot.integrate(q, qdot, -h), qdot, s - h * out.sdot).qdot_ref
    return out, (plus - minus) / (2 * h)


@pytest.mark.parametrize("variant", ["serret-frenet", "bishop-sf-init", "bishop-arbitrary"])
@pytest.mark.parametrize("formulation", ["off-path", "on-path"])
def test_qddot_ref_is_the_exact_rate_rtr(rtr, variant, formulation):
    kin, s0 = rtr_controller(rtr, variant, formulation)
    for _ in range(4):
        q = RTR_Q0 + RNG.uniform(-0.1, 0.1, 3)
        qdot = RNG.normal(scale=0.3, size=3)
        out, fd = fd_rate(kin, RNG.uniform(0, 5), q, qdot, s0 + RNG.uniform(0, 0.5))
        np.testing.assert_allclose(out.qddot_ref, fd, atol=1e-6 * (1 + np.abs(fd).max()))


def test_qddot_ref_with_damping_active(rtr):
    """A large μ0 keeps the damped least squares on: λ(q) and its rate enter q̈_ref too."""
    kin, s0 = rtr_controller(rtr, mu0=5.0, lambda_max=0.3)
    out, fd = fd_rate(kin, 1.0, RTR_Q0, np.array([0.2, -0.1, 0.3]), s0)
    assert out.damping > 0.0
    np.testing.assert_allclose(out.qddot_ref, fd, atol=1e-6)


def test_qddot_ref_panda_null_space(panda):
    helix = Shifted(Helix(0.1, 0.02), [0.25, 0.0, 0.45])
    s0 = helix.project(panda.position(PANDA_Q0), window=(0.0, 0.6))
    frame = make_frame("bishop-sf-init", helix, s0=s0, span=(s0 - 1, s0 + 2))
    config = KinematicConfig(q_rest=PANDA_Q0)
    kin = KinematicController(panda, frame, ConstantPace(0.05, s0), config=config)
    q = panda.integrate(PANDA_Q0, RNG.uniform(-0.1, 0.1, 7))
    qdot = RNG.normal(scale=0.2, size=7)
    out, fd = fd_rate(kin, 0.5, q, qdot, s0)
    np.testing.assert_allclose(out.qddot_ref, fd, atol=1e-6 * (1 + np.abs(fd).max()))
    # The task: J q̇_ref = v with ξ̇ = P v + R = ξ̇_d - K e (eq. 43).
    J = panda.jacobian(q)
    st = out.state
    xidot = st.P @ (J @ out.qdot_ref) + st.R
    np.testing.assert_allclose(xidot, np.array([0.05, 0, 0]) - kin.Kk @ out.e_xi, atol=1e-12)


def test_kinematic_level_closes_eq_43(rtr):
    """With q̇ = q̇_ref, ξ̇ = ξ̇_d - K_k e_ξ exactly (eq. 43)."""
    kin, s0 = rtr_controller(rtr)
    out = kin(0.7, RTR_Q0, np.zeros(3), s0)
    sdot, ddot = out.state.rates(rtr.jacobian(RTR_Q0) @ out.qdot_ref)
    np.testing.assert_allclose(
        [sdot, ddot[1], ddot[2]], [0.2, 0, 0] - kin.Kk @ out.e_xi, atol=1e-12
    )


def test_computed_torque_gives_eq_48(rtr):
    """u of eq. (42) in the plant gives M ë_q + C ė_q + K_d ė_q = 0."""
    ctl = ComputedTorque(rtr, ComputedTorqueConfig(Kd=[100.0, 80.0, 60.0]))
    q, qdot = RTR_Q0 + 0.1, RNG.normal(size=3)
    qdot_ref, qddot_ref = RNG.normal(size=3), RNG.normal(size=3)
    u, _ = ctl(q, qdot, qdot_ref, qddot_ref, np.empty(0))
    qddot = rtr.forward_dynamics(q, qdot, u)
    e, e_dot = qdot - qdot_ref, qddot - qddot_ref
    residual = rtr.mass_matrix(q) @ e_dot + rtr.coriolis_matrix(q, qdot) @ e + ctl.Kd @ e
    np.testing.assert_allclose(residual, 0.0, atol=1e-10)


def test_adaptive_law_eqs_51_52(rtr):
    unknown = UnknownParameters.select(rtr, ["q3.mcx"])
    adaptive = AdaptiveController(unknown, AdaptiveConfig(Kd=100.0, Gamma=50.0))
    plain = ComputedTorque(rtr, ComputedTorqueConfig(Kd=100.0))
    q, qdot = RTR_Q0, RNG.normal(size=3)
    qdot_ref, qddot_ref = RNG.normal(size=3), RNG.normal(size=3)
    u_true, a_dot = adaptive(q, qdot, qdot_ref, qddot_ref, unknown.a_true)
    np.testing.assert_allclose(
        u_true, plain(q, qdot, qdot_ref, qddot_ref, np.empty(0))[0], atol=1e-10
    )
    # ȧ = -Γ Y_aᵀ ė_q (eq. 52), Y_a the regressor column: d u / d â.
    u0, _ = adaptive(q, qdot, qdot_ref, qddot_ref, np.zeros(1))
    Ya = u_true - u0
    np.testing.assert_allclose(a_dot, -50.0 * Ya @ (qdot - qdot_ref) / unknown.a_true[0], atol=1e-9)


def test_gains_must_be_positive_definite():
    assert np.allclose(gain_matrix(0.5, 3, "Kk"), 0.5 * np.eye(3))
    assert np.allclose(gain_matrix([1, 2, 3], 3, "Kk"), np.diag([1, 2, 3]))
    with pytest.raises(InvalidParameterError, match="positive definite"):
        gain_matrix(-0.5, 3, "Kk")
    with pytest.raises(InvalidParameterError, match="positive definite"):
        gain_matrix([1.0, 0.0, 2.0], 3, "Kd")
    with pytest.raises(InvalidParameterError, match="3 entries"):
        gain_matrix([1.0, 2.0], 3, "Kk")


def test_inverse3_against_numpy():
    from pathctl.control.linalg import inverse3

    for _ in range(20):
        A = RNG.normal(size=(3, 3))
        det, inv = inverse3(A)
        assert det == pytest.approx(np.linalg.det(A), rel=1e-12)
        np.testing.assert_allclose(inv @ A, np.eye(3), atol=1e-10)
