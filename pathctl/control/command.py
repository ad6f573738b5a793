"""What a :class:`~pathctl.control.PathFollower` returns at each instant, and the checks of what
it is given (times, joint vectors)."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from pathctl.control.output import KinematicOutput
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray


class Command(NamedTuple):
    """What the follower commands at one instant (SI units).

    ``u`` (nv; N·m or N) for a torque-controlled arm; ``qdot_ref`` (nv; rad/s or m/s) and its exact
    rate ``qddot_ref`` for a velocity-controlled one; ``s`` and ``sdot`` the virtual object's arc
    length (m) and rate (m/s); ``e_xi`` = ξ - ξ_d (m); ``margin`` the distance to the orthogonal
    singularity (1 - δ off-path, |δ| on-path, NaN for the non-orthogonal formulation); ``a_hat``
    and ``a_hat_dot`` the estimates and their rate (adaptive law; empty otherwise); ``guard`` φ in
    [0, 1], the singularity guard's factor on the pace (1: no slowing; the module docstring of
    :mod:`pathctl.control.follower`); ``e_o`` the orientation error (rad, pose tasks; None
    otherwise); ``kinematic`` everything the kinematic level computed (p, ṗ, d, the frame at s,
    μ, λ...); ``scale`` α in [0, 1], the time scale the arm's limits allowed (1: the nominal
    pace; :mod:`pathctl.control.time_scaling`) and ``binding`` the limit that set it ("velocity
    joint2", "effort joint1", "saturated" or ""); ``scale_dot`` α̇ where α is an integrator's
    state (:meth:`PathFollower.rates`). The pace's own clock runs at τ̇ = φ α
    (:attr:`tau_dot`). Built by keyword.
    """

    t: float
    u: FloatArray
    qdot_ref: FloatArray
    qddot_ref: FloatArray
    s: float
    sdot: float
    e_xi: FloatArray
    margin: float
    a_hat: FloatArray
    a_hat_dot: FloatArray
    guard: float
    e_o: FloatArray | None
    kinematic: KinematicOutput
    scale: float = 1.0
    binding: str = ""
    scale_dot: float = 0.0
    #: the cascade's evaluations this command took: 1 when no limit binds, 4 when one does
    #: (the quadratic in α), 7 at most where the redundancy's QP sets α (its LP, and up to three
    #: steps back from its edge), at most :data:`~pathctl.control.time_scaling.MAX_EVALUATIONS`
    #: (16) where the bisection is the last resort; one more for the slope in α when α moved
    evaluations: int = 1

    @property
    def tau_dot(self) -> float:
        """The rate of the pace's own clock (the guard's φ times the limits' α)."""
        return self.guard * self.scale


def smoothstep(x: float) -> float:
    """3x² − 2x³ on [0, 1], clamped outside (the guard's pace factor φ)."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def finite_time(t: Any) -> float:
    """``t`` as a finite time in s, or an error naming it."""
    try:
        value = float(t)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or isinstance(t, (bool, complex)):
        raise InvalidParameterError(f"t must be a finite time (s), got {t!r}")
    return value


def checked_vector(x: ArrayLike, size: int, name: str) -> FloatArray:
    """``x`` as ``size`` finite real numbers, or an error naming ``name``."""
    raw = np.asarray(x)
    if raw.dtype.kind not in "biuf":
        raise InvalidParameterError(
            f"{name} must hold {size} real numbers, got {np.asarray(x).tolist()!r}"
        )
    arr = raw.astype(float, copy=False)
    if arr.shape != (size,):
        raise InvalidParameterError(f"{name} must have shape ({size},), got {arr.shape}")
    if not math.isfinite(sum(arr.tolist())):
        raise InvalidParameterError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def checked_params(a: ArrayLike | None, n: int, name: str) -> FloatArray:
    """``a`` as n finite parameter estimates (zeros when None), or a one-line refusal."""
    if a is None:
        return np.zeros(n)
    arr = np.asarray(a, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise InvalidParameterError(
            f"{name} must hold {n} finite estimates (one per unknown parameter), got"
            f" {np.asarray(a).tolist()}"
        )
    return arr
