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
