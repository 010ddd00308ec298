"""Small planar-geometry helpers shared by the pure core."""

from __future__ import annotations

import math


def wrap_angle(angle):
    """Wrap an angle in rad (float or numpy array) to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
