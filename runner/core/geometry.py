"""Planar geometry shared by every layer: the Pose value type and angle wrapping."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    import numpy as np

Angle = TypeVar("Angle", float, "np.ndarray")


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose: x, y in m, theta in rad."""

    x: float
    y: float
    theta: float


def wrap_angle(angle: Angle) -> Angle:
    """Wrap an angle in rad (float or numpy array) to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
