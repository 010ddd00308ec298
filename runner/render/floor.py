"""The floor under the robots, drawn (not rendered): a plain light ground, a metre grid, the
disturbances' zones with their labels, and a scale bar. It depends only on the camera and on which
zones act (a function of t), so a camera that does not move gets it drawn once per change.

A zone that acts is filled, outlined in its colour and labelled in dark ink on white; one that does
not is only a thin outline with a grey label: still there to see coming (a robot heading for an icy
patch reads as a story), but no longer claiming the eye once its effect is over.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from runner.render.camera import Camera, ground_point
from runner.render.disturb import Zone
from runner.render.draw import SHIFT, fill, fixed, ground, polyline
from runner.render.text import Text

#: Ground and grid colours of the overview (oblique) and the plan view.
FLOOR = {"overview": (226, 226, 222), "plan": (252, 252, 250)}
GRID = {"overview": (205, 205, 200), "plan": (226, 226, 226)}
#: Zone colours by kind: friction patches are icy blue, trigger zones amber, payload zones violet.
ZONE_COLORS = {"friction_patch": (70, 140, 215), "payload": (150, 80, 190)}
TRIGGER_COLOR = (215, 140, 20)
#: Opacity of an acting zone's fill, by kind ("trigger": every zone that triggers a disturbance).
ACTIVE_FILL = {"friction_patch": 0.30, "trigger": 0.20}
INK = (40, 40, 40)
#: Labels of zones that do not act.
FAINT_INK = (130, 130, 130)
#: How far the grid reaches beyond what the camera frames, m.
GRID_BEYOND = 8.0


class Floor:
    """Draws the floor of a run for any camera; caches the last camera's picture."""

    def __init__(self, extent: np.ndarray, zones: list[Zone], text: Text, thickness: int, plan: bool):
        """`extent` (2, 3): the box (m) the grid must cover at least."""
        self.zones, self.text, self.thickness = zones, text, thickness
        self.style = "plan" if plan else "overview"
        lo, hi = np.floor(extent[0, :2]) - GRID_BEYOND, np.ceil(extent[1, :2]) + GRID_BEYOND
        self._grid = [((x, lo[1]), (x, hi[1])) for x in np.arange(lo[0], hi[0] + 0.5)]
        self._grid += [((lo[0], y), (hi[0], y)) for y in np.arange(lo[1], hi[1] + 0.5)]
        self._cached: tuple[Camera, tuple[bool, ...], np.ndarray] | None = None

    def state(self, t: float) -> tuple[bool, ...]:
        """Which zones act at time t (s): what, besides the camera, the floor's picture depends on."""
        return tuple(zone.acts(t) for zone in self.zones)

    def image(self, camera: Camera, t: float) -> np.ndarray:
        """The floor through `camera` at time t (s): RGB (height, width, 3) uint8 (a fresh copy)."""
        state = self.state(t)
        if self._cached is None or self._cached[0] is not camera or self._cached[1] != state:
            self._cached = (camera, state, self._draw(camera, state))
        return self._cached[2].copy()

    def _draw(self, camera: Camera, state: tuple[bool, ...]) -> np.ndarray:
        frame = np.empty((camera.height, camera.width, 3), np.uint8)
        frame[:] = FLOOR[self.style]
        for a, b in self._grid:
            polyline(frame, camera, ground([a, b]), GRID[self.style], 1)
        for zone, acts in zip(self.zones, state, strict=True):
            self._zone(frame, camera, zone, acts)
        self._scale_bar(frame, camera)
        return frame

    def _zone(self, frame: np.ndarray, camera: Camera, zone: Zone, acts: bool) -> None:
        color = ZONE_COLORS.get(zone.kind, TRIGGER_COLOR)
        boundary = ground(outline(zone))
        pixels, valid = camera.project(boundary)
        if not valid.all():
            return
        dash = None if zone.kind == "friction_patch" else (8.0 * self.thickness, 5.0 * self.thickness)
        top = pixels[np.argmin(pixels[:, 1])]
        x = min(max(2, pixels[:, 0].mean() - self.text.width(zone.label) / 2), frame.shape[1] - 2)
        at = (x, top[1] - self.text.line)
        if acts:
            fill(frame, pixels, color, ACTIVE_FILL.get(zone.kind, ACTIVE_FILL["trigger"]))
            polyline(frame, camera, boundary, color, self.thickness, dash, closed=True)
            self.text.draw(frame, zone.label, at, INK, (255, 255, 255))
        else:
            faint = tuple(round(0.55 * c + 0.45 * f) for c, f in zip(color, FLOOR[self.style], strict=True))
            polyline(frame, camera, boundary, faint, max(1, self.thickness // 2), dash, closed=True)  # type: ignore[arg-type]  # three channels
            self.text.draw(frame, zone.label, at, FAINT_INK)

    def _scale_bar(self, frame: np.ndarray, camera: Camera) -> None:
        """A bar of a round length (m) on the ground near the bottom-left corner, labelled. It lies along
        the ground line the image shows level there, so it stays level and in the frame however the
        camera looks (along the world's x axis, an oblique view could run it off the bottom)."""
        h, w = frame.shape[:2]
        u, v = 0.04 * w, h - 2.2 * self.text.line
        start, right = ground_point(camera, u, v), ground_point(camera, u + 1.0, v)
        if start is None or right is None:
            return
        along = (right - start) / max(float(np.linalg.norm(right - start)), 1e-12)
        (origin, unit), _ = camera.project(np.stack([start, start + along]))
        px_per_m = float(np.linalg.norm(unit - origin))
        metres = _round_length(0.18 * w / max(px_per_m, 1e-9))
        bar = np.stack([start, start + metres * along])
        polyline(frame, camera, bar, INK, max(2, self.thickness))
        (p0, p1), _ = camera.project(bar)
        tick = (0.0, -0.4 * self.text.line)
        for p in (p0, p1):
            cv2.line(frame, *(tuple(int(c) for c in fixed(q[None])[0]) for q in (p, p + tick)), INK,  # type: ignore[call-overload]  # two (x, y) pixel points
                     max(1, self.thickness // 2), cv2.LINE_AA, SHIFT)  # fmt: skip
        label = f"{metres:g} m"
        self.text.draw(frame, label, (p1[0] + 6, p1[1] - self.text.line * 0.6), INK)


def outline(zone: Zone, points: int = 64) -> np.ndarray:
    """The zone's boundary (N, 2), m."""
    cx, cy = zone.center
    if zone.radius is not None:
        angle = np.linspace(0.0, 2.0 * math.pi, points, endpoint=False)
        return np.stack([cx + zone.radius * np.cos(angle), cy + zone.radius * np.sin(angle)], axis=1)
    hw, hh = zone.size[0] / 2.0, zone.size[1] / 2.0  # type: ignore[index]  # a zone without a radius has a size
    return np.array([[cx - hw, cy - hh], [cx + hw, cy - hh], [cx + hw, cy + hh], [cx - hw, cy + hh]])


def _round_length(metres: float) -> float:
    """The largest of 1, 2, 5 x 10^k m not above `metres`."""
    power = 10.0 ** math.floor(math.log10(metres))
    return max(m * power for m in (1, 2, 5) if m * power <= metres)
