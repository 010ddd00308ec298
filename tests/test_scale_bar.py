"""The floor's scale bar stays level and inside the frame whichever way an oblique camera looks: it
lies along the ground line the image shows level at its corner, not along the world's x axis."""

import numpy as np
import pytest

from runner.render.camera import Rig, oblique
from runner.render.floor import INK, Floor
from runner.render.text import Text

WIDTH, HEIGHT = 640, 480


@pytest.mark.parametrize("azimuth", [20.0, 90.0, 180.0, -90.0, -135.0])
def test_the_scale_bar_is_level_and_in_the_frame_from_any_azimuth(azimuth):
    camera = Rig(oblique(55.0, azimuth), (0.0, 0.0, 1.0), 8.0).camera((0.0, 0.0, 0.0), WIDTH, HEIGHT)
    extent = np.array([[-3.0, -3.0, 0.0], [3.0, 3.0, 0.3]])
    frame = Floor(extent, [], Text(12.0), 2, plan=False).image(camera, 0.0)
    ink = np.all(np.abs(frame.astype(int) - INK) <= 30, axis=2)
    ink[: HEIGHT // 2] = False  # the bar and its label sit near the bottom-left corner
    rows, cols = np.nonzero(ink[:, : WIDTH // 2])
    assert len(rows) > 50  # drawn, with its label
    bar_rows = rows[cols < 0.04 * WIDTH + 0.15 * WIDTH]  # the bar's own run, left of its label
    widest = max(np.bincount(bar_rows))  # the bar is one level run of ink
    assert widest > 0.1 * WIDTH
    level = np.argmax(np.bincount(bar_rows))
    assert HEIGHT * 0.8 < level < HEIGHT - 2
