"""What the figures say: equal 3-D scales, no offset texts, one run's plain legend, an early stop
drawn without warnings. Each figure is read back just before it is written."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pathctl.app.scenario import Scenario
from pathctl.viz import plots


@pytest.fixture
def drawn(monkeypatch):
    """The figures plots.save writes, drawn, by file name."""
    figures = {}
    original = plots.save

    def keep(fig, path):
        plots._layout(fig)
        fig.canvas.draw()
        figures[path.name] = {
            "offsets": [
                ax.yaxis.get_offset_text().get_text() for ax in fig.axes if ax.name != "3d"
            ],
            "legends": [
                [t.get_text() for t in ax.get_legend().get_texts()]
                for ax in fig.axes
                if ax.get_legend()
            ],
            "limits3d": [
                (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d())
                for ax in fig.axes
                if ax.name == "3d"
            ],
            "zoffset": [
                ax.zaxis.get_offset_text().get_text() for ax in fig.axes if ax.name == "3d"
            ],
        }
        return original(fig, path)

    monkeypatch.setattr(plots, "save", keep)
    return figures


def test_a_planar_track_stays_flat_in_equal_3d_scales(drawn, tmp_path):
    """The issue's case: a track at z = 0.15 m with 2e-7 m of noise on z."""
    from pathctl.sim.results import Results

    a = np.linspace(0.0, 2 * np.pi, 400)
    noise = 2e-7 * np.sin(37 * a)
    r = np.column_stack([1.4 + 0.35 * np.cos(a), 0.35 * np.sin(a), 0.15 + noise])
    plots.plot_path(Results({"p": r + 1e-4, "r": r}), tmp_path / "path.png")
    ((x, y, z),) = drawn["path.png"]["limits3d"]
    spans = [hi - lo for lo, hi in (x, y, z)]
    assert max(spans) - min(spans) < 1e-9 * max(spans)  # one scale on the three axes
    assert spans[2] > 0.6  # the noise does not fill the z axis
    assert drawn["path.png"]["zoffset"] == [""]  # no "1e-7+1.5e-1" over the z label


def test_one_runs_figures_have_plain_legends_and_no_offset_texts(drawn, tmp_path):
    res = Scenario.load("default", ["simulation.duration=3.0"]).run()
    plots.plot_run(res, tmp_path)
    for name, fig in drawn.items():
        for legend in fig["legends"]:
            assert not any(" – " in entry and entry.startswith("1") for entry in legend), name
        for offset in fig["offsets"]:
            assert "+" not in offset, (name, offset)  # "1e-10+1" would read as a value


def test_an_early_stop_is_drawn_without_warnings(tmp_path):
    res = Scenario.load("default", ["simulation.duration=3.0"]).run()
    stopped = type(res)({k: v[:1] for k, v in res.arrays.items()}, res.meta)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plots.plot_run(stopped, tmp_path)


def test_shares_of_the_figures_cover_them_once(tmp_path):
    """plot_run's shares (side-by-side drawing): three shares together are the eight figures,
    each once, in the full call's order; a share out of range is refused."""
    run = Scenario.load("default", ["simulation.duration=1.0"]).run()
    full = [p.name for p in plots.plot_run(run, tmp_path / "all")]
    shares = [[p.name for p in plots.plot_run(run, tmp_path / f"s{k}", k, 3)] for k in range(3)]
    assert sorted(sum(shares, [])) == sorted(full) and len(full) == 8
    assert all(share == [n for n in full if n in share] for share in shares)
    for part, parts in ((2, 2), (-1, 2), (0, 0)):
        with pytest.raises(ValueError, match="part must be"):
            plots.plot_run(run, tmp_path / "bad", part, parts)


def test_the_tool_figure_shows_d1_and_for_a_pose_task_e_o(monkeypatch, tmp_path):
    """tool.png: the signed along-path offset d1 in mm and, for a pose task, |e_o| in degrees;
    the curves drawn are the record's, scaled."""
    drawn = {}

    def keep(fig, path):
        drawn[path.name] = [[line.get_ydata() for line in ax.get_lines()] for ax in fig.axes]
        return path

    monkeypatch.setattr(plots, "save", keep)
    position = Scenario.load("default", ["simulation.duration=0.5"]).run()
    plots.plot_tool(position, tmp_path / "a.png")
    assert len(drawn["a.png"]) == 1
    assert np.allclose(drawn["a.png"][0][0], 1e3 * position["d"][:, 0])
    pose = Scenario.load("ur5-helix-pose", ["simulation.duration=0.5"]).run()
    plots.plot_tool(pose, tmp_path / "b.png")
    d1, e_o = drawn["b.png"]
    assert np.allclose(e_o[0], np.degrees(np.linalg.norm(pose["e_o"], axis=1)))
    assert np.allclose(d1[0], 1e3 * pose["d"][:, 0])
