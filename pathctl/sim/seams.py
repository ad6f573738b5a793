"""Integrator steps that meet a path's breakpoints (:class:`Seams`), for the continuous-time run
(:func:`pathctl.sim.continuous.simulate`): where the right-hand side jumps or loses smoothness, a
step ends on the join instead of straddling it."""

from __future__ import annotations

import math

import numpy as np

from pathctl.paths import FloatArray


class Seams:
    """Steps that meet the path's breakpoints (a line-arc path's joins, a spline's knots) instead of
    straddling them.

    At a breakpoint the right-hand side jumps (line-arc: the curvature) or loses smoothness (a cubic
    spline's torsion), and an explicit method that steps across has its steps rejected and shrunk
    until straddling costs less than its tolerance: on a line-arc run that was a fifth of all
    right-hand sides. Instead, before each step, the instant s reaches the next breakpoint ahead is
    predicted from ṡ and s̈ (s̈ from the last two steps), and a step that would pass it is clipped
    (the solver's ``t_bound``) to end a little short of it (``short`` of the distance, so that no
    stage crosses); once s is within ``reach`` (m, the integrator's ``atol``) of it, s is set on its
    far side (a change under the tolerance) and the integrator starts afresh there, its first
    derivative taken beyond the jump.

    A ``smooth`` join (a quintic spline's knot under Bishop: the right-hand side C1, its second
    derivative jumping) needs no restart, and a short step straddles it at little cost: the local
    error of a step across it grows like h³ times that jump, against h⁹ within a piece. A step as
    long as half the knot interval it enters would be rejected and shrunk instead, so such a step is
    clipped to end just past the knot (``past`` of the distance beyond it, so that a short
    prediction does not leave a sliver before it), unless the knot lies within ``near`` of the step
    from its start, and the method goes on without a restart.
    """

    def __init__(
        self,
        breakpoints: FloatArray,
        index: int,
        reach: float,
        short: float = 1e-3,
        smooth: FloatArray | None = None,
        past: float = 1e-2,
        near: float = 0.1,
    ) -> None:
        rough = np.asarray(breakpoints, dtype=float)
        gentle = np.empty(0) if smooth is None else np.asarray(smooth, dtype=float)
        joins = np.concatenate([rough, gentle])
        order = np.argsort(joins, kind="stable")
        self.breaks = joins[order]
        #: Whether the join at each of :attr:`breaks` needs a restart.
        self.rough = np.concatenate([np.ones(len(rough), bool), np.zeros(len(gentle), bool)])[order]
        self.past, self.near = past, near
        self.index = index
        self.reach = reach
        self.short = short
        self._last: tuple[float, float] | None = None  # (t, ṡ) at the start of the last step
        self._aimed: tuple[float, float] | None = None  # (breakpoint, ṡ) of a clipped step
        #: Breakpoints met by a restart (the run's ``breakpoints_met``).
        self.crossed = 0

    def aim(self, solver, duration: float) -> None:
        """Clip the coming step when it would pass the next breakpoint ahead."""
        self._aimed = None
        f, h = getattr(solver, "f", None), getattr(solver, "h_abs", None)
        if not self.breaks.size or f is None or h is None:  # LSODA keeps neither
            return
        t, s, sdot = solver.t, float(solver.y[self.index]), float(f[self.index])
        last, self._last = self._last, (t, sdot)
        if sdot == 0.0:
            return
        # within reach of a breakpoint (just restarted past it, or s turning there) aim beyond it
        if sdot > 0:
            i = int(np.searchsorted(self.breaks, s + self.reach, side="right"))
            step = 1
        else:
            i = int(np.searchsorted(self.breaks, s - self.reach, side="left")) - 1
            step = -1
        if not 0 <= i < len(self.breaks):
            return
        b, rough = float(self.breaks[i]), bool(self.rough[i])
        if not rough:  # worth clipping only for a step as long as half the interval beyond
            after = self.breaks[i + step] if 0 <= i + step < len(self.breaks) else math.inf
            if h * abs(sdot) < 0.5 * abs(after - b):
                return
        sddot = (sdot - last[1]) / (t - last[0]) if last is not None and t > last[0] else 0.0
        d = (b - s) * (1.0 - self.short if rough else 1.0 + self.past)
        disc = sdot * sdot + 2.0 * sddot * d  # solve s + ṡ τ + ½ s̈ τ² = s + d for the first root
        tau = 2.0 * d / (sdot + math.copysign(math.sqrt(disc), sdot)) if disc > 0 else d / sdot
        if not rough and tau < self.near * h:  # the knot near the step's start: straddle it
            return
        if t < t + tau < min(t + h, duration):
            solver.t_bound = t + tau
            self._aimed = (b, sdot) if rough else None

    def release(self, solver, duration: float) -> FloatArray | None:
        """After the step: the solver's end restored; the state to restart from when the step
        ended within ``reach`` of the breakpoint it aimed at (s moved past it), else None."""
        if solver.t_bound == duration:
            return None
        reached = solver.status == "finished"
        solver.t_bound = duration
        if reached:
            solver.status = "running"
        if not reached or self._aimed is None:
            return None
        b, sdot = self._aimed
        if abs(float(solver.y[self.index]) - b) > self.reach:
            return None
        y = np.array(solver.y)
        y[self.index] = np.nextafter(b, math.copysign(math.inf, sdot))
        self.crossed += 1
        self._last = None
        return y
