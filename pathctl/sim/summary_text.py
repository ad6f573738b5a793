"""A run's summary rendered for people: the lines ``pathctl run`` prints, and Jupyter's HTML.

:class:`~pathctl.sim.results.Results` holds the data (:meth:`~pathctl.sim.results.Results.summary`,
a dict); this module words it, with what to change when a limit, a margin or the integrator
complained. What a :class:`Results` shows in Jupyter after its summary is :data:`HTML_VIEWS`, by
name (an extension point: :mod:`pathctl.app.notebook` adds the figures and the 3-D playback).
"""

from __future__ import annotations

import html
from collections.abc import Callable

import numpy as np

from pathctl.sim.results import Results

#: What a :class:`Results` shows in Jupyter after its summary, by name: each view takes the results
#: and gives HTML.
HTML_VIEWS: dict[str, Callable[[Results], str]] = {}


def _fraction(x: float) -> str:
    """A fraction of nominal as a person writes it: 3 figures, and 0 under a thousandth."""
    return "0" if abs(x) < 5e-4 else f"{x:.3g}"


def summary_html(results: Results) -> str:
    """The summary's lines as preformatted HTML, then each of :data:`HTML_VIEWS`."""
    views = "".join(view(results) for view in HTML_VIEWS.values())
    return f"<pre>{html.escape(summary_text(results))}</pre>{views}"


def _feeds_line(results: Results) -> list[str]:
    """A feeds pace's line: each programmed speed against the one achieved where the profile
    holds it (:func:`~pathctl.control.feed_pace.achieved_feeds`); none for other paces."""
    from pathctl.control.feed_pace import achieved_feeds

    pace = results.meta.get("pace") or {}
    feeds, a_max = pace.get("feeds"), pace.get("a_max")
    if pace.get("type") != "feeds" or not isinstance(a_max, (int, float)) or a_max <= 0:
        return []
    if not isinstance(feeds, list) or not all(
        isinstance(r, list) and len(r) == 3 and all(isinstance(x, (int, float)) for x in r)
        for r in feeds
    ):
        return []
    got = achieved_feeds(results["t"], results["s"], feeds, float(a_max))
    if not got:
        return ["feeds             none held long enough to measure"]
    return [
        "feeds             "
        + "; ".join(
            f"{g['feed'] * 1e3:.4g} mm/s programmed, {g['median'] * 1e3:.4g} achieved (least"
            f" {g['least'] * 1e3:.4g}) over {g['length'] * 1e3:.4g} mm"
            for g in got
        )
    ]


def summary_text(results: Results) -> str:
    """The summary of ``results`` as the lines ``pathctl run`` prints, with what to change where
    something went wrong."""
    s = results.summary()
    joints = results.meta.get("joint_names") or [f"u{i + 1}" for i in range(len(s["peak_abs_u"]))]
    units = results.meta.get("joint_units") or ["rad"] * len(joints)
    force = ["N" if unit == "m" else "N·m" for unit in units]
    lines = [
        f"status            {s['status']}" + (f" ({s['reason']})" if s["reason"] else ""),
        f"simulated time    {s['t_final']:.3f} s",
        f"|e_xi| final      {s['final_error']:.3e} m   e_xi = "
        + ", ".join(f"{x:+.3e}" for x in s["final_e_xi"])
        + " m",
        f"|e_xi| peak       {s['peak_error']:.3e} m",
        "peak |u|          "
        + ", ".join(
            f"{j}: {u:.3g} {f}" for j, u, f in zip(joints, s["peak_abs_u"], force, strict=True)
        ),
        (
            f"smallest margin   {s['min_margin']:.4f} (distance to the orthogonal singularity)"
            if np.isfinite(s["min_margin"])
            else "smallest margin   none (the non-orthogonal formulation has no singularity)"
        ),
        f"peak |d1|         {s['peak_abs_d1']:.3e} m (orthogonality residual)",
    ]
    if "final_orientation_error" in s:
        where = s.get("peak_orientation_at")
        lines.append(
            f"|e_o| final/peak  {s['final_orientation_error']:.3e} /"
            f" {s['peak_orientation_error']:.3e} rad (tool orientation error"
            + (f"; the peak at t = {where[0]:.3g} s, s = {where[1]:.4g} m)" if where else ")")
        )
    unit_of = dict(zip(joints, units, strict=False))
    violations = s["joint_limit_violations"]
    if violations:
        lines.append(
            "joint limits      EXCEEDED: "
            + "; ".join(
                f"{j} reached {v['worst']:.4g} {unit_of.get(j, '')} (limit {v['limit']:.4g},"
                f" from t = {v['first_t']:.3g} s)"
                for j, v in violations.items()
            )
            + ". The path or the posture asks for these; move the path, change"
            " q(0)/q_rest, or (redundant arm) "
            + (
                f"raise k_limits (now {results.meta['k_limits']:g})"
                if results.meta.get("k_limits")
                else "set k_limits (the joint-limit barrier)"
            )
        )
    elif results.meta.get("position_limits"):
        lines.append("joint limits      respected throughout")
    broken = s["limit_violations"]
    if broken:
        lines.append(
            "arm limits        EXCEEDED: "
            + "; ".join(
                f"{kind} of {j} reached {v['worst']:.4g} (limit {v['limit']:.4g}, from"
                f" t = {v['first_t']:.3g} s)"
                for kind, joints_ in broken.items()
                for j, v in joints_.items()
            )
            + (
                ""
                if results.meta.get("limits_kept")
                else ". The loop did not keep them: with the limits enabled it slows the pace"
            )
        )
    elif results.meta.get("limits"):
        kept = "velocity, effort" + (
            ", acceleration"
            if any(x is not None for x in results.meta["limits"].get("acceleration", []))
            else ""
        )
        slowed = (
            f"; the pace slowed to {_fraction(s['min_scale'])} of nominal at the least"
            if s["min_scale"] < 1.0
            else ""
        )
        lines.append(f"arm limits        {kept} within the limits throughout{slowed}")
    joins = results.meta.get("path_continuity") or {}
    if joins.get("joins"):
        words = {0: "corners (G0)", 1: "tangent (G1)", 2: "smooth (G2)"}  # continuity, not
        kinds = ", ".join(  # G-code's moves: "G0 at 252" had read like 252 rapids
            f"{words[k]} at {joins[f'G{k}']}" for k in (0, 1, 2) if joins.get(f"G{k}")
        )
        jump = joins["largest_curvature_jump"]
        lines.append(
            f"path joins        {joins['joins']}: {kinds}"
            + (f" (the curvature jumps by up to {jump:.3g} 1/m)" if joins.get("G1") else "")
        )
    lines += _feeds_line(results)
    if "min_clearance" in s:
        where = (
            f"{s['min_clearance_pair']} at t = {s['min_clearance_t']:.3g} s"
            f" (s = {s['min_clearance_s']:.4g} m)"
        )
        contact = s["contact"]
        margin = (results.meta.get("collisions") or {}).get("config", {}).get("margin")
        lines.append(
            f"clearance         CONTACT from t = {contact['t']:.3g} s ({contact['pair']}, s ="
            f" {contact['s']:.4g} m); deepest {-s['min_clearance'] * 1000:.3g} mm, {where}"
            if contact
            else f"clearance         {s['min_clearance'] * 1000:.3g} mm at the least, {where}"
            + (
                f"; margin {margin * 1000:.3g} mm kept"
                if margin is not None and s.get("margin_kept", s["min_clearance"] >= margin - 1e-4)
                else ""
            )
            + (
                f" ({len(s['close_pairs'])} pairs close by construction keep"
                f" {min(s['close_pairs'].values()) * 1000:.3g} mm: "
                + ", ".join(s["close_pairs"])
                + ")"
                if s.get("close_pairs")
                else ""
            )
        )
    unmodelled = results.unmodelled()
    if unmodelled:
        lines.append(
            "plant             models what the controller does not: " + "; ".join(unmodelled)
        )
    missing = results.unmodelled(missing=True)
    if missing:
        lines.append(
            "plant             lacks what the controller compensates (a bias): "
            + "; ".join(missing)
        )
    switch = s.get("method_switch")
    if switch:
        hint = (
            "a large Kk or bandwidth; lower them"
            if results.meta.get("Kd_rule") == "auto"
            else 'a scalar Kd on light distal links, or a large Kk; try Kd = "auto"'
        )
        lines.append(
            f"integrator        {s['method']}: switched at t = {switch['t']:.3g} s, {switch['why']}"
            f" (a gain that makes the loop far faster than the path does this: {hint})"
        )
    return "\n".join(lines)
