"""How a run and a scenario show themselves in Jupyter (IPython's ``_repr_html_``): no server.

A :class:`~pathctl.sim.Results` shows its summary (:func:`pathctl.sim.summary_text.summary_html`),
then the views registered in :data:`pathctl.sim.summary_text.HTML_VIEWS`; this module adds two: the
standard figures
(inline PNG) and the 3-D playback, the self-contained ``animation.html`` in an ``<iframe srcdoc>``
(it needs the arm and the path, rebuilt from the results' metadata, hence the app layer). A
:class:`~pathctl.app.scenario.Scenario` shows its sections and settings. Matplotlib and meshcat are
imported when a view is drawn, not when this module is.
"""

from __future__ import annotations

import base64
import html
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pathctl.sim.results import Results
from pathctl.sim.summary_text import HTML_VIEWS

if TYPE_CHECKING:
    from pathctl.app.scenario import Scenario

#: The figures a run shows inline, in this order (names of :func:`pathctl.viz.plots.plot_run`'s files).
FIGURES = ("errors.png", "controls.png", "path.png")


def figures_html(results: Results) -> str:
    """The run's error, control and path figures as inline PNG images."""
    from pathctl.viz.plots import plot_run

    with tempfile.TemporaryDirectory() as folder:
        files = {p.name: p for p in plot_run(results, Path(folder))}
        images = [
            f'<img alt="{name}" style="max-width:100%" src="data:image/png;base64,'
            f'{base64.b64encode(files[name].read_bytes()).decode()}"/>'
            for name in FIGURES
            if name in files
        ]
    return "".join(images)


def animation_html(results: Results, height: int = 420) -> str:
    """The run's 3-D playback (the self-contained page ``pathctl run`` writes) in an iframe."""
    from pathctl.app.scene import write_html

    with tempfile.TemporaryDirectory() as folder:
        page = write_html(results, Path(folder) / "animation.html").read_text(encoding="utf-8")
    return (
        f'<iframe srcdoc="{html.escape(page, quote=True)}" style="width:100%;height:{height}px;'
        'border:1px solid #ccc"></iframe>'
    )


def scenario_html(scenario: Scenario) -> str:
    """A scenario's name, description and the settings of each section as an HTML table."""
    rows = []
    for section, values in scenario.config.items():
        if not isinstance(values, dict):
            continue
        shown = ", ".join(
            f"{key} = {html.escape(repr(value))}"
            for key, value in values.items()
            if value is not None
        )
        rows.append(f"<tr><th style='text-align:left'>[{section}]</th><td>{shown}</td></tr>")
    description = html.escape(str(scenario.config.get("description", "")))
    return (
        f"<b>Scenario {html.escape(scenario.name)}</b><p>{description}</p>"
        f"<table>{''.join(rows)}</table>"
    )


def _view(draw: Any) -> Any:
    """A view that degrades to a one-line note when it cannot be drawn (a run without a scene)."""

    def safe(results: Results) -> str:
        try:
            return draw(results)
        except Exception as exc:  # noqa: BLE001 - a display must not raise in a notebook
            return f"<p><i>({draw.__name__} not shown: {html.escape(str(exc))})</i></p>"

    return safe


HTML_VIEWS.setdefault("figures", _view(figures_html))
HTML_VIEWS.setdefault("animation", _view(animation_html))
