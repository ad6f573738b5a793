"""What the kinematic level computed at one instant: :class:`KinematicOutput`."""

from __future__ import annotations

import numpy as np

from pathctl.control.path_state import PathState, singularity_margin
from pathctl.frames import FrameSample
from pathctl.paths import FloatArray


class KinematicOutput:
    """What the kinematic level computed at one instant (SI units).

    ``qdot_ref``, ``qddot_ref`` (nv); ``p``, ``pdot`` the guidance point (m, m/s); ``sdot`` (m/s);
    ``manipulability`` μ and ``damping`` λ; the pose task's ``e_o`` = log(R R_dᵀ) (rad, world
    axes), tool rotation ``R_tool`` and angular velocity ``omega`` (rad/s), None otherwise. The
    path state (:class:`~pathctl.control.PathState`: the frame at s, d, the margin), ξ_d and e_ξ
    are assembled from the numbers the controller computed when first read.
    """

    __slots__ = (
        "qdot_ref",
        "qddot_ref",
        "p",
        "_pdot",
        "sdot",
        "manipulability",
        "damping",
        "e_o",
        "R_tool",
        "omega",
        "_s",
        "_s_d",
        "_d",
        "_frame",
        "_rho",
        "_formulation",
        "_state",
        "shortfall",
    )

    def __init__(
        self,
        *,
        qdot_ref: FloatArray,
        qddot_ref: FloatArray,
        p: FloatArray,
        pdot: FloatArray,
        sdot: float,
        manipulability: float,
        damping: float,
        s: float,
        s_d: float,
        d: tuple[float, float, float],
        frame: list[float],
        rho: float,
        formulation: str,
        e_o: FloatArray | None = None,
        R_tool: FloatArray | None = None,
        omega: FloatArray | None = None,
        shortfall: float = 0.0,
    ) -> None:
        self.qdot_ref, self.qddot_ref, self.p, self._pdot = qdot_ref, qddot_ref, p, pdot
        self.sdot, self.manipulability, self.damping = sdot, manipulability, damping
        self._s, self._s_d, self._d, self._frame = s, s_d, d, frame
        self._rho, self._formulation = rho, formulation
        self.e_o, self.R_tool, self.omega = e_o, R_tool, omega
        self._state: PathState | None = None
        #: the part of J q̇_n, relative, that the joint velocity bounds did not let a redundant
        #: arm deliver (:mod:`pathctl.control.redundancy`; 0: the task is met)
        self.shortfall = shortfall

    @property
    def pdot(self) -> FloatArray:
        """The guidance point's velocity J q̇ (m/s)."""
        return np.array(self._pdot)

    @property
    def state(self) -> PathState:
        """The guidance point relative to the path (eq. 14) at the virtual object's s."""
        if self._state is None:
            frame = FrameSample.from_values(self._s, self._frame)
            self._state = PathState(self._formulation, frame, np.array(self._d), self._rho)
        return self._state

    @property
    def xi_d(self) -> FloatArray:
        """ξ_d = (s_d, 0, 0) (m)."""
        return np.array([self._s_d, 0.0, 0.0])

    @property
    def e_xi(self) -> FloatArray:
        """e_ξ = ξ - ξ_d = (s - s_d, d2, d3) (m)."""
        return np.array([self._s - self._s_d, self._d[1], self._d[2]])

    @property
    def xi(self) -> FloatArray:
        """ξ = (s, d2, d3) (m, eq. 22)."""
        return np.array([self._s, self._d[1], self._d[2]])

    @property
    def d(self) -> FloatArray:
        """d = Sᵀ (p - r) (m, eq. 14)."""
        return np.array(self._d)

    @property
    def delta(self) -> float:
        """<dT/ds, p - r> = c1 d2 + c2 d3 (:attr:`PathState.delta`)."""
        return self._frame[12] * self._d[1] + self._frame[13] * self._d[2]

    @property
    def r(self) -> FloatArray:
        """The path point at the virtual object's s (m)."""
        return np.array(self._frame[:3])

    @property
    def S(self) -> FloatArray:
        """The frame [T M1 M2] at the virtual object's s."""
        return np.array(self._frame[3:12]).reshape(3, 3)

    @property
    def margin(self) -> float:
        """The distance to the orthogonal singularity (:attr:`PathState.margin`), from floats."""
        return singularity_margin(self._formulation, self.delta)
