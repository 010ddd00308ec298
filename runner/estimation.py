"""Estimators: what turns a tick's measurements into the pose the controller believes.

Every estimator has `update(measurements) -> Pose`; the engine calls it once per control tick and
the controller acts on what it returns, so odometry or an EKF replace ground truth without the
controller knowing.
"""

from __future__ import annotations

from dataclasses import dataclass

from runner.control import Pose


@dataclass(frozen=True, slots=True)
class Measurements:
    """What the robot's sensors give at one control tick (ground truth stands in for them here)."""

    t: float
    truth: Pose


class TruthEstimator:
    """Believes the simulator's ground truth: the perfect-sensing baseline."""

    def update(self, measurements: Measurements) -> Pose:
        return measurements.truth
