"""A pace that follows a tool path's own feeds: each G-code move at its F, rapids at a rapid speed.

The path says, piece by piece, how fast its tool should go (:meth:`Segments.feeds
<pathctl.paths.segments.Segments.feeds>`: a G-code program's F per move, in m/s; a rapid G0
followed as a line). :func:`feed_profile` turns that into the fastest speed profile ṡ_d(s) that
never exceeds a piece's feed, changes speed at ``a_max`` at most, starts and ends at rest and
comes to rest at each corner the path keeps (a G0 join):

- a forward pass from the start, v(b_i)² ≤ v(a_i)² + 2 a_max L_i, and a backward one from the
  end, bound the speed at each join by what the pieces on both sides allow;
- inside a piece, v(s)² = min(F², v(a)² + 2 a_max (s − a), v(b)² + 2 a_max (b − s)): the least of
  three lines in s, so its kinks are known in closed form and the profile is exact on a grid of
  the joins and those kinks, where the acceleration is constant between points
  (:class:`~pathctl.control.pace.TabulatedPace`).

A piece that is blended in (a corner's G2 bridge, a sampled curve) takes the slower of its
neighbours' feeds; a cut with no feed (a G1 before any F) takes ``feed``, or is refused naming its
line. The arm's limits then bind as with any pace: the time scaling yields, and the summary says
which feeds were achieved (:func:`achieved_feeds`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pathctl.config import POSITIVE, Config, setting
from pathctl.control.pace import TabulatedPace
from pathctl.exceptions import InvalidParameterError
from pathctl.paths import Curve


@dataclass(frozen=True)
class FeedsConfig(Config):
    """The program's feeds (see the module's docstring)."""

    what = "a feeds pace"
    rapid: float = setting(
        0.25,
        unit="m/s",
        doc="the speed of rapid moves (G0); 0.25 m/s is ISO 10218's reduced speed",
        check=POSITIVE,
    )
    a_max: float = setting(0.5, unit="m/s²", doc="the largest change of speed", check=POSITIVE)
    feed: float | None = setting(
        None,
        unit="m/s",
        doc="the speed of a cut the program gives no feed for (default: refused)",
        check=POSITIVE,
    )


def piece_speeds(path: Curve, c: FeedsConfig) -> list[tuple[float, float, float]]:
    """(start, end, speed) per piece of ``path`` (m, m, m/s), see the module's docstring."""
    rows = path.feeds()
    if rows is None:
        raise InvalidParameterError(
            f"a feeds pace follows a tool path's feeds, and {path!r} has none: import a G-code"
            ' program (path type = "gcode"), or use another pace'
        )
    speeds: list[float | None] = []
    for _, _, feed, rapid, line, exact in rows:
        if rapid:
            speeds.append(c.rapid)
        elif feed is not None:
            speeds.append(float(feed))
        elif exact and c.feed is None:
            raise InvalidParameterError(
                f"G-code line {line} cuts with no feed (no F before it): give the program an F,"
                " or the pace a feed = a speed (m/s)"
            )
        else:
            speeds.append(c.feed if exact else None)
    for i, v in enumerate(speeds):  # a blend: the slower of its neighbours
        if v is None:
            near = [x for x in (speeds[i - 1] if i else None, _next_known(speeds, i)) if x]
            speeds[i] = min(near) if near else c.feed
    if any(v is None for v in speeds):
        raise InvalidParameterError(
            "the path gives no feeds (an SVG drawing, a curve): give the pace a feed (m/s),"
            " or use another pace"
        )
    return [(a, b, float(v)) for (a, b, *_), v in zip(rows, speeds, strict=True)]  # type: ignore[arg-type]


def _next_known(speeds: list[float | None], i: int) -> float | None:
    return next((x for x in speeds[i + 1 :] if x is not None), None)


@dataclass(frozen=True)
class FeedPace(TabulatedPace):
    """The tabulated profile of :func:`feed_profile`, with the corners it comes to rest at
    (``stops``, m: where the follower switches the frame to the next piece)."""

    stops: tuple[float, ...] = ()

    def starting_at(self, s0: float) -> FeedPace:
        """The same profile and stops moved to start at s0 (m)."""
        shift = float(s0) - self.s[0]
        if shift == 0:
            return self
        moved = (tuple(x + shift for x in self.s), self.sdot, tuple(x + shift for x in self.stops))
        return FeedPace(*moved)


def feed_profile(
    pieces: list[tuple[float, float, float]], s0: float, s_end: float, a_max: float,
    stops: list[float] = (),  # type: ignore[assignment]
) -> FeedPace:  # fmt: skip
    """The speed profile over [s0, s_end] (m) of ``pieces`` (start, end, speed), at rest at both
    ends and at each of ``stops`` (m), changing speed at ``a_max`` (m/s²) at most."""
    cut = [(max(a, s0), min(b, s_end), v) for a, b, v in pieces if b > s0 and a < s_end]
    cut = [(a, b, v) for a, b, v in cut if b - a > 1e-12]
    n = len(cut)
    joins = [cut[0][0]] + [b for _, b, _ in cut]
    cap = np.array([0.0] + [min(cut[i][2], cut[i + 1][2]) for i in range(n - 1)] + [0.0])
    for k, s in enumerate(joins):
        if any(abs(s - x) < 1e-9 for x in stops):
            cap[k] = 0.0
    fwd, back = cap.copy(), cap.copy()
    for i in range(n):
        fwd[i + 1] = min(fwd[i + 1], math.sqrt(fwd[i] ** 2 + 2 * a_max * (joins[i + 1] - joins[i])))
    for i in range(n - 1, -1, -1):
        back[i] = min(back[i], math.sqrt(back[i + 1] ** 2 + 2 * a_max * (joins[i + 1] - joins[i])))
    v = np.minimum(fwd, back)
    grid_s: list[float] = [joins[0]]
    grid_v: list[float] = [float(v[0])]
    for i, (a, b, feed) in enumerate(cut):
        va2, vb2, f2 = v[i] ** 2, v[i + 1] ** 2, feed**2
        kinks = [
            a + (f2 - va2) / (2 * a_max),  # the forward ramp reaches the feed
            b - (f2 - vb2) / (2 * a_max),  # the backward ramp leaves it
            0.5 * (a + b) + (vb2 - va2) / (4 * a_max),  # the two ramps meet
        ]
        for s in sorted(x for x in kinks if a + 1e-12 < x < b - 1e-12):
            grid_s.append(s)
            grid_v.append(_speed(s, a, b, va2, vb2, f2, a_max))
        grid_s.append(b)
        grid_v.append(float(v[i + 1]))
    s_arr, v_arr = np.array(grid_s), np.array(grid_v)
    keep = np.concatenate([[True], np.diff(s_arr) > 1e-12])
    inside = tuple(float(x) for x in stops if s0 < x < s_end)
    return FeedPace(tuple(s_arr[keep]), tuple(v_arr[keep]), inside)


def _speed(s: float, a: float, b: float, va2: float, vb2: float, f2: float, a_max: float) -> float:
    """v(s) inside a piece: the least of its feed and the two ramps (see the module's docstring)."""
    return math.sqrt(max(0.0, min(f2, va2 + 2 * a_max * (s - a), vb2 + 2 * a_max * (b - s))))


def runs(pieces: list[tuple[float, float, float]]) -> list[list[float]]:
    """Consecutive pieces of one speed merged: [start, end, speed] (m, m, m/s)."""
    out: list[list[float]] = []
    for a, b, v in pieces:
        if out and out[-1][2] == v and abs(out[-1][1] - a) < 1e-12:
            out[-1][1] = b
        else:
            out.append([a, b, v])
    return out


def achieved_feeds(
    t: np.ndarray, s: np.ndarray, feeds: list[list[float]], a_max: float
) -> list[dict[str, Any]]:
    """Per programmed speed: how fast the run went where the profile holds it (the runs of that
    speed, less a ramp's length v²/(2 a_max) at each end), from the recorded s(t): the median and
    the least ṡ (finite differences), and the length that was measured (m)."""
    sdot = np.gradient(s, t)
    out = []
    for speed in sorted({r[2] for r in feeds}):
        ramp = speed**2 / (2 * a_max)
        mask = np.zeros(len(s), dtype=bool)
        length = 0.0
        for a, b, v in feeds:
            if v == speed and b - a > 2 * ramp:
                mask |= (s > a + ramp) & (s < b - ramp)
                length += b - a - 2 * ramp
        if mask.sum() >= 3:
            out.append(
                {
                    "feed": speed,
                    "median": float(np.median(sdot[mask])),
                    "least": float(sdot[mask].min()),
                    "length": length,
                }
            )
    return out
