"""Differential-drive kinematics (eqs 1-3) and the wheel-speed limit."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class DriveGeometry:
    """What the control side knows of a robot, as read from its URDF.

    wheel_radius and track_width in m, max_wheel_speed (the wheel-speed limit) in rad/s.
    """

    wheel_radius: float
    track_width: float
    max_wheel_speed: float


def wheel_speeds(v: float, w: float, geometry: DriveGeometry) -> tuple[float, float]:
    """Wheel angular speeds (left, right) in rad/s for body speeds v (m/s), w (rad/s), eqs 2-3.

    When either wheel would exceed the limit both are scaled by the same factor: the robot slows
    down but keeps the commanded curvature, as diff-drive motor firmware does.
    """
    half_track = 0.5 * geometry.track_width
    left = (v - w * half_track) / geometry.wheel_radius  # eq 3
    right = (v + w * half_track) / geometry.wheel_radius  # eq 2
    limit = geometry.max_wheel_speed
    peak = max(abs(left), abs(right))
    if peak > limit:
        scale = limit / peak  # (peak * scale) may round one ulp above the limit: clamp it back
        left, right = (max(-limit, min(limit, speed * scale)) for speed in (left, right))
    return left, right
