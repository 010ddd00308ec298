"""What OpenCV draws over each rendered frame, projected with the frame's own Camera.

Per robot, in its colour: the reference path (thin), the true trail (thick), the believed trail
(dashed, darker; robots with an estimator only) and, when the Trace records the position covariance,
the 95 % ellipse around the believed position. Events get a ring and their label for `EVENT_SHOWN` s.
A HUD (top left) gives the simulated time and each robot's g and position error; an optional strip
chart (bottom right) plots position error and g against time up to the current instant.

Frames are RGB, shape (height, width, 3), uint8, drawn on in place.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from runner.render.camera import Camera
from runner.trace.derived import (
    covariance_columns,
    covariance_ellipse,
    has_estimator,
    last_tick,
    position_at,
    robot_colors,
    robot_specs,
    tracking_errors,
)
from runner.trace.record import RobotTrace, Trace

#: How long an event's marker and label stay on screen, s of simulated time.
EVENT_SHOWN = 1.5
#: Segments (between recorded ticks) per dash of a dashed trail.
DASH = 3
_SHIFT = 4  # OpenCV sub-pixel bits: coordinates are drawn to 1/16 px
_FONT = cv2.FONT_HERSHEY_SIMPLEX
RGB = tuple[int, int, int]  # a colour, 0..255 per channel
_LIMIT = 1e5  # px: coordinates are clamped here, far outside any image, to stay within int32 once shifted


def _fixed(pixels: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) as OpenCV's fixed-point int32 points."""
    return np.round(np.clip(pixels, -_LIMIT, _LIMIT) * (1 << _SHIFT)).astype(np.int32)


def _runs(valid: np.ndarray) -> list[slice]:
    """Slices of the consecutive True stretches of a boolean mask (N,)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[False], valid, [False]]).astype(np.int8)))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _ground(xy: np.ndarray) -> np.ndarray:
    """Planar points (N, 2) in m as world points (N, 3) on the ground."""
    return np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)


def draw_path(
    frame: np.ndarray, camera: Camera, points: np.ndarray, color: RGB, thickness: int, dashed: bool = False
) -> None:
    """A polyline through world points (N, 3), broken where points are behind the camera; `dashed`
    draws `DASH` segments, skips as many, and so on."""
    pixels, valid = camera.project(points)
    for run in _runs(valid):
        fixed = _fixed(pixels[run])
        if dashed:
            block = 2 * DASH
            lines = list(fixed[: len(fixed) // block * block].reshape(-1, block, 2)[:, : DASH + 1])
        else:
            lines = [fixed]
        if lines:
            cv2.polylines(frame, lines, False, color, thickness, cv2.LINE_AA, _SHIFT)


def draw_text(frame: np.ndarray, text: str, origin, scale: float, color: RGB, outline: bool = True) -> None:
    """`text` with its baseline starting at pixel `origin`, optionally outlined in black for contrast."""
    x, y = int(round(origin[0])), int(round(origin[1]))
    thickness = max(1, round(scale * 2))
    if outline:
        cv2.putText(frame, text, (x, y), _FONT, scale, (0, 0, 0), thickness + 2, cv2.LINE_AA)
    cv2.putText(frame, text, (x, y), _FONT, scale, color, thickness, cv2.LINE_AA)


@dataclass(frozen=True)
class _Robot:
    """One robot's drawable record; positions on the ground (ticks, 3), m."""

    record: RobotTrace
    color: RGB
    reference: np.ndarray
    truth: np.ndarray
    believed: np.ndarray | None
    covariance: np.ndarray | None  # (ticks, 3): P_xx, P_xy, P_yy in m^2
    position_error: np.ndarray  # (ticks,), m

    def trail(self, points: np.ndarray, t: float, x: str, y: str) -> np.ndarray:
        """Recorded points up to time t (s) and the interpolated point at t."""
        k = last_tick(self.record["t"], t)
        now = _ground(position_at(self.record, t, x, y)[None, :])
        return np.concatenate([points[: k + 1], now])


@dataclass(frozen=True)
class _Event:
    t: float
    point: np.ndarray  # (1, 3), m
    label: str
    color: RGB


class Overlay:
    """Draws a Trace's paths, trails, events, HUD and (if `inset`) strip chart onto frames of one size."""

    def __init__(self, trace: Trace, width: int, height: int, inset: bool = False):
        self.width, self.height = width, height
        self.thickness = max(1, round(height / 160))
        self.text_scale = max(0.3, height / 800)
        colors = [tuple(int(round(255 * c)) for c in rgb) for rgb in robot_colors(trace)]
        self.robots = [
            _robot(record, color, has_estimator(spec))
            for record, color, spec in zip(trace.robots, colors, robot_specs(trace), strict=True)
        ]
        self.events = [e for e in (_event(event, trace, colors) for event in trace.events) if e is not None]
        self.chart = (
            StripChart(
                self.robots, float(trace.scenario["duration"]), round(0.36 * width), round(0.30 * height)
            )
            if inset
            else None
        )

    def draw(self, frame: np.ndarray, camera: Camera, t: float) -> None:
        """Draw everything for simulated time t (s) onto `frame` (height, width, 3) RGB uint8, in place."""
        thin, thick = max(1, self.thickness // 2), self.thickness
        for robot in self.robots:
            draw_path(frame, camera, robot.reference, robot.color, thin)
        for robot in self.robots:
            draw_path(frame, camera, robot.trail(robot.truth, t, "x", "y"), robot.color, thick)
            if robot.believed is not None:
                dark = tuple(c // 2 for c in robot.color)
                draw_path(frame, camera, robot.trail(robot.believed, t, "x_est", "y_est"), dark, thick, True)
            if robot.covariance is not None:
                self._draw_ellipse(frame, camera, robot, t)
        labels: list[np.ndarray] = []
        for event in self.events:
            if event.t <= t < event.t + EVENT_SHOWN:
                self._draw_event(frame, camera, event, labels)
        self._draw_hud(frame, t)
        if self.chart is not None:
            self.chart.draw(frame, t)

    def _draw_ellipse(self, frame: np.ndarray, camera: Camera, robot: _Robot, t: float) -> None:
        p_xx, p_xy, p_yy = robot.covariance[last_tick(robot.record["t"], t)]
        outline = covariance_ellipse(position_at(robot.record, t, "x_est", "y_est"), p_xx, p_xy, p_yy)
        if outline is None:
            return
        pixels, valid = camera.project(_ground(outline))
        if valid.all():
            cv2.polylines(frame, [_fixed(pixels)], True, robot.color, self.thickness, cv2.LINE_AA, _SHIFT)

    def _draw_event(self, frame: np.ndarray, camera: Camera, event: _Event, labels: list[np.ndarray]) -> None:
        """A ring at the event's point and its label beside it, below any label already too close."""
        pixels, valid = camera.project(event.point)
        if not valid[0]:
            return
        radius = (4 * self.thickness + 4) << _SHIFT
        centre = tuple(int(c) for c in _fixed(pixels)[0])
        cv2.circle(frame, centre, radius, event.color, self.thickness, cv2.LINE_AA, _SHIFT)
        offset, line = 5 * self.thickness + 6, 30 * self.text_scale
        where = pixels[0] + (offset, -offset)
        while any(np.abs(where - other).max() < line for other in labels):
            where = where + (0.0, line)
        labels.append(where)
        draw_text(frame, event.label, where, self.text_scale, (255, 255, 255))

    def _draw_hud(self, frame: np.ndarray, t: float) -> None:
        """Simulated time, then one line per robot (a swatch of its colour, g, position error), top left."""
        scale = self.text_scale
        line = int(round(30 * scale))
        lines = [f"t = {t:6.2f} s"]
        for robot in self.robots:
            k = last_tick(robot.record["t"], t)
            g, error = robot.record["g"][k], robot.position_error[k]
            lines.append(f"{robot.record.name}: g {g:6.2f}  e {100 * error:6.2f} cm")
        thickness = max(1, round(scale * 2))
        width = max(cv2.getTextSize(text, _FONT, scale, thickness)[0][0] for text in lines)
        indent = line // 2
        box = frame[: min(self.height, line * len(lines) + indent), : min(self.width, width + 2 * line)]
        np.right_shift(box, 1, out=box)  # darken to half
        draw_text(frame, lines[0], (indent, line), scale, (255, 255, 255), outline=False)
        for i, (text, robot) in enumerate(zip(lines[1:], self.robots, strict=True), start=2):
            swatch = (indent, line * i - line // 2, indent + line // 2, line * i)
            cv2.rectangle(frame, swatch[:2], swatch[2:], robot.color, cv2.FILLED)
            draw_text(frame, text, (indent + line, line * i), scale, (255, 255, 255), outline=False)


def _robot(record: RobotTrace, color: RGB, estimated: bool) -> _Robot:
    return _Robot(
        record=record,
        color=color,
        reference=_ground(np.stack([record["x_ref"], record["y_ref"]], axis=1)),
        truth=_ground(np.stack([record["x"], record["y"]], axis=1)),
        believed=_ground(np.stack([record["x_est"], record["y_est"]], axis=1)) if estimated else None,
        covariance=covariance_columns(record) if estimated else None,
        position_error=tracking_errors(record)["position"],
    )


def _event(event: dict, trace: Trace, colors: list[RGB]) -> _Event | None:
    """Where and how an event is drawn: at its point, else where its robot was; None if neither is known.

    Events of a robot take its colour; others are white."""
    names = [robot.name for robot in trace.robots]
    index = names.index(event["robot"]) if event.get("robot") in names else None
    if event.get("x") is not None and event.get("y") is not None:
        xy = np.array([event["x"], event["y"]], dtype=float)
    elif index is not None:
        xy = position_at(trace.robots[index], float(event["t"]))
    else:
        return None
    color = colors[index] if index is not None else (255, 255, 255)
    label = str(event.get("label") or event.get("kind", "event"))
    return _Event(float(event["t"]), _ground(xy[None, :]), label, color)


class StripChart:
    """Position error (m, top) and g (bottom) of every robot against time, bottom right of the frame.

    Both panels are drawn once for the whole run; each frame shows them up to the current time.
    """

    def __init__(self, robots: list[_Robot], duration: float, width: int, height: int):
        self.width, self.height, self.duration = width, height, duration
        self._empty = np.full((height, width, 3), 24, np.uint8)
        panel = height // 2
        scale = max(0.25, height / 300)
        series = [
            ("e (m)", [robot.position_error for robot in robots]),
            ("g", [robot.record["g"] for robot in robots]),
        ]
        curves = []
        for row, (name, values) in enumerate(series):
            top = row * panel
            peak = max([float(np.nanmax(v)) for v in values if np.isfinite(v).any()] + [1e-9])
            cv2.line(self._empty, (0, top + panel - 1), (width - 1, top + panel - 1), (90, 90, 90), 1)
            draw_text(
                self._empty, f"{name} 0..{peak:.3g}", (3, top + int(14 * scale) + 2), scale, (200, 200, 200)
            )
            for robot, v in zip(robots, values, strict=True):
                x = robot.record["t"] / duration * (width - 1)
                y = top + (panel - 2) - np.clip(v / peak, 0.0, 1.0) * (panel - 4)
                ok = np.isfinite(y)
                curves.append((np.stack([x[ok], y[ok]], axis=1), robot.color))
        self._full = self._empty.copy()
        for points, color in curves:
            cv2.polylines(self._full, [_fixed(points)], False, color, 1, cv2.LINE_AA, _SHIFT)

    def draw(self, frame: np.ndarray, t: float) -> None:
        """Paste the chart, revealed up to time t (s), into the bottom-right corner of `frame`."""
        h, w = frame.shape[:2]
        margin = max(2, h // 60)
        y0, x0 = h - self.height - margin, w - self.width - margin
        region = frame[y0 : y0 + self.height, x0 : x0 + self.width]
        cursor = int(round(min(max(t / self.duration, 0.0), 1.0) * (self.width - 1)))
        region[:] = self._empty
        region[:, : cursor + 1] = self._full[:, : cursor + 1]
        region[:, cursor] = (255, 255, 255)
