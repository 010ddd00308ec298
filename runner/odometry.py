"""Dead reckoning: the unicycle model (eq 1) integrated over one pair of wheel travel increments."""

from __future__ import annotations

import math

from runner.control import Pose
from runner.geometry import wrap_angle


def dead_reckoning_step(pose: Pose, d_left: float, d_right: float, track_width: float) -> Pose:
    """Advance `pose` by wheel rim travels d_left, d_right (m): eqs 2-3 inverted, eq 1 at the midpoint.

    The robot moves ds = (d_left + d_right) / 2 along the heading at the middle of the interval and
    turns by dtheta = (d_right - d_left) / track_width.
    """
    ds = 0.5 * (d_left + d_right)
    dtheta = (d_right - d_left) / track_width
    mid = pose.theta + 0.5 * dtheta
    return Pose(pose.x + ds * math.cos(mid), pose.y + ds * math.sin(mid), wrap_angle(pose.theta + dtheta))
