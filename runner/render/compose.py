"""One video frame, layer by layer: the floor (drawn once per camera), trails and markers, the
robots rendered by PyBullet over them, arrows and labels, then the HUD, legend and strip chart."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runner.render.camera import Camera
from runner.render.disturb import actions, zones
from runner.render.floor import Floor
from runner.render.hud import MODES, Hud, Legend, StripChart
from runner.render.overlay import Overlay, painted_robots
from runner.render.replay import ReplayScene
from runner.render.text import Text
from runner.render.trails import Trails
from runner.trace.derived import optional_column
from runner.trace.record import RobotTrace, Trace

#: Columns of the true wheel angles (left, right), rad, which turn the wheels in the video when recorded.
WHEEL_COLUMNS = ("phi_l", "phi_r")


def line_width(height: int) -> int:
    """Width of trails and outlines in a frame `height` px tall, px."""
    return max(2, round(height / 160))


def cap_height(height: int) -> float:
    """Cap height of labels in a frame `height` px tall, px (at least text.MIN_CAP_HEIGHT)."""
    return height / 40


#: The most of a frame's area the HUD and legend may cover together.
PANEL_SHARE = 0.15


@dataclass(frozen=True)
class Panels:
    """The HUD and legend of one video and where the legend goes (None: no room for one)."""

    hud: Hud
    legend: Legend | None
    legend_on_top: bool

    def area(self) -> int:
        """Pixels the two cover, px²."""
        legend = self.legend.image.shape[0] * self.legend.image.shape[1] if self.legend else 0
        return self.hud.width * self.hud.height + legend


def panels(trace: Trace, width: int, height: int) -> Panels:
    """The fullest HUD and legend that fit beside each other in `width` px and together cover at most
    PANEL_SHARE of the frame: the legend in two rows, then one; then the HUD in one line; then no
    legend."""
    robots = painted_robots(trace)
    acting = actions(trace)
    mono, text, thickness = Text(cap_height(height), mono=True), Text(cap_height(height)), line_width(height)
    legends = [Legend(robots, text, thickness, rows) for rows in (2, 1)]
    hud = None
    for mode in MODES:
        hud = Hud(robots, acting, mono, mode)
        for legend in legends:
            h, w = legend.image.shape[:2]
            on_top = hud.width + w <= width
            found = Panels(hud, legend, on_top)
            room = on_top or hud.height + h <= height
            if w <= width and room and found.area() <= PANEL_SHARE * width * height:
                return found
    assert hud is not None  # MODES is not empty
    return Panels(hud, None, True)


def panel_bands(trace: Trace, width: int, height: int) -> tuple[int, int]:
    """Rows (px) the HUD and legend take at the top and the bottom of the frame, which the camera
    leaves to them."""
    found = panels(trace, width, height)
    legend = found.legend.image.shape[0] if found.legend else 0
    gap = found.hud.mono.line // 4
    if found.legend_on_top:
        return max(found.hud.height, legend) + gap, 0
    return found.hud.height + gap, legend + gap


class Composer:
    """Makes the frames of one Trace at one size; `scene` is the ReplayScene it renders robots with."""

    def __init__(
        self, trace: Trace, scene: ReplayScene, width: int, height: int, extent, *, inset: bool, plan: bool
    ):
        self.trace, self.scene = trace, scene
        thickness = line_width(height)
        text = Text(cap_height(height))
        acting = actions(trace)
        self.floor = Floor(extent, zones(trace), text, thickness, plan)
        self.overlay = Overlay(trace, acting, text, thickness)
        self.timeline = self.overlay.timeline
        self.trails = Trails(self.overlay.robots, thickness, self.timeline)
        self.panels = panels(trace, width, height)
        duration = float(trace.scenario["duration"])
        chart = (round(0.36 * width), round(0.30 * height))
        self.chart = StripChart(self.overlay.robots, duration, *chart, text) if inset else None
        self._spinning = [_records_wheels(robot) for robot in trace.robots]

    def frame(self, camera: Camera, t: float) -> np.ndarray:
        """The frame at simulated time t (s): RGB (height, width, 3) uint8."""
        positions, quaternions = self.timeline.poses(t)
        wheels = self.timeline.at(t, WHEEL_COLUMNS) if any(self._spinning) else [None] * len(positions)
        self.scene.place(
            list(zip(positions, quaternions, strict=True)),
            [angles if spins else None for angles, spins in zip(wheels, self._spinning, strict=True)],
        )
        image = self.trails.image(lambda cam: self.floor.image(cam, t), camera, t, self.floor.state(t))
        self.overlay.draw_under(image, camera, t)
        self.scene.compose(image, camera)
        self.overlay.draw_over(image, camera, t, self.scene.sizes(camera))
        self.panels.hud.draw(image, t)
        if self.panels.legend is not None:
            self.panels.legend.draw(image, self.panels.legend_on_top)
        if self.chart is not None:
            self.chart.draw(image, t)
        return image


def _records_wheels(robot: RobotTrace) -> bool:
    """Whether the Trace holds the robot's true wheel angles at every tick."""
    columns = [optional_column(robot, name) for name in WHEEL_COLUMNS]
    return all(c is not None and np.isfinite(c).all() for c in columns)
