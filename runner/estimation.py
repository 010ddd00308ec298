"""Estimators: what turns a tick's measurements into the pose the controller believes.

Every estimator has `update(measurements) -> Pose`; the engine calls it once per control tick with
the sensor readings that arrived since the previous tick, and the controller acts on what it
returns. An estimator kind is a config class (its `type:` and options) registered with its builder.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from runner.control import Pose
from runner.drive import DriveGeometry
from runner.odometry import dead_reckoning_step
from runner.schema_base import Strict
from runner.sensors import EncoderReading, SensorsConfig


@dataclass(frozen=True, slots=True)
class Measurements:
    """A control tick's inputs to an estimator: time (s), ground truth, the readings since the last tick."""

    t: float
    truth: Pose
    readings: list = field(default_factory=list)


class TruthConfig(Strict):
    """Believe the simulator's ground truth (perfect sensing)."""

    type: Literal["truth"] = "truth"


class OdometryConfig(Strict):
    """Dead reckoning from the wheel encoders with the nominal (possibly miscalibrated) model."""

    type: Literal["odometry"] = "odometry"


class TruthEstimator:
    """The perfect-sensing baseline."""

    covariance = None

    def update(self, measurements: Measurements) -> Pose:
        return measurements.truth


class OdometryEstimator:
    """Integrates encoder counts with the nominal wheel radius and the odometry model's track width."""

    covariance = None

    def __init__(self, initial: Pose, wheel_radius: float, track_width: float, ticks_per_rev: int):
        self.pose = initial
        self.metres_per_tick = 2.0 * math.pi * wheel_radius / ticks_per_rev
        self.track_width = track_width
        self.last_counts: tuple[int, int] | None = None

    def update(self, measurements: Measurements) -> Pose:
        for reading in measurements.readings:
            if isinstance(reading, EncoderReading):
                if self.last_counts is not None:
                    d_left = (reading.left - self.last_counts[0]) * self.metres_per_tick
                    d_right = (reading.right - self.last_counts[1]) * self.metres_per_tick
                    self.pose = dead_reckoning_step(self.pose, d_left, d_right, self.track_width)
                self.last_counts = (reading.left, reading.right)
        return self.pose


Builder = Callable[..., object]
ESTIMATORS: dict[str, tuple[type[Strict], Builder]] = {}


def register_estimator(config_class: type[Strict], builder: Builder) -> None:
    """Make an estimator kind available under its config's `type:` name (refuses duplicates)."""
    name = config_class.model_fields["type"].default
    if name in ESTIMATORS:
        raise ValueError(f"estimator type {name!r} is registered twice")
    ESTIMATORS[name] = (config_class, builder)


def odometry_track_width(geometry: DriveGeometry, sensors: SensorsConfig) -> float:
    """The track width the odometry model uses: the URDF's, off by the configured relative error."""
    return geometry.track_width * (1.0 + sensors.encoders.track_width_error)


def build_estimator(config: Strict, initial: Pose, geometry: DriveGeometry, sensors: SensorsConfig):
    """The estimator for `config`, starting from the known initial pose."""
    return ESTIMATORS[config.type][1](config, initial, geometry, sensors)


register_estimator(TruthConfig, lambda config, initial, geometry, sensors: TruthEstimator())
register_estimator(
    OdometryConfig,
    lambda config, initial, geometry, sensors: OdometryEstimator(
        initial,
        geometry.wheel_radius,
        odometry_track_width(geometry, sensors),
        sensors.encoders.ticks_per_rev,
    ),
)

#: A 3 x 3 NaN covariance, recorded for estimators that do not have one.
NO_COVARIANCE = np.full((3, 3), np.nan)
