"""The collision damper as a limit of the loop: what it keeps of the distances.

:meth:`pathctl.robot.collision.Collisions.damper` gives, for each pair closer than its influence
distance, the row of G q̇ <= h that keeps ḋ >= −k (d − d_s) (k: ``gain``, 1/s; d_s: ``margin``, m).
:class:`CollisionDamper` packs them as :class:`~pathctl.control.constraints.Rows` at each
evaluation, for the :class:`~pathctl.control.time_scaling.Limiter` (the pace yields when they bind,
down to zero when not even a standing virtual object keeps them) and for the redundancy's QP
(:class:`~pathctl.control.redundancy.BoundedRedundancy`: the null space moves first). Their rate, for
q̈_ref, is ḣ = k ḋ = −k G q̇, and a row held with equality also turns: G q̈ = ḣ − Ġ q̇, with Ġ
from :meth:`~pathctl.robot.collision.Collisions.damper_turn` when the redundancy asks.
"""

from __future__ import annotations

from typing import Any

from pathctl.control.constraints.rows import Rows
from pathctl.paths import FloatArray


class CollisionDamper:
    """The velocity damper of the pairs of ``collisions`` (a
    :class:`~pathctl.robot.collision.Collisions`, or None: no rows)."""

    def __init__(self, collisions: Any) -> None:
        self.collisions = collisions

    @property
    def active(self) -> bool:
        """Whether the damper gives rows at all (collisions given, ``avoid`` on)."""
        return self.collisions is not None and bool(self.collisions.config.avoid)

    def rows(self, q: FloatArray) -> Rows | None:
        """The damper's rows at q, or None when no pair is within the influence distance."""
        if not self.active:
            return None
        collisions = self.collisions
        G, h, which = collisions.damper(q)
        if not len(h):
            return None
        c = collisions.config
        names = [collisions.names[k] for k in which]

        def turn(v: FloatArray) -> FloatArray:
            return collisions.damper_turn(q, v, which)

        return Rows(G, h, names, c.gain * max(c.margin, 0.1 * c.influence), -c.gain * G, turn)
