"""The pace of the virtual object along the path: s_d(t), ṡ_d(t), s̈_d(t) (m, m/s, m/s²).

A pace is anything that satisfies the :class:`Pace` protocol: called at t (s, counted from the
follower's reset) it returns (s_d, ṡ_d, s̈_d), all three used by the kinematic controller so that
ξ̇_d and ξ̈_d are exact; ``span(duration)`` gives the range of s_d over a run (for the frame's
table); ``starting_at(s0)`` gives the same profile moved along the path so that s_d(0) = s0, which is
how a :class:`~pathctl.control.PathFollower` starts the pace where the virtual object starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable

import numpy as np

from pathctl.config import FINITE, NONNEGATIVE, POSITIVE, REQUIRED, Config, Flag, Number, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import FloatArray

#: The distance (m) of a rest-to-rest pace, from s(0).
LENGTH = setting(
    None,
    unit="m",
    doc="distance travelled from s(0) (default: to an open path's end)",
    check=POSITIVE,
)
#: Laps of a closed path instead of a length.
LAPS = setting(
    None, doc="laps of a closed path, instead of length", check=Number(1, 1e6, integer=True)
)


@dataclass(frozen=True)
class ConstantConfig(Config):
    """s_d = s(0) + ṡ_d t (eq. 58; :class:`ConstantPace`)."""

    what = "a constant pace"
    sdot: float = setting(0.2, unit="m/s", doc="the pace ṡ_d", check=FINITE)


@dataclass(frozen=True)
class TrapezoidConfig(Config):
    """Rest to rest with a trapezoidal speed profile (:class:`TrapezoidPace`), jerk-limited with
    ``jerk`` (:class:`SCurvePace`)."""

    what = "a trapezoid pace"
    length: float | None = LENGTH
    laps: int | None = LAPS
    v_max: float = setting(REQUIRED, unit="m/s", doc="peak speed", check=POSITIVE)
    a_max: float = setting(REQUIRED, unit="m/s²", doc="acceleration", check=POSITIVE)
    dwell: float = setting(
        0.0, unit="s", doc="rest at the far end before coming back (with back)", check=NONNEGATIVE
    )
    back: bool = setting(False, doc="come back to s(0) after the dwell", check=Flag())
    jerk: float | None = setting(
        None, unit="m/s³", doc="limit the jerk: the S-curve of the same trapezoid", check=POSITIVE
    )


@runtime_checkable
class Pace(Protocol):
    """What the kinematic controller needs of a pace (see the module docstring)."""

    def __call__(self, t: float) -> tuple[float, float, float]:
        """(s_d, ṡ_d, s̈_d) in m, m/s, m/s² at t (s) after the start."""
        ...

    def span(self, duration: float) -> tuple[float, float]:
        """The range (m) of s_d over [0, duration] s."""
        ...

    def starting_at(self, s0: float) -> Pace:
        """The same profile moved along the path so that s_d(0) = s0 (m)."""
        ...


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

    def starting_at(self, s0: float) -> ConstantPace:
        return self if s0 == self.s0 else replace(self, s0=float(s0))


@dataclass(frozen=True)
class TrapezoidPace:
    """Rest-to-rest motion from ``s_start`` to ``s_end`` (m) with a trapezoidal speed profile: peak
    speed ``v_max`` (m/s) and acceleration ``a_max`` (m/s²); a triangle when the distance is too
    short to reach v_max. With ``back``, it dwells ``dwell`` s at s_end and returns the same way;
    afterwards it rests."""

    s_start: float
    s_end: float
    v_max: float
    a_max: float
    dwell: float = TrapezoidConfig.dwell
    back: bool = TrapezoidConfig.back

    def __post_init__(self) -> None:
        for name in ("s_start", "s_end", "v_max", "a_max", "dwell"):
            if not math.isfinite(getattr(self, name)):
                raise InvalidParameterError(
                    f"pace {name} must be finite, got {getattr(self, name)}"
                )
        if not (self.v_max > 0 and self.a_max > 0 and self.dwell >= 0):
            raise InvalidParameterError(
                f"a trapezoid needs v_max > 0 m/s, a_max > 0 m/s² and dwell >= 0 s, got"
                f" {self.v_max}, {self.a_max}, {self.dwell}"
            )

    @property
    def _shape(self) -> tuple[float, float, float]:
        """(peak speed reached, acceleration time, cruise time) of one move."""
        dist = abs(self.s_end - self.s_start)
        v = min(self.v_max, math.sqrt(dist * self.a_max))
        t_acc = v / self.a_max
        return v, t_acc, (dist - v * t_acc) / v if v > 0 else 0.0

    @property
    def move_time(self) -> float:
        """Duration of one move (s)."""
        _, t_acc, t_cruise = self._shape
        return 2 * t_acc + t_cruise

    @property
    def duration(self) -> float:
        """Time until the profile is at rest for good (s)."""
        return self.move_time * (2 if self.back else 1) + (self.dwell if self.back else 0.0)

    def _move(self, t: float, a: float, b: float) -> tuple[float, float, float]:
        v, t_acc, t_cruise = self._shape
        sign = 1.0 if b >= a else -1.0
        acc = self.a_max
        if t <= 0:
            return a, 0.0, 0.0
        if t < t_acc:
            return a + sign * 0.5 * acc * t * t, sign * acc * t, sign * acc
        d_acc = 0.5 * acc * t_acc * t_acc
        if t < t_acc + t_cruise:
            return a + sign * (d_acc + v * (t - t_acc)), sign * v, 0.0
        tau = t - t_acc - t_cruise
        if tau < t_acc:
            return (
                a + sign * (d_acc + v * t_cruise + v * tau - 0.5 * acc * tau * tau),
                sign * (v - acc * tau),
                -sign * acc,
            )
        return b, 0.0, 0.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        first = self.move_time
        if not self.back or t <= first + self.dwell:
            return self._move(t, self.s_start, self.s_end)
        return self._move(t - first - self.dwell, self.s_end, self.s_start)

    def span(self, duration: float) -> tuple[float, float]:
        return (min(self.s_start, self.s_end), max(self.s_start, self.s_end))

    def starting_at(self, s0: float) -> TrapezoidPace:
        shift = float(s0) - self.s_start
        return self if shift == 0 else replace(self, s_start=s0, s_end=self.s_end + shift)


@dataclass(frozen=True)
class StopsPace:
    """Rest to rest from stop to stop: one trapezoid (:class:`TrapezoidPace`) per stretch between
    consecutive ``stops`` (m), at rest at each: the exact stop at a path's corners, where no frame
    can turn at speed."""

    moves: tuple[TrapezoidPace, ...]

    @property
    def stops(self) -> tuple[float, ...]:
        """The arc lengths (m) where it comes to rest on its way."""
        return tuple(m.s_end for m in self.moves[:-1])

    def __call__(self, t: float) -> tuple[float, float, float]:
        for move in self.moves:
            if t <= move.move_time:
                return move(t)
            t -= move.move_time
        return self.moves[-1].s_end, 0.0, 0.0

    def span(self, duration: float) -> tuple[float, float]:
        return self.moves[0].s_start, self.moves[-1].s_end

    def starting_at(self, s0: float) -> StopsPace:
        shift = float(s0) - self.moves[0].s_start
        if shift == 0:
            return self
        return StopsPace(
            tuple(replace(m, s_start=m.s_start + shift, s_end=m.s_end + shift) for m in self.moves)
        )


@dataclass(frozen=True)
class TabulatedPace:
    """ṡ_d given on a grid of s (rest to rest if it starts and ends at 0), with constant
    acceleration between grid points — the profile time-optimal parametrization produces."""

    s: tuple[float, ...]
    sdot: tuple[float, ...]
    _t: FloatArray = field(init=False, repr=False, compare=False)
    _acc: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        s, v = np.asarray(self.s, dtype=float), np.asarray(self.sdot, dtype=float)
        if s.ndim != 1 or s.shape != v.shape or len(s) < 2 or np.any(np.diff(s) <= 0):
            raise InvalidParameterError("a tabulated pace needs increasing s and as many ṡ values")
        if np.any(v < 0) or not np.all(np.isfinite(v)):
            raise InvalidParameterError("a tabulated pace needs finite ṡ >= 0")
        if np.any((v[:-1] + v[1:]) <= 0):
            raise InvalidParameterError("ṡ may be zero at single grid points only (it never moves)")
        dt = 2 * np.diff(s) / (v[:-1] + v[1:])
        object.__setattr__(self, "_t", np.concatenate([[0.0], np.cumsum(dt)]))
        object.__setattr__(self, "_acc", (v[1:] ** 2 - v[:-1] ** 2) / (2 * np.diff(s)))

    @property
    def duration(self) -> float:
        return float(self._t[-1])

    def __call__(self, t: float) -> tuple[float, float, float]:
        if t >= self._t[-1]:
            return float(self.s[-1]), float(self.sdot[-1]), 0.0
        i = max(int(np.searchsorted(self._t, t, side="right")) - 1, 0)
        tau = t - self._t[i]
        acc = float(self._acc[i])
        tau = float(tau)
        return (
            self.s[i] + self.sdot[i] * tau + 0.5 * acc * tau * tau,
            self.sdot[i] + acc * tau,
            acc,
        )

    def span(self, duration: float) -> tuple[float, float]:
        return (self.s[0], self.s[-1])

    def starting_at(self, s0: float) -> TabulatedPace:
        shift = float(s0) - self.s[0]
        return self if shift == 0 else TabulatedPace(tuple(x + shift for x in self.s), self.sdot)


@dataclass(frozen=True)
class SCurvePace:
    """A jerk-limited (S-curve) version of ``base``: its position averaged over a sliding window of
    T_j = a_max / jerk seconds, s_S(t) = (1/T_j) ∫_{t-T_j}^{t} s(τ) dτ.

    Averaging keeps the distance, the peak speed and the peak acceleration of a trapezoid (when its
    acceleration phases last at least T_j), turns its acceleration steps into ramps of slope
    ±jerk (m/s³), and lengthens the motion by T_j. ṡ_S and s̈_S are exact differences of the base.
    """

    base: TrapezoidPace
    jerk: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.jerk) and self.jerk > 0):
            raise InvalidParameterError(f"jerk must be > 0 m/s³, got {self.jerk!r}")

    @property
    def window(self) -> float:
        return self.base.a_max / self.jerk

    @property
    def duration(self) -> float:
        return self.base.duration + self.window

    def _switches(self) -> list[float]:
        b = self.base
        _, t_acc, t_cruise = b._shape
        one = [0.0, t_acc, t_acc + t_cruise, 2 * t_acc + t_cruise]
        if not b.back:
            return one
        start = b.move_time + b.dwell
        return one + [start + x for x in one]

    def __call__(self, t: float) -> tuple[float, float, float]:
        T = self.window
        a, b = t - T, t
        cuts = [a] + [x for x in self._switches() if a < x < b] + [b]
        gl_x, gl_w = np.polynomial.legendre.leggauss(3)  # exact: s is quadratic between switches
        total = 0.0
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
            total += half * sum(
                w * self._base_s(mid + half * x) for x, w in zip(gl_x, gl_w, strict=True)
            )
        s_now, v_now, _ = self._base(b)
        s_then, v_then, _ = self._base(a)
        return total / T, (s_now - s_then) / T, (v_now - v_then) / T

    def _base(self, t: float) -> tuple[float, float, float]:
        return self.base(t) if t > 0 else (self.base.s_start, 0.0, 0.0)

    def _base_s(self, t: float) -> float:
        return self._base(t)[0]

    def span(self, duration: float) -> tuple[float, float]:
        return self.base.span(duration)

    def starting_at(self, s0: float) -> SCurvePace:
        base = self.base.starting_at(s0)
        return self if base is self.base else replace(self, base=base)


def time_off_path(pace: Pace, s_min: float, s_max: float, duration: float) -> float | None:
    """The first time (s) in [0, duration] at which s_d leaves the path's domain [s_min, s_max]
    (m), or None if it stays on it. Found on a grid of 2001 instants, then by bisection."""
    lo, hi = pace.span(duration)
    if lo >= s_min and hi <= s_max:
        return None
    grid = np.linspace(0.0, duration, 2001)
    off = [not s_min <= pace(float(t))[0] <= s_max for t in grid]
    k = off.index(True) if True in off else len(grid) - 1
    if k == 0:
        return 0.0
    a, b = float(grid[k - 1]), float(grid[k])
    for _ in range(60):
        m = 0.5 * (a + b)
        if s_min <= pace(m)[0] <= s_max:
            a = m
        else:
            b = m
    return b
