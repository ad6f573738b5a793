"""pathctl.control.qp against an independent route: scipy's SLSQP on the same problems."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from pathctl.control.qp import QP, solve_qp


def _slsqp(P, q, A, b, G, h, lo, hi):
    cons = [{"type": "eq", "fun": lambda x: A @ x - b, "jac": lambda x: A}] if len(b) else []
    if G is not None:
        cons.append({"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G})
    x0 = np.clip(np.zeros(q.size), lo, hi)
    res = minimize(
        lambda x: 0.5 * x @ P @ x + q @ x,
        x0,
        jac=lambda x: P @ x + q,
        bounds=list(zip(lo, hi, strict=True)),
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    return res.x if res.success else None


@pytest.mark.parametrize("seed", range(8))
def test_the_qp_is_the_minimiser_scipy_finds(seed):
    rng = np.random.default_rng(seed)
    n, m, k = 7, 3, 2
    L = rng.normal(size=(n, n))
    P = L @ L.T + 0.1 * np.eye(n)
    q = rng.normal(size=n)
    A, G = rng.normal(size=(m, n)), rng.normal(size=(k, n))
    inside = rng.uniform(-0.3, 0.3, n)  # a point that keeps everything: feasible by construction
    b, h = A @ inside, G @ inside + rng.uniform(0.0, 0.2, k)
    lo, hi = np.full(n, -0.5), np.full(n, 0.5)
    x = solve_qp(QP(P, q, (A, b), (G, h), (lo, hi)))
    ref = _slsqp(P, q, A, b, G, h, lo, hi)
    assert x is not None and ref is not None
    np.testing.assert_allclose(x, ref, atol=1e-6)
    assert np.abs(A @ x - b).max() < 1e-9 and np.all(G @ x <= h + 1e-9)
    assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    from pathctl.control.qp import Workspace

    ws = Workspace()
    ws.solve(QP(P, q, (A, b), (G, h), (lo, hi)))
    warm = ws.solve(QP(P, q, (A, b), (G, h), (lo, hi)))  # warm-started from it: the same point
    np.testing.assert_allclose(warm, x, atol=1e-10)
    free = solve_qp(QP(P, q))  # no constraint at all: −P⁻¹ q
    np.testing.assert_allclose(free, -np.linalg.solve(P, q), atol=1e-9)


def test_an_infeasible_qp_is_none_not_a_point():
    n = 4
    A = np.ones((1, n))
    assert (
        solve_qp(QP(np.eye(n), np.zeros(n), (A, np.array([10.0])), None, (-np.ones(n), np.ones(n))))
        is None
    )


@pytest.mark.parametrize("seed", range(6))
def test_two_sided_rows_are_the_stacked_rows_solution(seed):
    """l <= R x <= u as ``ranges`` (one DAQP row each) against the same rows stacked as
    G = [R; −R], h = [u; −l], and against SLSQP: the same minimiser."""
    rng = np.random.default_rng(100 + seed)
    n = 7
    L = rng.normal(size=(n, n))
    P = L @ L.T + 0.1 * np.eye(n)
    q = rng.normal(size=n) * 5.0
    R = rng.normal(size=(n, n))
    inside = rng.uniform(-0.3, 0.3, n)
    l, u = R @ inside - rng.uniform(0.0, 0.3, n), R @ inside + rng.uniform(0.0, 0.3, n)
    lo, hi = np.full(n, -0.5), np.full(n, 0.5)
    ranged = solve_qp(QP(P, q, bounds=(lo, hi), ranges=(R, l, u)))
    stacked = solve_qp(QP(P, q, None, (np.vstack([R, -R]), np.concatenate([u, -l])), (lo, hi)))
    G, h = np.vstack([R, -R]), np.concatenate([u, -l])
    ref = minimize(
        lambda x: 0.5 * x @ P @ x + q @ x,
        inside,  # feasible: SLSQP starts inside the ranges
        jac=lambda x: P @ x + q,
        bounds=list(zip(lo, hi, strict=True)),
        constraints=[{"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert ranged is not None and stacked is not None
    assert np.allclose(ranged, stacked, atol=1e-9)
    assert np.all(R @ ranged <= u + 1e-9) and np.all(R @ ranged >= l - 1e-9)
    assert np.all(ranged <= hi + 1e-9) and np.all(ranged >= lo - 1e-9)
    # no feasible point SLSQP reached is better (its line search may stop short of the optimum)
    assert np.all(G @ ref.x <= h + 1e-7) and np.all(np.abs(ref.x) <= 0.5 + 1e-7)
    objective = lambda x: 0.5 * x @ P @ x + q @ x  # noqa: E731
    assert objective(ranged) <= objective(ref.x) + 1e-9
    assert np.linalg.norm(ranged - ref.x) < 1e-3 or not ref.success


def test_a_warm_started_workspace_gives_the_cold_solvers_answers():
    """A loop's QPs through one :class:`~pathctl.control.qp.Workspace` (a drifting projection,
    an infeasible one among them, a change of shape) against a fresh DAQP solve each: the same
    minimisers, None where the cold solve finds none, fewer iterations than cold solves."""
    import daqp

    from pathctl.control.qp import Workspace

    rng = np.random.default_rng(7)
    n = 7
    J = rng.normal(size=(3, n))
    qd = rng.uniform(-1.1, 1.1, n)
    lo, hi = -np.ones(n), np.ones(n)
    ws, cold_iterations, answered = Workspace(), 0, 0
    for k in range(60):
        scale = 4.0 if k == 20 else 1.0 + 0.002 * k  # one infeasible task at k = 20
        target = scale * qd + 0.02 * np.sin(k) * rng.normal(size=n)
        rows = (rng.normal(size=(2, n)), np.full(2, 3.0)) if k >= 40 else None  # a new shape
        problem = QP(np.eye(n), -target, (J, J @ target), rows, (lo, hi))
        warm, cold = ws.solve(problem), solve_qp(problem)
        _, _, _, info = daqp.solve(*problem.daqp_form())
        cold_iterations += info["iterations"]
        assert (warm is None) == (cold is None), k
        if cold is not None:
            assert np.allclose(warm, cold, atol=1e-10), k
            answered += 1
    assert (
        answered >= 50 and solve_qp(QP(np.eye(n), -4 * qd, (J, 4 * J @ qd), None, (lo, hi))) is None
    )
    assert ws.solves == 60 and ws.iterations < cold_iterations
