"""What one reset fixes for the kinematic level until the next: :class:`Plan`
(:meth:`KinematicController.planned <pathctl.control.kinematic.KinematicController.planned>`
makes it; the follower replaces it whole at each reset)."""

from __future__ import annotations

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
