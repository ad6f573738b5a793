"""Small dense linear algebra the kinematic level needs: a 3 x 3 inverse on Python floats (by
cofactors) and a rotation from what a user writes (a rotation vector or a matrix)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray


def rotation_of(value: ArrayLike) -> FloatArray:
    """A rotation matrix from a rotation vector (3,) in rad or a 3 x 3 rotation matrix."""
    R = np.asarray(value, dtype=float)
    if R.shape == (3,):
        return np.array(pin.exp3(R))
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise InvalidParameterError(
            f"tool_rotation must be a rotation vector (3,) or a 3x3 matrix, got shape {R.shape}"
        )
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise InvalidParameterError("tool_rotation is not a rotation matrix (RᵀR = I, det R = 1)")
    return R


def inverse3(A: FloatArray) -> tuple[float, list[list[float]]]:
    """(det A, A⁻¹ as nested lists) of a 3 x 3 matrix by cofactors (zeros if det = 0: check it)."""
    (a, b, c), (d, e, f), (g, h, i) = A.tolist()
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b * co1 + c * co2
    r = 1.0 / det if det != 0.0 else 0.0
    inv = [
        [co0 * r, (c * h - b * i) * r, (b * f - c * e) * r],
        [co1 * r, (a * i - c * g) * r, (c * d - a * f) * r],
        [co2 * r, (b * g - a * h) * r, (a * e - b * d) * r],
    ]
    return det, inv
