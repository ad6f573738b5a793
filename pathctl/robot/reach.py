"""Can the guidance point reach these points within the joint limits? The true gap, not a guess.

For each target point x the gap is min ‖k(q) - x‖ (m) over the configurations q inside the URDF's
position limits (eq. 8's k). It is found by a bounded least-squares solve (scipy's trust-region
reflective method on the residual k(q) - x with the Jacobian of eq. 9), first seeded from the
previous point's solution — the branch the arm is on while it follows the path — and, where that
leaves a gap, from random configurations drawn uniformly inside the limits. The smallest residual
found is the reported gap. A point is reachable when its gap is under a tolerance.

Configurations are parametrised by the tangent vector x with q = neutral ⊕ x: every joint pathctl
accepts has one degree of freedom (revolute, prismatic, continuous), whose group is ℝ or SO(2),
so d q / d x is the identity and the bounds on x are the joint limits (none for continuous joints).

:func:`reach_clear` continues the branch the arm is on (no random restarts: the arm does not jump
to another branch) and, at a point where a pair of bodies comes closer than its security distance
d_s, moves the configuration in the task's null space until every pair keeps d_s, as the
collision damper does while the arm runs. With the task residual e, its Jacobian J (N = I − J⁺J)
and the rows A = ∂d/∂q of the pairs under d_s at their distances d, each iteration takes

    Δx = −J⁺ e + N (A N)⁺ (d_s − d + A J⁺ e)

(the least-squares step that keeps the task to first order and opens the pairs by their
shortfall), at most :data:`CLEAR_STEP` rad, inside the joint limits. An arm with no spare joint
(N = 0), or a pair the null space cannot move, keeps its overlap: the result reports it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from pathctl.exceptions import InvalidParameterError
from pathctl.robot.robot import FloatArray, Robot, Snapshot

if TYPE_CHECKING:
    from pathctl.robot.collision import Collisions


class ReachWarning(UserWarning):
    """A path whose points the guidance point reaches, but not with the tool at its held
    rotation everywhere: the run keeps the path, and the rotation yields."""


@dataclass(frozen=True)
class Reach:
    """The result of :func:`reach`: per target point the gap (m) and the best configuration."""

    points: FloatArray  # (m, 3) targets, m
    gaps: FloatArray  # (m,) smallest distance found within the limits, m
    q: FloatArray  # (m, nq) the configurations that achieve those gaps

    @property
    def worst(self) -> int:
        """Index of the point with the largest gap."""
        return int(np.argmax(self.gaps))


@dataclass(frozen=True)
class Clearance:
    """The result of :func:`reach_clear`: per target point on the branch, the configuration found
    and its closest pair (m; negative: an overlap of that depth)."""

    points: FloatArray  # (m, 3) targets, m
    gaps: FloatArray  # (m,) distance from the target (and held rotation) left, m
    q: FloatArray  # (m, nq) the configurations found
    distance: FloatArray  # (m,) the closest pair's signed distance there, m
    pair: tuple[str, ...]  # (m,) that pair's name
    index: npt.NDArray[np.int_]  # (m,) each one's index among the points given

    @property
    def deepest(self) -> int:
        """Index of the point whose closest pair is nearest (the deepest overlap)."""
        return int(np.argmin(self.distance))


#: The largest joint step (rad, or m for a prismatic joint) of one null-space clearing iteration.
CLEAR_STEP = 0.1

#: Null-space clearing iterations per point at most.
CLEAR_ITERATIONS = 60

#: Metres per radian of orientation error in a pose task's reach gap (a 0.1-m tool: 1 rad
#: counts as 10 cm of position).
ORIENTATION_ARM = 0.1


class _Solver:
    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.neutral = robot.neutral()
        self.lo, self.hi = robot.position_bounds()
        span = np.where(np.isfinite(self.hi - self.lo), self.hi - self.lo, 2 * math.pi)
        self.inset = np.minimum(1e-9 * np.maximum(span, 1.0), span / 4)

    def q_of(self, x: FloatArray) -> FloatArray:
        return np.array(pin.integrate(self.robot.model, self.neutral, x))

    def x_of(self, q: FloatArray) -> FloatArray:
        return np.array(pin.difference(self.robot.model, self.neutral, q))

    def feasible(self, x: FloatArray) -> FloatArray:
        """x moved strictly inside the bounds (the trust-region reflective method needs it)."""
        return np.clip(x, self.lo + self.inset, self.hi - self.inset)

    def task(
        self, target: FloatArray, rotation: FloatArray | None, arm: float = ORIENTATION_ARM
    ) -> tuple[Callable[[FloatArray], FloatArray], Callable[[FloatArray], FloatArray]]:
        """(residual, Jacobian) of the task at x: k(q) − target, and with ``rotation`` the
        orientation error log(R_dᵀ R) in rad times ``arm`` m."""
        robot = self.robot
        last: dict[bytes, Snapshot] = {}

        def at(x: FloatArray) -> Snapshot:
            key = x.tobytes()
            if key not in last:  # one kinematics pass serves the residual and the Jacobian
                last.clear()
                last[key] = robot.snapshot(self.q_of(x))
            return last[key]

        def residual(x: FloatArray) -> FloatArray:
            snap = at(x)
            if rotation is None:
                return snap.p - target
            turn = pin.log3(rotation.T @ snap.R)
            return np.concatenate([snap.p - target, arm * turn])

        def jacobian(x: FloatArray) -> FloatArray:
            snap = at(x)
            if rotation is None:
                return snap.J[:3]
            E = rotation.T @ snap.R  # d log(E)/dt = Jlog3(E) Rᵀ ω, ω = J_angular q̇
            return np.vstack([snap.J[:3], arm * pin.Jlog3(E) @ snap.R.T @ snap.J[3:]])

        return residual, jacobian

    def solve(
        self,
        target: FloatArray,
        x0: FloatArray,
        tol: float,
        rotation: FloatArray | None = None,
        arm: float = ORIENTATION_ARM,
    ) -> tuple[FloatArray, float]:
        """(x, gap) nearest to ``target`` (and to ``rotation`` when given: the orientation error
        log(R_dᵀ R) in rad times ``arm`` m joins the residual) within the bounds."""
        residual, jacobian = self.task(target, rotation, arm)
        x = self.feasible(x0)
        for _ in range(12):  # Gauss-Newton from the seed: enough where the seed is close
            err = residual(x)
            if np.linalg.norm(err) < tol:
                return x, float(np.linalg.norm(err))
            J = jacobian(x)
            x = x - J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(len(err)), err)
            if np.any(x < self.lo) or np.any(x > self.hi) or not np.all(np.isfinite(x)):
                break
        sol = least_squares(
            residual,
            self.feasible(x0),
            jac=jacobian,
            bounds=(self.lo, self.hi),
            method="trf",
            xtol=1e-12,
            ftol=1e-14,
            gtol=1e-12,
            max_nfev=200,
        )
        return sol.x, float(np.linalg.norm(sol.fun))

    def clear(
        self,
        collisions: Collisions,
        target: FloatArray,
        x: FloatArray,
        tol: float,
        rotation: FloatArray | None = None,
    ) -> tuple[FloatArray, float]:
        """x moved in the task's null space until every pair keeps its security distance (see
        the module's docstring), and the task's residual there; x itself when no pair is under
        its distance or no step opens them."""
        residual, jacobian = self.task(target, rotation)
        margins = collisions.margins
        reach = float(np.max(margins)) if len(margins) else 0.0
        err = residual(x)
        best, worst = (x, float(np.linalg.norm(err))), math.inf
        stalled = 0
        for _ in range(CLEAR_ITERATIONS):
            which, d, grad = collisions.nearby(self.q_of(x), reach)
            need = margins[which] - d
            short = need > 0.0
            gap = float(np.linalg.norm(err))
            if gap < tol:  # on the task: the best so far when it opens the pairs further
                shortfall = float(need[short].max()) if short.any() else 0.0
                if shortfall < worst - 1e-7:
                    best, worst, stalled = (x, gap), shortfall, 0
                else:
                    stalled += 1
                if shortfall == 0.0 or stalled >= 5:
                    break
            J = jacobian(x)
            J_pinv = np.linalg.pinv(J)
            step = -J_pinv @ err
            if short.any():
                A = grad[short]
                N = np.eye(len(x)) - J_pinv @ J
                step = step + N @ np.linalg.lstsq(A @ N, need[short] - A @ step, rcond=1e-6)[0]
            size = float(np.max(np.abs(step)))
            if size > CLEAR_STEP:
                step *= CLEAR_STEP / size
            x = np.clip(x + step, self.lo, self.hi)
            err = residual(x)
        return best

    def random(self, rng: np.random.Generator) -> FloatArray:
        lo = np.where(np.isfinite(self.lo), self.lo, -math.pi)
        hi = np.where(np.isfinite(self.hi), self.hi, math.pi)
        return rng.uniform(lo, hi)


def reach(
    robot: Robot,
    points: ArrayLike,
    q_seed: ArrayLike,
    *,
    rotations: ArrayLike | None = None,
    restarts: int = 16,
    tol: float = 1e-6,
    seed: int = 0,
    first_gap: bool = False,
) -> Reach:
    """The gap (m) between each of ``points`` (m, 3) and the guidance point's reach within the
    joint limits, by bounded least squares continued along the points from ``q_seed`` (nq), plus
    up to ``restarts`` random starts inside the limits wherever the gap stays over ``tol`` (m).
    With ``first_gap`` the search ends at the first point left with a gap (the arrays stop
    there), which is all a yes/no check needs. With ``rotations`` (m, 3, 3), a pose task: each
    point must be reached with the guidance frame at that rotation too, and the gap adds the
    orientation error in rad times :data:`ORIENTATION_ARM` m."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise InvalidParameterError(f"points must be a finite (m, 3) array, got shape {pts.shape}")
    if restarts < 0:
        raise InvalidParameterError(f"restarts must be >= 0, got {restarts}")
    rots = None if rotations is None else np.asarray(rotations, dtype=float)
    if rots is not None and rots.shape != (len(pts), 3, 3):
        raise InvalidParameterError(f"rotations must be ({len(pts)}, 3, 3), got {rots.shape}")
    solver = _Solver(robot)
    rng = np.random.default_rng(seed)
    x = solver.x_of(robot.normalize(q_seed))
    gaps, qs = np.empty(len(pts)), np.empty((len(pts), robot.nq))
    for i, target in enumerate(pts):
        rot = None if rots is None else rots[i]
        best_x, best = solver.solve(target, x, tol, rot)
        for _ in range(restarts):
            if best < tol:
                break
            xr, gap = solver.solve(target, solver.random(rng), tol, rot)
            if gap < best:
                best_x, best = xr, gap
        x = best_x
        gaps[i], qs[i] = best, solver.q_of(best_x)
        if first_gap and best >= tol:
            return Reach(pts[: i + 1], gaps[: i + 1], qs[: i + 1])
    return Reach(pts, gaps, qs)


def reach_clear(
    robot: Robot,
    points: ArrayLike,
    q_seed: ArrayLike,
    collisions: Collisions,
    *,
    rotations: ArrayLike | None = None,
    tol: float = 1e-6,
) -> Clearance:
    """The configurations that reach ``points`` (m, 3) along the branch continued from
    ``q_seed`` (nq), each moved in the task's null space until every pair of ``collisions``
    keeps its security distance where that is possible (see the module's docstring), with the
    closest pair at each. Points the branch does not reach within ``tol`` (m) are left out (the
    arrays hold the reached ones); ``rotations`` (m, 3, 3): a pose task, as for :func:`reach`."""
    pts = np.asarray(points, dtype=float)
    rots = None if rotations is None else np.asarray(rotations, dtype=float)
    solver = _Solver(robot)
    x = solver.x_of(robot.normalize(q_seed))
    kept: list[tuple[FloatArray, float, FloatArray, float, str, int]] = []
    for i, target in enumerate(pts):
        rot = None if rots is None else rots[i]
        x, gap = solver.solve(target, x, tol, rot)
        if gap >= tol:
            continue
        q = solver.q_of(x)
        hit = collisions.closest(q)
        if hit is not None and np.any(collisions.distances(q) < collisions.margins):
            x, gap = solver.clear(collisions, target, x, tol, rot)
            q = solver.q_of(x)
            hit = collisions.closest(q)
        d, name = (math.inf, "") if hit is None else (hit.distance, hit.pair)
        kept.append((target, gap, q, d, name, i))
    return Clearance(
        np.array([k[0] for k in kept]).reshape(-1, 3),
        np.array([k[1] for k in kept], dtype=float),
        np.array([k[2] for k in kept]).reshape(-1, robot.nq),
        np.array([k[3] for k in kept], dtype=float),
        tuple(k[4] for k in kept),
        np.array([k[5] for k in kept], dtype=int),
    )


def rotation_gap(
    robot: Robot, points: ArrayLike, q_seed: ArrayLike, rotations: ArrayLike
) -> tuple[float, int]:
    """The largest angle (rad) by which the nearest pose found along the branch continued from
    ``q_seed`` (:func:`reach` with ``rotations``, no random restarts: the arm stays on its
    branch) misses the held rotation along ``points``, and the point's index: what a pose task
    whose positions are all reachable cannot hold."""
    rots = np.asarray(rotations, dtype=float)
    found = reach(robot, points, q_seed, rotations=rots, restarts=0)
    angles = [
        float(np.linalg.norm(pin.log3(R.T @ robot.snapshot(q).R)))
        for R, q in zip(rots, found.q, strict=True)
    ]
    i = int(np.argmax(angles))
    return angles[i], i
