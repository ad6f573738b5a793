"""Gains as positive-definite matrices, from what a user writes: a scalar, a diagonal or a matrix."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray


def gain_matrix(value: ArrayLike, size: int, name: str) -> FloatArray:
    """A gain as a (size x size) positive-definite matrix from a scalar, a diagonal or a matrix."""
    K = np.asarray(value, dtype=float)
    if K.ndim == 0:
        K = K * np.eye(size)
    elif K.ndim == 1:
        if K.shape != (size,):
            raise InvalidParameterError(f"{name} diagonal must have {size} entries, got {K.shape}")
        K = np.diag(K)
    if K.shape != (size, size) or not np.all(np.isfinite(K)):
        raise InvalidParameterError(
            f"{name} must be a finite scalar, {size} diagonal entries or a"
            f" {size}x{size} matrix, got shape {K.shape}"
        )
    eig = np.linalg.eigvalsh(0.5 * (K + K.T))
    if eig.min() <= 0.0:
        raise InvalidParameterError(
            f"{name} must be positive definite; the smallest eigenvalue of its symmetric part is"
            f" {eig.min():.3g}"
        )
    return K


def auto_damping(robot, q0: ArrayLike, bandwidth: float) -> FloatArray:
    """The damping K_d = ω_d M(q0) (nv x nv; N·m·s/rad or N·s/m) for the bandwidth ω_d (1/s).

    The velocity error of eq. (42)'s closed loop obeys M ė = -(C + K_d) e. With K_d = ω_d M(q0)
    every mode of M⁻¹ K_d has the rate ω_d at q0 (M⁻¹ K_d = ω_d I there). A scalar K_d gives the
    light distal joints rates K_d / M_ii orders of magnitude faster than the rest (a stiff
    system), and even a diagonal ω_d diag(M) does on an arm whose joints are coupled: at xarm7's
    middle configuration the largest rate of M⁻¹ ω_d diag(M) is about 100 ω_d, which a 1-kHz
    controller cannot follow (λ T >= 2, :func:`velocity_loop_rate`).
    """
    M = robot.mass_matrix(q0)
    return float(bandwidth) * 0.5 * (M + M.T)


def velocity_loop_rate(robot, q0: ArrayLike, Kd: FloatArray) -> float:
    """The fastest rate (1/s) of the velocity loop M ė = -K_d e at q0: the largest eigenvalue of
    M⁻¹ K_d (generalised eigenproblem K_d x = λ M x). What stiffens an explicit integrator, and what
    times the control period decides whether the digital controller is stable (λ T < 2)."""
    M = robot.mass_matrix(q0)
    K = 0.5 * (Kd + Kd.T)
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        light = [robot.joint_names[i] for i in np.flatnonzero(np.diag(M) <= 1e-12)]
        raise InvalidParameterError(
            f"{robot.name}'s mass matrix at q0 is singular: the joints"
            f" {', '.join(light) or '(coupled)'} move no mass or inertia; give their links an"
            " <inertial> in the URDF, or lock them (the robot's lock setting)"
        ) from None
    Li = np.linalg.inv(L)
    return float(np.linalg.eigvalsh(Li @ K @ Li.T).max())
