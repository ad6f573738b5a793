"""A pace that follows a program's feeds: the profile in closed form (two feeds, a rapid, a
corner stop), every speed at or under its feed, a cut without a feed named, and a run whose
achieved feeds the summary reports."""

from __future__ import annotations

import numpy as np
import pytest

from pathctl.control.feed_pace import FeedsConfig, achieved_feeds, feed_profile, piece_speeds, runs
from pathctl.control.paces import make_pace
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.gcode import read_gcode


def _speeds(pace, n=20001):
    t = np.linspace(0.0, pace.duration, n)
    return np.array([pace(x) for x in t])


def test_two_feeds_in_closed_form():
    # 0.1 m at 10 mm/s, then 0.2 m at 20 mm/s, a_max 0.1 m/s²: accelerate 0.1 s to 10 mm/s
    # (0.5 mm), cruise, accelerate 0.1 s to 20 mm/s after the join (1.5 mm), cruise, stop in
    # 0.2 s (2 mm): 0.1 + 9.95 + 0.1 + 9.825 + 0.2 s
    pace = feed_profile([(0.0, 0.1, 0.01), (0.1, 0.3, 0.02)], 0.0, 0.3, 0.1)
    assert pace.duration == pytest.approx(0.1 + 9.95 + 0.1 + 9.825 + 0.2, abs=1e-12)
    s, v, a = _speeds(pace).T
    assert np.all(np.abs(a) <= 0.1 + 1e-12)
    assert np.all(v[s < 0.1 - 1e-9] <= 0.01 + 1e-12) and np.all(v <= 0.02 + 1e-12)
    assert pace(pace.duration)[:2] == (pytest.approx(0.3), 0.0)
    assert pace(5.0)[1] == pytest.approx(0.01) and pace(15.0)[1] == pytest.approx(0.02)
    short = feed_profile([(0.0, 0.001, 0.05)], 0.0, 0.001, 0.1)  # too short to reach its feed
    assert short.duration == pytest.approx(2 * np.sqrt(0.001 / 0.1), abs=1e-12)  # a triangle


def test_a_program_its_rapids_and_a_corner_stop():
    program = "G21 G90\nG0 X0 Y0\nG0 X20 F100\nG1 Y10 F600\nG1 X0 F300\n"
    path = read_gcode(program, rapids="follow", corners="stop")
    pieces = piece_speeds(path, FeedsConfig(rapid=0.2))
    assert [round(v, 6) for _, _, v in pieces] == [0.2, 0.01, 0.005]  # rapid, F600, F300 mm/min
    assert runs(pieces) == [
        [0.0, 0.02, 0.2],
        [0.02, 0.03, 0.01],
        [0.03, pytest.approx(0.05), 0.005],
    ]
    pace = make_pace("feeds", None, path, 0.0, [], rapid=0.2, a_max=1.0)
    s, v, _ = _speeds(pace).T
    for corner in (0.02, 0.03):  # corners = "stop": at rest on each, v² ≤ 2 a |s - corner|
        near = np.abs(s - corner) < 1e-3
        assert near.any() and np.all(v[near] ** 2 <= 2 * 1.0 * np.abs(s[near] - corner) + 1e-12)
    assert v.max() == pytest.approx(np.sqrt(0.02 * 1.0), rel=1e-3)  # the 20 mm rapid: a triangle
    from pathctl.control.start import check_corners

    assert pace.stops == pytest.approx((0.02, 0.03))
    check_corners(pace, path, pace.duration)  # the run is not refused: it stops at both
    moved = pace.starting_at(0.5)
    assert moved.stops == pytest.approx((0.52, 0.53))
    assert moved.duration == pytest.approx(pace.duration, rel=1e-12)


def test_a_cut_without_a_feed_is_named_or_takes_the_default():
    path = read_gcode("G21 G90\nG1 X10\nG1 X20 F600\n")
    with pytest.raises(InvalidParameterError, match="G-code line 2 cuts with no feed"):
        piece_speeds(path, FeedsConfig())
    assert piece_speeds(path, FeedsConfig(feed=0.004))[0][2] == 0.004
    from pathctl.paths import Helix

    with pytest.raises(InvalidParameterError, match="has none: import a G-code program"):
        piece_speeds(Helix(0.1, 0.02), FeedsConfig())


def test_a_run_achieves_its_feeds_and_says_so(tmp_path):
    from pathctl.app.scenario import Scenario
    from pathctl.sim.summary_text import summary_text

    (tmp_path / "part.nc").write_text(
        "G21 G90\nG0 X0 Y0\nG1 X30 F600\nG3 X40 Y10 I0 J10 F300\nG1 Y30\n"
    )
    (tmp_path / "feeds.toml").write_text(
        'name = "feeds"\nextends = "panda-svg-board"\n[path]\ntype = "gcode"\nfile = "part.nc"\n'
        '[pace]\ntype = "feeds"\na_max = 0.2\n[simulation]\nduration = 9.5\n'
    )
    scenario = Scenario.load(tmp_path / "feeds.toml")  # on the svg scenario's tilted board
    results = scenario.run()
    assert results.status == "completed", results.reason
    got = achieved_feeds(results["t"], results["s"], results.meta["pace"]["feeds"], 0.2)
    assert [g["feed"] for g in got] == [pytest.approx(0.005), pytest.approx(0.01)]
    for g in got:
        assert g["median"] == pytest.approx(g["feed"], rel=1e-3)
    text = summary_text(results)
    assert "10 mm/s programmed, 10 achieved" in text
    assert "path joins        2: tangent (G1) at 2" in text  # a class, not a G-code move
