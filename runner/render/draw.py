"""Drawing primitives on RGB frames (height, width, 3) uint8, in world or pixel coordinates.

World points are projected with the frame's own Camera; lines are anti-aliased and placed to 1/16 px.
"""

from __future__ import annotations

import cv2
import numpy as np

from runner.render.camera import Camera

RGB = tuple[int, int, int]
SHIFT = 4  # OpenCV sub-pixel bits
_LIMIT = 1e5  # px: coordinates are clamped here to stay within int32 once shifted


def fixed(pixels: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) as OpenCV's fixed-point int32 points."""
    return np.round(np.clip(pixels, -_LIMIT, _LIMIT) * (1 << SHIFT)).astype(np.int32)


def ground(xy) -> np.ndarray:
    """Planar points (N, 2) in m as world points (N, 3) on the ground."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)


def runs(valid: np.ndarray) -> list[slice]:
    """Slices of the consecutive True stretches of a boolean mask (N,)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[False], valid, [False]]).astype(np.int8)))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def dashes(pixels: np.ndarray, on: float, off: float, phase: float = 0.0) -> list[np.ndarray]:
    """A pixel polyline (N, 2) cut into dashes `on` px long with `off` px gaps, the pattern starting
    `phase` px before the first point (so a polyline cut in pieces dashes as the whole would)."""
    if len(pixels) < 2:
        return []
    length = phase + np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pixels, axis=0), axis=1))])
    period = on + off
    first, last = np.floor(length[0] / period), np.ceil(length[-1] / period)
    starts = np.arange(first, last + 1) * period
    bounds = np.concatenate([starts, starts + on])
    bounds = bounds[(bounds > length[0]) & (bounds < length[-1])]
    s = np.sort(np.concatenate([length, bounds]))
    points = np.stack([np.interp(s, length, pixels[:, 0]), np.interp(s, length, pixels[:, 1])], axis=1)
    middle = (s[:-1] + s[1:]) / 2.0
    inside = np.mod(middle, period) < on  # segment i (points i, i+1) lies in a dash
    pieces = []
    for run in runs(inside):
        pieces.append(points[run.start : run.stop + 1])
    return pieces


def polyline(
    frame: np.ndarray,
    camera: Camera,
    points: np.ndarray,
    color: RGB,
    thickness: int,
    dash: tuple[float, float] | None = None,
    closed: bool = False,
) -> None:
    """A polyline through world points (N, 3), broken where they are behind the camera; `dash`
    (on, off) in px makes it dashed."""
    pixels, valid = camera.project(points)
    if closed and valid.all():
        pixels = np.concatenate([pixels, pixels[:1]])
        valid = np.ones(len(pixels), bool)
    pieces = []
    for run in runs(valid):
        pieces += dashes(pixels[run], *dash) if dash else [pixels[run]]
    lines = [fixed(p) for p in pieces if len(p) >= 2]
    if lines:
        cv2.polylines(frame, lines, False, color, thickness, cv2.LINE_AA, SHIFT)


def fill(frame: np.ndarray, polygon_px: np.ndarray, color: RGB, opacity: float) -> None:
    """Blend a filled polygon (N, 2) px into `frame` at `opacity` 0..1."""
    fill_all(frame, [polygon_px], color, opacity)


def fill_all(frame: np.ndarray, polygons: list[np.ndarray], color: RGB, opacity: float) -> None:
    """Blend filled polygons (each (N, 2) px) into `frame` at `opacity` 0..1, in one pass: where they
    overlap, once."""
    if not polygons:
        return
    every = np.concatenate(polygons)
    x0, y0 = np.maximum(np.floor(every.min(axis=0)).astype(int) - 1, 0)
    x1, y1 = np.ceil(every.max(axis=0)).astype(int) + 2
    x1, y1 = min(x1, frame.shape[1]), min(y1, frame.shape[0])
    if x0 >= x1 or y0 >= y1:
        return
    mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
    points = np.split(fixed(every - (x0, y0)), np.cumsum([len(p) for p in polygons[:-1]]))
    for polygon in points:  # one by one: fillPoly given several would leave their overlap as a hole
        cv2.fillPoly(mask, [polygon], 255, cv2.LINE_AA, SHIFT)
    touched = np.nonzero(mask)  # blend only there: polygons spread over the frame cover little of it
    alpha = mask[touched][:, None].astype(np.float32) * np.float32(opacity / 255.0)
    region = frame[y0:y1, x0:x1]
    blended = region[touched] * (1.0 - alpha) + np.asarray(color, np.float32) * alpha + 0.5
    region[touched] = blended.astype(np.uint8)


def arrow(frame: np.ndarray, tail, head, color: RGB, thickness: int) -> None:
    """An arrow from pixel `tail` to pixel `head`, with a dark outline so it reads on any colour."""
    tail, head = np.asarray(tail, float), np.asarray(head, float)
    length = float(np.linalg.norm(head - tail))
    if length < 1.0:
        return
    tip = min(0.45, 4.0 * thickness / length + 0.15)
    for colour, width in (((30, 30, 30), thickness + 2), (color, thickness)):
        a, b = (tuple(int(c) for c in fixed(p[None])[0]) for p in (tail, head))
        cv2.arrowedLine(frame, a, b, colour, width, cv2.LINE_AA, SHIFT, tip)
