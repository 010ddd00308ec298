"""Robot and figure colours stay distinct beyond ten (issue 22, item 5): the first ten as before, then
the perceptual palette's, every pair apart in OKLab."""

from __future__ import annotations

import matplotlib.colors
import numpy as np
import pytest

from runner.figures.style import palette
from runner.scenario.models import COLORS, Scenario
from runner.scenario.palette import distinct_colors, oklab

#: The smallest OKLab distance between two colours of a palette of this many (a just noticeable
#: difference in OKLab is about 0.02): at most 30 as far apart as the first ten, 100 still three JNDs.
MIN_GAP = {12: 0.1, 30: 0.1, 100: 0.06}


def min_gap(colors) -> float:
    lab = oklab(colors)
    gaps = np.linalg.norm(lab[:, None] - lab[None], axis=-1)
    return float(gaps[np.triu_indices(len(lab), 1)].min())


def fleet(count: int) -> Scenario:
    path = {"type": "circle", "radius": 1.0, "period": 20}
    robots = [{"name": f"r{i}", "path": {**path, "origin": [3.0 * i, 0.0]}} for i in range(count)]
    limits = {"robots": count}
    return Scenario.model_validate({"name": "f", "duration": 1, "robots": robots, "limits": limits})


@pytest.mark.parametrize("count", sorted(MIN_GAP))
def test_robots_without_a_colour_get_distinct_ones_the_first_ten_unchanged(count):
    colors = [robot.color for robot in fleet(count).with_colors().robots]
    assert colors[:10] == list(COLORS.values())
    assert len(set(colors)) == count
    assert min_gap(colors) >= MIN_GAP[count]
    assert all(0.35 - 1e-9 <= lightness <= 0.80 + 1e-9 for lightness in oklab(colors[10:])[:, 0])


@pytest.mark.parametrize("count", sorted(MIN_GAP))
def test_figure_colours_start_with_tableau_and_stay_distinct(count):
    colors = palette(count)
    tableau = list(matplotlib.colors.TABLEAU_COLORS.values())
    assert [matplotlib.colors.to_hex(c) for c in colors[:10]] == tableau
    assert len(set(colors)) == count and min_gap(colors) >= MIN_GAP[count]


def test_the_palette_is_deterministic_and_a_prefix_of_a_longer_one():
    assert distinct_colors(list(COLORS.values()), 30) == distinct_colors(list(COLORS.values()), 100)[:30]
    assert distinct_colors([], 0) == [] and len(distinct_colors([], 5)) == 5


def test_oklab_matches_the_reference_values():
    # Ottosson's published values: white (1, 0, 0), sRGB red (0.6280, 0.2249, 0.1258)
    assert oklab([1.0, 1.0, 1.0])[0] == pytest.approx([1.0, 0.0, 0.0], abs=1e-4)
    assert oklab([1.0, 0.0, 0.0])[0] == pytest.approx([0.6280, 0.2249, 0.1258], abs=1e-3)
