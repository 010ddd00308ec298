"""The robots' trails for a camera, drawn incrementally: what is complete stays drawn.

A trail is cut into chunks of `CHUNK` control ticks. The canvas (the floor with every complete chunk
on it, chunk by chunk and robot by robot) is kept for a camera that does not move, and each frame
adds only the chunk in progress; a moving camera, a floor that changed (a zone starting or ending to
act: the caller's `floor_key`), or time going back, redraws from the floor. Chunks
are always drawn in the same order and the same way, so a frame does not depend on where rendering
started (a segment rendered by another process gives the same pixels).

True trails are solid in the robot's colour; believed trails dashed in a darker shade, the dash
pattern running on along the whole trail. Robots that share a reference path are drawn where they
drove, on the path: the first one's trail is solid, each other's dashed in a pattern of its own
(`SHARED_DASHES`), so colour and dash tell them apart where they overlap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from runner.render.camera import Camera
from runner.render.draw import SHIFT, dashes, fixed, ground
from runner.render.overlay import Painted
from runner.render.timeline import Timeline

#: Control ticks per chunk of trail.
CHUNK = 20
#: Dash patterns (on, off, in line widths) of the true trails of the second, third, ... robot sharing
#: a reference path (the first is solid): long dashes, dots, longer dashes, unlike the believed trail's.
SHARED_DASHES = ((8.0, 3.0), (1.5, 2.0), (14.0, 3.0))


def _length(pixels: np.ndarray) -> np.ndarray:
    """Arc length (N,) px along a pixel polyline (N, 2), from its first point."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pixels, axis=0), axis=1))])


@dataclass(frozen=True)
class _Line:
    """One trail in one camera's pixels (ticks, 2), in OpenCV's fixed point too, with its arc length
    (ticks,) px, so a dash pattern runs on across chunks."""

    pixels: np.ndarray
    points: np.ndarray
    length: np.ndarray

    @classmethod
    def of(cls, camera: Camera, ground_points: np.ndarray) -> _Line:
        pixels, _ = camera.project(ground_points)
        return cls(pixels, fixed(pixels), _length(pixels))

    def pieces(self, a: int, b: int, end: tuple[np.ndarray, np.ndarray] | None, dash: tuple | None) -> list:
        """Ticks a..b (inclusive), then on to `end` (its pixel and fixed point, when given), as
        fixed-point polylines: the whole, or its dashes by `dash` (on, off px)."""
        if dash is None:
            line = (
                self.points[a : b + 1]
                if end is None
                else np.concatenate([self.points[a : b + 1], end[1][None]])
            )
            return [line] if len(line) >= 2 else []
        pixels = (
            self.pixels[a : b + 1] if end is None else np.concatenate([self.pixels[a : b + 1], end[0][None]])
        )
        return [fixed(p) for p in dashes(pixels, dash[0], dash[1], phase=self.length[a]) if len(p) >= 2]


class Trails:
    """Canvases of floor + trails for the frames of one video (`timeline`: the robots' records, shared
    with the other layers of a frame; by default a Timeline of their own)."""

    def __init__(self, robots: list[Painted], thickness: int, timeline: Timeline | None = None):
        self.robots, self.thickness = robots, thickness
        self.timeline = timeline or Timeline([robot.record for robot in robots])
        self.dash = (4.0 * thickness, 3.0 * thickness)
        patterns = [None] + [tuple(thickness * d for d in dash) for dash in SHARED_DASHES]
        self.truth_dash = [patterns[0 if r.sharing == 0 else 1 + (r.sharing - 1) % 3] for r in robots]
        self._camera: Camera | None = None
        self._floor_key: object = None
        self._canvas: np.ndarray | None = None
        self._chunks = 0
        self._lines: list[tuple[_Line, _Line | None]] = []  # each robot's true and believed trail

    def image(
        self, floor: Callable[[Camera], np.ndarray], camera: Camera, t: float, floor_key: object = None
    ) -> np.ndarray:
        """The floor with every trail up to time t (s): RGB (height, width, 3) uint8, a fresh array.
        `floor_key` names what the floor's picture depends on besides the camera."""
        last = self.timeline.last_ticks(t)
        complete = int(last.min()) // CHUNK
        if camera is not self._camera or floor_key != self._floor_key or complete < self._chunks:
            self._camera, self._canvas, self._chunks = camera, floor(camera), 0
            self._floor_key = floor_key
            self._lines = [
                (_Line.of(camera, r.truth), None if r.believed is None else _Line.of(camera, r.believed))
                for r in self.robots
            ]
        for chunk in range(self._chunks, complete):
            self._draw(self._canvas, [(chunk * CHUNK, (chunk + 1) * CHUNK)] * len(self.robots), None)
        self._chunks = complete
        assert self._canvas is not None  # drawn above on the first frame
        image = self._canvas.copy()
        ends = []
        for columns in (("x", "y"), ("x_est", "y_est")):
            pixels = camera.project(ground(self.timeline.at(t, columns)))[0]
            ends.append(list(zip(pixels, fixed(pixels), strict=True)))
        self._draw(image, [(complete * CHUNK, int(k)) for k in last], ends)
        return image

    def _draw(self, image, ticks: list[tuple[int, int]], ends: list[list] | None) -> None:
        """Ticks a..b (inclusive) of each robot's trails, one (a, b) per robot, then, with `ends` (the
        true and the believed positions at the frame's time: for each robot its pixel and fixed point),
        on to them. Consecutive lines of one colour are drawn by one OpenCV call."""
        batches: list[tuple[tuple, list[np.ndarray]]] = []
        for i, (robot, (truth, believed), (a, b)) in enumerate(
            zip(self.robots, self._lines, ticks, strict=True)
        ):
            lines = [
                (robot.color, truth.pieces(a, b, None if ends is None else ends[0][i], self.truth_dash[i]))
            ]
            if believed is not None:
                lines.append(
                    (robot.dark, believed.pieces(a, b, None if ends is None else ends[1][i], self.dash))
                )
            for color, pieces in lines:
                if batches and batches[-1][0] == color:
                    batches[-1][1].extend(pieces)
                elif pieces:
                    batches.append((color, pieces))
        for color, pieces in batches:
            cv2.polylines(image, pieces, False, color, self.thickness, cv2.LINE_AA, SHIFT)
