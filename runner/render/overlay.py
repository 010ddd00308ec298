"""What is drawn over the floor of each frame, projected with the frame's own Camera.

Under the robots (`draw_under`, over the trails of `runner.render.trails`): the light fill of each
95 % ellipse around the believed position and the reference paths in a contrasting thin dark-on-white
dashed line (a stretch that retraces the path drawn once, so it stays dashed). Above the robots
(`draw_over`), so a robot never hides them: each ellipse's outline (a minimum drawn size), a marker
of the current reference point in the robot's colour, ringed, and a chevron at the believed pose,
outlined in white; then arrows of the forces and pushes acting, with their magnitude, and event
labels for `EVENT_SHOWN` s.

Frames are RGB, shape (height, width, 3), uint8, drawn on in place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from runner.render.camera import Camera
from runner.render.disturb import ARROWS, Action
from runner.render.draw import RGB, SHIFT, arrow, dashes, fill, fixed, ground, polyline, runs
from runner.render.text import Text
from runner.render.timeline import Timeline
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

#: How long an event's label stays on screen, s of simulated time.
EVENT_SHOWN = 1.5
#: Reference paths closer than this (m, median) to another robot's count as shared.
SHARED_PATH = 0.05
#: The least distance (m) within which a path counts as passing where it has been before.
RETRACE_TOLERANCE = 0.005
#: Points of each reference path compared when looking for shared paths (at most).
SAMPLES = 200
#: Arrow length per unit of force (m/N) and of impulse (m/(N s)), and its bounds, m.
ARROW_SCALE = {"force": 0.03, "push": 0.1}
ARROW_LENGTH = (0.25, 0.8)
REFERENCE_DARK, REFERENCE_LIGHT = (35, 35, 35), (255, 255, 255)
#: A robot less than this many reference markers across on screen gets its marker as a ring round it.
HOLLOW_BELOW = 3.0
INK = (30, 30, 30)


@dataclass(frozen=True)
class Painted:
    """One robot as drawn: its record, colour, ground points per tick (ticks, 3) m, and styles."""

    record: RobotTrace
    color: RGB
    reference: np.ndarray
    truth: np.ndarray
    believed: np.ndarray | None
    covariance: np.ndarray | None  # (ticks, 3): P_xx, P_xy, P_yy in m^2
    position_error: np.ndarray  # (ticks,), m
    sharing: int  # its place among the robots sharing its reference path (0: the first, or alone)
    draws_reference: bool  # False when an earlier robot already drew the same path
    retraced: np.ndarray  # (ticks,) bool: the reference passes where it has been before (a second lap)

    @property
    def dark(self) -> RGB:
        return tuple(int(c * 0.55) for c in self.color)  # type: ignore[return-value]  # three channels


def painted_robots(trace: Trace) -> list[Painted]:
    """The robots of `trace` as drawn."""
    colors = [tuple(int(round(255 * c)) for c in rgb) for rgb in robot_colors(trace)]
    references = [np.stack([r["x_ref"], r["y_ref"]], axis=1) for r in trace.robots]
    groups = _shared(references)
    robots = []
    for i, (record, spec) in enumerate(zip(trace.robots, robot_specs(trace), strict=True)):
        group = groups[i]
        estimated = has_estimator(spec)
        robots.append(
            Painted(
                record=record,
                color=colors[i],  # type: ignore[arg-type]  # three channels
                reference=ground(references[i]),
                truth=ground(np.stack([record["x"], record["y"]], axis=1)),
                believed=ground(np.stack([record["x_est"], record["y_est"]], axis=1)) if estimated else None,
                covariance=covariance_columns(record) if estimated else None,
                position_error=tracking_errors(record)["position"],
                sharing=group.index(i),
                draws_reference=group[0] == i,
                retraced=retraced(references[i]),
            )
        )
    return robots


def retraced(points: np.ndarray) -> np.ndarray:
    """Which points (N, 2) m of a path lie on its own earlier part (within about a sample spacing of
    a point at least ten spacings back along it): a lap driven again. Drawn once, a repeated path's
    dashes stay dashes; drawn twice, two patterns out of step would fill each other's gaps."""
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    tolerance = max(RETRACE_TOLERANCE, float(np.median(steps)) if len(steps) else 0.0)
    length = np.concatenate([[0.0], np.cumsum(steps)])
    found = np.zeros(len(points), bool)
    for start in range(0, len(points), 512):
        block = slice(start, start + 512)
        near = ((points[block, None, :] - points[None, :, :]) ** 2).sum(axis=2) <= tolerance**2
        earlier = length[None, :] < length[block, None] - 10.0 * tolerance
        found[block] = (near & earlier).any(axis=1)
    return found


def _shared(references: list[np.ndarray]) -> list[list[int]]:
    """For each robot, the robots (indices, in order) whose reference path is the same as its own."""
    n = len(references)
    same = np.eye(n, dtype=bool)
    lows = [r.min(axis=0) - SHARED_PATH if len(r) else np.full(2, np.inf) for r in references]
    highs = [r.max(axis=0) + SHARED_PATH if len(r) else np.full(2, -np.inf) for r in references]
    for i in range(n):
        for j in range(i + 1, n):
            if (lows[i] > highs[j]).any() or (lows[j] > highs[i]).any():
                continue  # apart by more than SHARED_PATH everywhere: not the same path
            a, b = (r[:: max(1, len(r) // SAMPLES)] for r in (references[i], references[j]))
            gap = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
            same[i, j] = same[j, i] = bool(np.median(gap) < SHARED_PATH)
    return [list(np.flatnonzero(same[i])) for i in range(n)]


class Overlay:
    """Draws a Trace's world-space overlays onto frames of one size."""

    def __init__(self, trace: Trace, actions: list[Action], text: Text, thickness: int):
        self.text, self.thickness = text, thickness
        self.robots = painted_robots(trace)
        self.timeline = Timeline([robot.record for robot in self.robots])
        self._reference_camera: Camera | None = None
        self._reference_lines: tuple = ()
        self.arrows = [a for a in actions if a.kind in ARROWS and a.vector is not None]
        self.events = [  # an arrow labels the start of a force or push itself
            e
            for e in trace.events
            if e.get("x") is not None
            and e.get("y") is not None
            and not (e.get("kind") in ARROWS and e.get("phase", "start") == "start")
        ]

    def draw_under(self, frame: np.ndarray, camera: Camera, t: float) -> None:
        """Ellipse fills and reference paths for simulated time t (s): what robots may cover."""
        for robot in self.robots:
            if robot.covariance is not None:
                self._ellipse(frame, camera, robot, t, outline=False)
        self._references(frame, camera)

    def _references(self, frame: np.ndarray, camera: Camera) -> None:
        """Each reference path once: thin white, dark dashes over it (kept for a camera that stays)."""
        if self._reference_camera is not camera:
            thin = max(1, self.thickness // 2)
            dash = (5.0 * self.thickness, 4.0 * self.thickness)
            lines, pieces = [], []
            for robot in self.robots:
                if robot.draws_reference:
                    pixels, valid = camera.project(robot.reference)
                    for run in runs(valid & ~robot.retraced):
                        lines.append(fixed(pixels[run]))
                        pieces += [fixed(p) for p in dashes(pixels[run], *dash) if len(p) >= 2]
            self._reference_camera, self._reference_lines = camera, (thin, lines, pieces)
        thin, lines, pieces = self._reference_lines
        if lines:
            cv2.polylines(frame, lines, False, REFERENCE_LIGHT, thin, cv2.LINE_AA, SHIFT)
        if pieces:
            cv2.polylines(frame, pieces, False, REFERENCE_DARK, thin, cv2.LINE_AA, SHIFT)

    def draw_over(
        self, frame: np.ndarray, camera: Camera, t: float, sizes: list[float] | None = None
    ) -> None:
        """Ellipse outlines, markers, force and push arrows and fresh event labels at simulated time
        t (s): over the robots. `sizes`: each robot's size on screen (px), where known: the
        reference marker of a robot under HOLLOW_BELOW markers across is a ring round its body."""
        for robot in self.robots:
            if robot.covariance is not None:
                self._ellipse(frame, camera, robot, t, outline=True)
        references, valid = camera.project(ground(self.timeline.at(t, ("x_ref", "y_ref"))))
        believed = self.timeline.at(t, ("x_est", "y_est", "theta_est"))
        sizes = sizes if sizes is not None else [math.inf] * len(self.robots)
        for robot, reference, seen, pose, size in zip(
            self.robots, references, valid, believed, sizes, strict=True
        ):
            if seen:
                self._reference_point(frame, reference, robot, size)
            if robot.believed is not None:
                self._believed_pose(frame, camera, robot, pose)
        for action in self.arrows:
            if action.acts(t):
                self._arrow(frame, camera, action, t)
        placed: list[np.ndarray] = []
        for event in self.events:
            if float(event["t"]) <= t < float(event["t"]) + EVENT_SHOWN:
                self._label(frame, camera, event, placed)

    def _ellipse(self, frame: np.ndarray, camera: Camera, robot: Painted, t: float, outline: bool) -> None:
        """The 95 % position ellipse at time t: its light fill, or its outline (white under dark)."""
        assert robot.covariance is not None  # drawn only for a robot with one
        p_xx, p_xy, p_yy = robot.covariance[last_tick(robot.record["t"], t)]
        centre = position_at(robot.record, t, "x_est", "y_est")
        points = covariance_ellipse(centre, p_xx, p_xy, p_yy)
        if points is None:
            return
        pixels, valid = camera.project(ground(points))
        (middle,), _ = camera.project(ground(centre))
        if not valid.all():
            return
        smallest = 3.0 * self.thickness  # px: the least semi-axis drawn
        radius = np.linalg.norm(pixels - middle, axis=1)
        if radius.min() < smallest:  # grow it to the least size; a sliver becomes a disc
            grown = (pixels - middle) * (smallest / max(radius.min(), 1e-6))
            if np.linalg.norm(grown, axis=1).max() > 40 * smallest:
                angle = np.linspace(0.0, 2.0 * np.pi, 32, endpoint=False)
                grown = smallest * np.stack([np.cos(angle), np.sin(angle)], axis=1)
            pixels = middle + grown
        if not outline:
            fill(frame, pixels, robot.color, 0.18)
            return
        for colour, width in ((REFERENCE_LIGHT, 3), (robot.dark, 1)):
            cv2.polylines(frame, [fixed(pixels)], True, colour, width, cv2.LINE_AA, SHIFT)

    def _reference_point(self, frame: np.ndarray, pixel: np.ndarray, robot: Painted, size: float) -> None:
        """A dot in the robot's colour, ringed white and dark, at the `pixel` of its reference now; for
        a robot `size` px across that such a dot would mostly hide, a ring in its colour on white just
        round the robot, so a robot on its reference shows inside it."""
        centre, r = tuple(int(c) for c in fixed(pixel[None])[0]), self.thickness + 0.5
        if size < HOLLOW_BELOW * 2.0 * (r + 2.5):
            ring = int((max(size / 2.0, r + 2.5) + 2.0) * (1 << SHIFT))
            for colour, width in ((REFERENCE_LIGHT, 3), (robot.color, 1)):
                cv2.circle(frame, centre, ring, colour, width, cv2.LINE_AA, SHIFT)
            return
        for colour, radius in ((REFERENCE_DARK, r + 2.5), (REFERENCE_LIGHT, r + 1.5), (robot.color, r)):
            cv2.circle(frame, centre, int(radius * (1 << SHIFT)), colour, cv2.FILLED, cv2.LINE_AA, SHIFT)

    def _believed_pose(self, frame: np.ndarray, camera: Camera, robot: Painted, pose: np.ndarray) -> None:
        """A chevron (open arrowhead) at the believed `pose` (x, y, theta), pointing along its heading."""
        x, y, theta = pose
        along, across = np.array([np.cos(theta), np.sin(theta)]), np.array([-np.sin(theta), np.cos(theta)])
        size = 0.12  # m
        tip = np.array([x, y]) + along * size
        points = ground(
            np.stack(
                [tip - along * size * 1.6 + across * size, tip, tip - along * size * 1.6 - across * size]
            )
        )
        for colour, width in ((REFERENCE_LIGHT, self.thickness + 2), (robot.dark, self.thickness)):
            polyline(frame, camera, points, colour, width)

    def _arrow(self, frame: np.ndarray, camera: Camera, action: Action, t: float) -> None:
        """An arrow pointing at the robot along the force (impulse), its length growing with magnitude."""
        robot = self.robots[action.robot]
        vector = np.asarray(action.vector)
        magnitude = float(np.linalg.norm(vector))
        if magnitude == 0.0:
            return
        direction = vector / magnitude
        length = float(np.clip(magnitude * ARROW_SCALE[action.kind], *ARROW_LENGTH))
        at = position_at(robot.record, t)
        head, tail = at - direction * 0.2, at - direction * (0.2 + length)
        (head_px, tail_px), valid = camera.project(ground(np.stack([head, tail])))
        if not valid.all():
            return
        arrow(frame, tail_px, head_px, (225, 40, 40), max(2, self.thickness))
        unit = ARROWS[action.kind][1]
        label = f"{action.kind} {magnitude:.3g} {unit}"
        w = self.text.width(label)
        where = tail_px - (w / 2, self.text.line / 2) - direction * np.array([1, -1]) * self.text.line * 0.6
        where[0] = min(max(2.0, where[0]), frame.shape[1] - w - 2.0)  # whole inside the frame
        self.text.draw(frame, label, where, (255, 255, 255), INK)

    def _label(self, frame: np.ndarray, camera: Camera, event: dict, placed: list[np.ndarray]) -> None:
        """The event's label beside its point, moved down below any label already there."""
        (pixel,), valid = camera.project(ground([float(event["x"]), float(event["y"])]))
        if not valid[0]:
            return
        where = pixel + (8.0, -self.text.line - 4.0)
        while any(np.abs(where - other).max() < self.text.line for other in placed):
            where = where + (0.0, self.text.line)
        placed.append(where)
        label = str(event.get("label") or event.get("kind", "event"))
        where[0] = min(max(2.0, where[0]), frame.shape[1] - self.text.width(label) - 2.0)
        self.text.draw(frame, label, where, (255, 255, 255), INK)
        cv2.circle(
            frame, tuple(int(c) for c in fixed(pixel[None])[0]), 3 << SHIFT, INK, 1, cv2.LINE_AA, SHIFT
        )
