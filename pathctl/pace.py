"""The pace of the virtual object along the path: s_d(t), ṡ_d(t), s̈_d(t) (m, m/s, m/s²)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pathctl.errors import InvalidParameterError


@dataclass(frozen=True)
class ConstantPace:
    """s_d(t) = s0 + ṡ_d t: the paper's constant pace (eq. 58: ṡ_d = 1/5 m/s)."""

    sdot: float
    s0: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sdot) and math.isfinite(self.s0)):
            raise InvalidParameterError(
                f"pace needs finite sdot and s0, got {self.sdot}, {self.s0}"
            )

    def __call__(self, t: float) -> tuple[float, float, float]:
        """(s_d, ṡ_d, s̈_d) at time t (s)."""
        return self.s0 + self.sdot * t, self.sdot, 0.0

    def span(self, duration: float) -> tuple[float, float]:
        """The range of s_d over [0, duration]."""
        a, b = self.s0, self.s0 + self.sdot * duration
        return (min(a, b), max(a, b))
