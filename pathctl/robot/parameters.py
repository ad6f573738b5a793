"""Unknown inertial parameters for the adaptive controller (eq. 11).

The dynamics are linear in the robot's inertial parameters π (:attr:`Robot.parameters`):
M(q) q̈_r + C(q, q̇) q̇_r + D(q) = Y(q̈_r, q̇_r, q̇, q) π. pathctl writes the paper's split of eq. (11) as

    π = π0 + A a,

with a the p unknown constant parameters, π0 the known part and A a (10 n x p) linear map. Then the
known part of the model is M0 q̈_r + C0 q̇_r + D0 = Y π0 and the regressor of the unknowns is Y A.

:meth:`UnknownParameters.select` marks entries of π as unknown by name (``"q3.mcx"``: the first
moment m·c_x of the body moved by joint q3); :meth:`UnknownParameters.linear` takes any A and π0.

The RTR arm: the paper's unknowns a1 = m3 l3 and a2 = m3 l3 l2 are one physical parameter, link 3's
first moment along the arm (``q3.mcx`` = m3 l3), and that moment times the known length l2; they are
not independent. In Pinocchio's regressor the l2 terms and the others share the column of ``q3.mcx``,
so pathctl expresses the RTR case as that single unknown, a = (m3 l3,), with a2 = l2 a1 implied and
m3, m3 l3² known (the terms the paper also treats as known).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pathctl.exceptions import InvalidParameterError, UnknownNameError
from pathctl.robot.robot import FloatArray, Robot


@dataclass(frozen=True)
class UnknownParameters:
    """π = π0 + A a for ``robot``: the known part ``pi_known`` (π0), the map ``A`` (10 n x p), the
    names of the p unknowns, and their true values ``a_true`` (from the robot's model)."""

    robot: Robot
    A: FloatArray
    pi_known: FloatArray
    names: tuple[str, ...]
    a_true: FloatArray

    @classmethod
    def select(cls, robot: Robot, names: Sequence[str]) -> UnknownParameters:
        """Mark entries of π unknown by name, ``<joint>.<entry>`` with entry in m, mcx, mcy, mcz,
        Ixx, Ixy, Iyy, Ixz, Iyz, Izz."""
        valid = robot.parameter_names
        if not names:
            raise InvalidParameterError("select at least one unknown parameter")
        idx = []
        for name in names:
            if name not in valid:
                raise UnknownNameError("inertial parameter", name, valid)
            idx.append(valid.index(name))
        if len(set(idx)) != len(idx):
            raise InvalidParameterError(f"unknown parameters repeat a name: {list(names)}")
        pi = robot.parameters
        A = np.zeros((pi.size, len(idx)))
        A[idx, np.arange(len(idx))] = 1.0
        known = pi.copy()
        known[idx] = 0.0
        return cls(robot, A, known, tuple(names), pi[idx])

    @classmethod
    def linear(
        cls,
        robot: Robot,
        A: ArrayLike,
        pi_known: ArrayLike,
        a_true: ArrayLike,
        names: Sequence[str] | None = None,
    ) -> UnknownParameters:
        """A custom split π = π0 + A a (checked against the robot's π to 1e-9 relative)."""
        pi = robot.parameters
        A = np.atleast_2d(np.asarray(A, dtype=float))
        if A.shape[0] != pi.size:
            raise InvalidParameterError(f"A must have {pi.size} rows (10 per joint), got {A.shape}")
        pi_known = np.asarray(pi_known, dtype=float)
        a_true = np.asarray(a_true, dtype=float).reshape(-1)
        if pi_known.shape != pi.shape or a_true.shape != (A.shape[1],):
            raise InvalidParameterError(
                f"pi_known must have shape {pi.shape} and a_true ({A.shape[1]},)"
            )
        mismatch = np.abs(pi_known + A @ a_true - pi).max()
        if mismatch > 1e-9 * max(1.0, np.abs(pi).max()):
            raise InvalidParameterError(
                f"pi_known + A a_true differs from the robot's parameters by {mismatch:.3g}"
            )
        names = tuple(names) if names is not None else tuple(f"a{i + 1}" for i in range(A.shape[1]))
        return cls(robot, A, pi_known, names, a_true)

    @property
    def size(self) -> int:
        """Number p of unknowns."""
        return self.A.shape[1]

    def split(
        self, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(M0 q̈_r + C0(q, q̇) q̇_r + D0, Y_a) of eq. (11): the known torque and the regressor of a."""
        Y = self.robot.regressor_of(q, v, v_r, a_r)  # the follower checked q and q̇
        return Y @ self.pi_known, Y @ self.A
