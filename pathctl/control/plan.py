"""What one reset fixes for the kinematic level until the next: :class:`Plan`
(:meth:`KinematicController.planned <pathctl.control.kinematic.KinematicController.planned>`
makes it; the follower replaces it whole at each reset)."""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

from pathctl.frames import Frame
from pathctl.paths import FloatArray


@dataclass(frozen=True)
class Plan:
    """What one reset fixes for the kinematic level until the next, immutable: the frame along
    the path, the pace's exact stops (m, ascending), the rest posture a redundant arm's null space
    keeps (nq; None: none) and the tool's rotation R_rel held relative to the path frame or the
    world (a pose task's; None: a position task, or ``tool_rotation = "initial"`` before its
    start is known). :meth:`KinematicController.planned` makes one for a start."""

    frame: Frame
    stops: tuple[float, ...] = ()
    q_rest: FloatArray | None = None
    R_rel: FloatArray | None = None
    R_rel_T: FloatArray | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.R_rel is not None:
            object.__setattr__(self, "R_rel_T", self.R_rel.T.copy())

    def stretch(self, s_d: float) -> tuple[float, float]:
        """Where the virtual object may be (m): the path's domain, or, with :attr:`stops` (a
        pace's exact stops at corners), the stretch between the stops that holds s_d (a stop
        belongs to the stretch that ends there until the pace leaves it): the frame on either
        side of a corner is then read from the side the pace is on."""
        curve, stops = self.frame.curve, self.stops
        if not stops:
            return curve.s_min, curve.s_max
        k = bisect.bisect_left(stops, s_d)
        lo = stops[k - 1] if k > 0 else curve.s_min
        # just short of the stop ahead: the frame of the piece that ends there, not the next one's
        hi = stops[k] - 1e-12 if k < len(stops) else curve.s_max
        return lo, hi
