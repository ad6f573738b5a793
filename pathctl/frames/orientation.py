"""Orientation of a frame along s as unit quaternions (Section 5.4, Figs. 19-20).

Quaternions are stored scalar first, q = (w, x, y, z). Along a path the sign is chosen so that
consecutive quaternions have a non-negative dot product (q and -q are the same rotation), which makes
the trajectory continuous. Its length in R^4 measures how much the frame rotates: a frame turning at
angular rate |ω| (rad/m) traces the unit sphere S^3 at speed |ω|/2.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray


def rotation_to_quaternion(R: ArrayLike) -> FloatArray:
    """Unit quaternion(s) (w, x, y, z) of rotation matrices R, shape (..., 3, 3) -> (..., 4).

    Shepperd's method: the largest of the four candidate pivots is used, so it is accurate for any
    rotation. The sign is chosen with w >= 0 where w is the pivot.
    """
    R = np.asarray(R, dtype=float)
    if R.shape[-2:] != (3, 3):
        raise InvalidParameterError(f"rotation matrices must have shape (..., 3, 3), got {R.shape}")
    m = R.reshape(-1, 3, 3)
    tr = np.trace(m, axis1=1, axis2=2)
    diag = np.diagonal(m, axis1=1, axis2=2)
    pivots = np.column_stack([tr, diag])  # 4w²-1 ~ tr, 4x²-1 ~ 2R00 - tr, ...
    which = np.argmax(
        np.column_stack([tr, 2 * diag[:, 0] - tr, 2 * diag[:, 1] - tr, 2 * diag[:, 2] - tr]), axis=1
    )
    del pivots
    q = np.empty((len(m), 4))
    r = m
    for k in range(4):
        sel = which == k
        if not np.any(sel):
            continue
        a = r[sel]
        if k == 0:
            w = 0.5 * np.sqrt(1.0 + np.trace(a, axis1=1, axis2=2))
            q[sel] = np.column_stack(
                [
                    w,
                    (a[:, 2, 1] - a[:, 1, 2]) / (4 * w),
                    (a[:, 0, 2] - a[:, 2, 0]) / (4 * w),
                    (a[:, 1, 0] - a[:, 0, 1]) / (4 * w),
                ]
            )
        else:
            i = k - 1
            j, l = (i + 1) % 3, (i + 2) % 3
            v = 0.5 * np.sqrt(1.0 + a[:, i, i] - a[:, j, j] - a[:, l, l])
            out = np.empty((len(a), 4))
            out[:, 0] = (a[:, l, j] - a[:, j, l]) / (4 * v)
            out[:, 1 + i] = v
            out[:, 1 + j] = (a[:, j, i] + a[:, i, j]) / (4 * v)
            out[:, 1 + l] = (a[:, l, i] + a[:, i, l]) / (4 * v)
            q[sel] = out
    return q.reshape((*R.shape[:-2], 4))


def quaternion_to_rotation(q: ArrayLike) -> FloatArray:
    """Rotation matrices of unit quaternions (w, x, y, z), shape (..., 4) -> (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def make_continuous(q: ArrayLike) -> FloatArray:
    """Flip signs along the first axis so that consecutive quaternions have q_k · q_(k+1) >= 0."""
    q = np.array(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InvalidParameterError(f"a quaternion trajectory has shape (m, 4), got {q.shape}")
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0.0, -1.0, 1.0))])
    return q * flips[:, None]


def trajectory_length(points: ArrayLike) -> float:
    """Length of a polyline (m, d): the sum of the Euclidean norms of consecutive differences."""
    p = np.asarray(points, dtype=float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def frame_quaternions(frame, s: ArrayLike) -> FloatArray:
    """Sign-continuous quaternions of the frame's S(s) along an increasing or decreasing array s."""
    return make_continuous(rotation_to_quaternion(frame.rotation(np.asarray(s, dtype=float))))
