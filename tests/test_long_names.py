"""Long names in figures (issue 22, item 5): a scenario, robot or variant name of 120 characters gives
titles and legends wrapped inside the figure, in every figure a run, a comparison and a consistency
report write; a fleet's legends summarise and stay outside the axes."""

from __future__ import annotations

import itertools
import re

import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.text import Text
from test_panels import fleet
from test_plots import made_up_trace

from runner.analysis.consistency import ensemble
from runner.figures.consistency import write_consistency_figures
from runner.figures.plots import write_comparison_figures, write_figures

LONG = "a_scenario_name_that_no_column_can_hold_" * 3  # 120 characters, no space to break at


@pytest.fixture
def kept(monkeypatch):
    """The Figure objects as saved, by file stem (the last of a stem's PDF and PNG)."""
    figures: dict[str, Figure] = {}
    save = Figure.savefig

    def keep(self, path, **kwargs):
        out = save(self, path, **kwargs)
        figures[re.match(r"\.?(.*?)\.(pdf|png)", path.name).group(1)] = self  # a temporary name
        return out

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


def assert_inside(figures: dict[str, Figure]) -> None:
    """Every text drawn inside its figure's width (tick labels: those of the axes' tight boxes), and
    the legends clear of the axes."""
    assert figures
    for name, figure in figures.items():
        renderer = figure.canvas.get_renderer()
        width = figure.bbox.width
        axes = figure.findobj(Axes)  # insets too
        ticks = {t for ax in axes for axis in (ax.xaxis, ax.yaxis) for t in axis.findobj(Text)}
        boxes = [ax.get_tightbbox(renderer) for ax in axes]  # what is drawn of the ticks and labels
        boxes += [t.get_window_extent(renderer) for t in figure.findobj(Text)
                  if t.get_visible() and t.get_text().strip() and t not in ticks]  # fmt: skip
        for box in boxes:
            assert box.x0 >= -0.5 and box.x1 <= width + 0.5, (name, box)
        for legend, ax in itertools.product(figure.legends, figure.axes):
            assert not legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer)), name


def test_a_run_of_long_names_keeps_every_title_and_legend_inside_its_figures(tmp_path, kept):
    assert len(LONG) == 120
    robots = (LONG + "1", LONG + "2")
    trace = made_up_trace(0.5, robots=robots, estimator=True, seconds=5,
                          scenario={"name": LONG, "variant": {"controller.mu": 0.3}})  # fmt: skip
    write_figures(trace, tmp_path / "run")
    titles = [ax.title.get_text() for figure in kept.values() for ax in figure.axes if ax.title.get_text()]
    assert any(LONG[:20] in title for title in titles) and all("\n" in t for t in titles if LONG[:20] in t)
    other = made_up_trace(0.3, robots=robots, scenario={"name": LONG, "variant": {"controller.mu": 0.1}})
    write_comparison_figures([(LONG + "_a", trace), (LONG + "_b", other)], tmp_path / "cmp")
    write_consistency_figures(ensemble([trace.robot(robots[0])] * 2), tmp_path / "mc")
    assert {
        "trajectory",
        "error_norm",
        "compare_trajectory",
        "compare_difference",
        f"{robots[0]}_nees",
    } <= set(kept)
    assert_inside(kept)


def test_a_fleet_of_thirteen_summarises_every_legend_outside_the_axes(tmp_path, kept):
    write_figures(fleet(13), tmp_path)
    for name, figure in kept.items():
        texts = [t.get_text() for legend in figure.legends for t in legend.get_texts()]
        assert not any(t.startswith("robot") for t in texts), name  # no robot named one by one
        assert name == "trajectory_time" or "13 robots, a line each" in texts, name
    assert_inside(kept)
