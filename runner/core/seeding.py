"""Random streams: one Generator per robot and subsystem, all from the scenario seed.

Streams are keyed by the robot's name and the subsystem's name (not by position), so adding,
removing or reordering robots or sensors changes no other stream.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, robot: str, subsystem: str) -> np.random.Generator:
    """The Generator of `subsystem` (e.g. "encoders") on robot `robot` for scenario seed `seed`."""
    key = (zlib.crc32(robot.encode()), zlib.crc32(subsystem.encode()))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
