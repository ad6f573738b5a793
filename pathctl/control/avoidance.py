"""The collision damper as rows of the limits' constraint: what the loop keeps of the distances.

:meth:`pathctl.robot.collision.Collisions.damper` gives, for each pair closer than its influence
distance, the row of G q̇ <= h that keeps ḋ >= −k (d − d_s) (k: ``gain``, 1/s; d_s: ``margin``, m).
:func:`damper_rows` packs them as :class:`~pathctl.control.limiting.Rows` for the
:class:`~pathctl.control.limiting.Limiter` (the pace yields when they bind, down to zero when not
even a standing virtual object keeps them) and for the redundancy's QP
(:class:`~pathctl.control.redundancy.BoundedRedundancy`: the null space moves first). Their rate,
for q̈_ref, is ḣ = k ḋ = −k G q̇.
"""

from __future__ import annotations

from typing import Any

from pathctl.control.limiting import Rows
from pathctl.paths import FloatArray


def damper_rows(collisions: Any, q: FloatArray) -> Rows | None:
    """The damper's rows at q, or None when no pair is within the influence distance (or
    ``collisions`` is None or does not avoid)."""
    if collisions is None or not collisions.config.avoid:
        return None
    G, h, which = collisions.damper(q)
    if not len(h):
        return None
    c = collisions.config
    names = [collisions.names[k] for k in which]
    return Rows(G, h, names, c.gain * max(c.margin, 0.1 * c.influence), -c.gain * G)
