"""A run and a scenario in Jupyter: their rich display (``_repr_html_``), with no server."""

from __future__ import annotations

import html
import re

import numpy as np

import pathctl
from pathctl.app.scenario import Scenario
from pathctl.sim.results import Results
from pathctl.sim.summary_text import HTML_VIEWS, summary_text


def test_a_run_shows_its_summary_figures_and_playback_inline():
    results = Scenario.load("default", ["simulation.duration=1.0"]).run()
    page = results._repr_html_()
    summary = re.search(r"<pre>(.*?)</pre>", page, re.S)
    assert summary and html.unescape(summary.group(1)) == summary_text(results)
    assert page.count('src="data:image/png;base64,') == 3  # errors, controls, path
    frame = re.search(r'<iframe srcdoc="(.*?)"', page, re.S)
    assert frame, "no playback"
    inner = html.unescape(frame.group(1))
    assert inner.lstrip().lower().startswith("<!doctype html") and "meshcat" in inner.lower()
    assert not re.search(
        r"<(script|link)[^>]+(src|href)=", inner
    )  # self-contained: nothing to fetch


def test_a_run_without_a_scene_still_shows_its_summary():
    t = np.linspace(0.0, 1.0, 11)
    z = np.zeros((11, 3))
    arrays = {k: z for k in ("q", "qdot", "u", "e_xi", "p", "r", "d", "xi", "xi_d", "delta")}
    arrays.update(t=t, s=t, sdot=t, margin=t + 1, scale=t * 0 + 1, manipulability=t + 1, V=t)
    page = Results(arrays, {})._repr_html_()
    assert "<pre>" in page and "not shown" in page  # a view that cannot draw says why


def test_a_scenario_shows_its_sections_and_the_top_level_registers_the_views():
    scenario = Scenario.load("default")
    page = scenario._repr_html_()
    for section, values in scenario.config.items():
        if isinstance(values, dict):
            assert f"[{section}]" in page
    assert "helix" in page and "Kk = 0.5" in page
    assert pathctl.Results is Results and {"figures", "animation"} <= set(HTML_VIEWS)
