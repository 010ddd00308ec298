"""The built-in estimators: what turns a tick's measurements into the pose the controller believes.

Each is an estimator plug-in (runner.core.plugins.Estimator): built from its parameters and an
EstimatorContext, `update(measurements) -> Pose` once per control tick with the sensor readings
that arrived since the previous tick; the controller acts on what it returns.
"""

from __future__ import annotations

import math

import numpy as np

from runner.core.config import Strict
from runner.core.drive import DriveGeometry
from runner.core.geometry import Pose
from runner.core.plugins import EstimatorContext, Measurements
from runner.core.sensors import EncoderReading, FixReading, GyroReading, SensorsConfig
from runner.estimation.ekf_config import (
    HISTORY_MARGIN,
    EkfConfig,
    EkfNoise,
    count_rounding_std,
    rounded_noise_var,
)
from runner.estimation.ekf_models import dead_reckoning_step


class TruthParams(Strict):
    """Believe the simulator's ground truth (perfect sensing)."""


class OdometryParams(Strict):
    """Dead reckoning from the wheel encoders with the nominal (possibly miscalibrated) model."""


class TruthEstimator:
    """The perfect-sensing baseline (`truth`)."""

    Params = TruthParams
    covariance = None

    def __init__(self, params: TruthParams, context: EstimatorContext) -> None:
        pass

    def update(self, measurements: Measurements) -> Pose:
        return measurements.truth

    def recorded(self) -> dict[str, float]:
        return {}


class OdometryEstimator:
    """Integrates encoder counts with the URDF's wheel radius and the odometry model's track width
    (`odometry`)."""

    Params = OdometryParams
    covariance = None

    def __init__(self, params: OdometryParams, context: EstimatorContext) -> None:
        geometry = context.geometry
        self.pose = context.initial
        self.metres_per_tick = 2.0 * math.pi * geometry.wheel_radius / context.sensors.encoders.ticks_per_rev
        self.track_width = geometry.track_width
        self.last_counts: tuple[int, int] | None = None

    def recorded(self) -> dict[str, float]:
        return {}

    def update(self, measurements: Measurements) -> Pose:
        for reading in measurements.readings:
            if isinstance(reading, EncoderReading):
                if self.last_counts is not None:
                    d_left = (reading.left - self.last_counts[0]) * self.metres_per_tick
                    d_right = (reading.right - self.last_counts[1]) * self.metres_per_tick
                    self.pose = dead_reckoning_step(self.pose, d_left, d_right, self.track_width)
                self.last_counts = (reading.left, reading.right)
        return self.pose


class EkfFusion:
    """The EKF in the estimator slot: encoder counts drive its predict, gyro readings and fixes its updates.

    Readings are taken in time order per kind: every encoder reading first (each a predict), then the
    gyro, then the fixes (a late fix is rolled back to its time by the EKF). A reading timed after the
    last encoder reading waits for the next tick. A gyro faster than the encoders (its rate a whole
    multiple of theirs, see RobotSpec) tiles each encoder interval with several readings: they are
    averaged into one update at the interval's end, the mean rate over that interval, which is what
    the filter's yaw_rate state is. A gyro m times slower spans m readings: the filter's yaw_rate
    then accumulates over its period (`EkfEstimator`'s gyro_period). `sensors` must have their
    rates written out (`SensorsConfig.with_rates`) for that; with a rate left None the gyro is taken
    to be as fast as the encoders. `last_updates` holds this tick's UpdateResults, which `recorded`
    sums up: per tick, the fixes applied (deweighted ones too), rejected by the gate, deweighted and
    stale (older than the history), the mean NIS of the gated fixes (rejected ones too), the gyro
    readings applied and their mean NIS (NaN where there were none).
    """

    Params = EkfConfig

    @staticmethod
    def filter_class() -> type:
        """The filter it runs (imported here: filterpy and scipy load only when an EKF runs)."""
        from runner.estimation.ekf import EkfEstimator

        return EkfEstimator

    def __init__(self, params: EkfConfig, context: EstimatorContext) -> None:
        config, initial, geometry, sensors = params, context.initial, context.geometry, context.sensors
        track_width = geometry.track_width
        if config.history_duration is None:
            latency = sensors.fix.latency if sensors.fix else 0.0
            config = config.model_copy(update={"history_duration": latency + HISTORY_MARGIN})
        gyro_hz = sensors.gyro.rate if sensors.gyro is not None else None
        encoder_hz = sensors.encoders.rate
        slower = gyro_hz is not None and encoder_hz is not None and gyro_hz < encoder_hz
        self.ekf = self.filter_class()(
            config, ekf_noise(geometry, sensors), initial, geometry.wheel_radius, track_width,
            gyro_period=1.0 / gyro_hz if gyro_hz is not None and slower else None,
        )  # fmt: skip
        self.metres_per_tick = 2.0 * math.pi * geometry.wheel_radius / sensors.encoders.ticks_per_rev
        self.last_counts: tuple[int, int] | None = None
        self.waiting: list = []
        self.last_updates: list = []
        self.has_gyro = sensors.gyro is not None
        self.encoder_times: list[float] = []  # ends of the encoder intervals the gyro has not closed
        self.gyro_rates: list[float] = []  # the readings so far of the interval being tiled

    @property
    def covariance(self) -> np.ndarray:
        """Covariance (3, 3) of (x, y, theta): m^2, m rad, rad^2."""
        return self.ekf.covariance[:3, :3]

    def _gyro(self, reading: GyroReading) -> None:
        """Add a gyro reading to its encoder interval; the one at the interval's end applies their mean."""
        self.gyro_rates.append(reading.rate)
        if not any(abs(reading.t - end) <= 1e-9 for end in self.encoder_times):
            return
        rates, self.gyro_rates = self.gyro_rates, []
        self.encoder_times = [end for end in self.encoder_times if end > reading.t + 1e-9]
        self.last_updates.append(self.ekf.update_gyro(reading.t, math.fsum(rates) / len(rates), len(rates)))

    def update(self, measurements: Measurements) -> Pose:
        readings, self.waiting = self.waiting + measurements.readings, []
        for r in (r for r in readings if isinstance(r, EncoderReading)):
            if self.last_counts is not None:
                d_left = (r.left - self.last_counts[0]) * self.metres_per_tick
                d_right = (r.right - self.last_counts[1]) * self.metres_per_tick
                self.ekf.predict(r.t, d_left, d_right)
            self.last_counts = (r.left, r.right)
            if self.has_gyro:
                self.encoder_times.append(r.t)
        self.last_updates = []
        for r in (r for r in readings if isinstance(r, GyroReading | FixReading)):
            measured = r.t if isinstance(r, GyroReading) else r.t_measured
            if measured > self.ekf.t:
                self.waiting.append(r)
            elif isinstance(r, GyroReading):
                self._gyro(r)
            else:
                self.last_updates.append(self.ekf.update_fix(r.t, r.t_measured, r.x, r.y))
        return self.ekf.pose

    def recorded(self) -> dict[str, float]:
        fixes = [u for u in self.last_updates if u.sensor == "fix"]
        gyros = [u for u in self.last_updates if u.sensor == "gyro" and u.applied]
        gated = [u.nis for u in fixes if u.status != "stale"]  # rejected fixes' NIS too
        return {
            "fix_applied": sum(u.applied for u in fixes),
            "fix_rejected": sum(u.status == "rejected" for u in fixes),
            "fix_deweighted": sum(u.status == "deweighted" for u in fixes),
            "fix_stale": sum(u.status == "stale" for u in fixes),
            "fix_nis": np.mean(gated) if gated else np.nan,
            "gyro_applied": sum(u.applied for u in gyros),
            "gyro_nis": np.mean([u.nis for u in gyros]) if gyros else np.nan,
        }


class IekfFusion(EkfFusion):
    """The invariant EKF (`runner.estimation.iekf`) in the estimator slot: the EKF's readings, options
    and recorded values; its pose covariance is its belief's second moment in (x, y, theta)."""

    @staticmethod
    def filter_class() -> type:
        from runner.estimation.iekf import InvariantEkf

        return InvariantEkf

    @property
    def covariance(self) -> np.ndarray:
        """Covariance (3, 3) of (x, y, theta) about the estimate: m^2, m rad, rad^2."""
        return self.ekf.pose_covariance


#: Relative std of a wheel's ground travel about its rim travel per reading, on PyBullet's dry floor:
#: the body's travel differs from the wheels' by 1.6e-5 m (std) per 0.1 s reading of 3.2 cm on
#: circle_drift's circle (5e-4 of it), its heading by 7e-6 rad (issue 13; FACTS.md: < 0.5 mrad in 60 s).
PYBULLET_SLIP_STD = 5e-4


def ekf_noise(geometry: DriveGeometry, sensors: SensorsConfig) -> EkfNoise:
    """The EKF's noise model from the sensor settings (each can be overridden in its config).

    Counts: each cumulative count's error, rounding (q / sqrt 12) and tick noise (rounded to whole
    counts: `rounded_noise_var`), held in the filter's state (a reading's error is the difference of
    two, which does not accumulate); lost ticks:
    Binomial(n, p) of the n ticks a reading spans, variance p (1 - p) q per metre; slip: PyBullet's
    (`PYBULLET_SLIP_STD`). Priors: each wheel's scale factor from the rms of its calibration error
    (mean, per-run spread and the lost-tick share p); the gyro bias and the track width likewise from
    the rms of their mean and spread; walks and white noise from their settings. A gyro's std must
    be > 0: an absent or ideal one gets 1e-6 rad/s.
    """
    enc, gyro, fix = sensors.encoders, sensors.gyro, sensors.fix
    metres_per_tick = 2.0 * math.pi * geometry.wheel_radius / enc.ticks_per_rev
    rounding = count_rounding_std(geometry.wheel_radius, enc.ticks_per_rev)
    p = enc.missed_tick_prob
    return EkfNoise(
        count_std=math.hypot(rounding, math.sqrt(rounded_noise_var(enc.tick_noise)) * metres_per_tick),
        count_step=metres_per_tick,
        wheel_travel_std=0.0,
        wheel_slip_std=PYBULLET_SLIP_STD,
        wheel_loss_var=p * (1.0 - p) * metres_per_tick,
        wheel_scale_std=math.sqrt(max(e * e for e in enc.scale_error) + enc.scale_error_std**2 + p * p),
        wheel_scale_rw=enc.drift,
        track_width_rel_std=math.hypot(enc.track_width_error, enc.track_width_error_std),
        gyro_std=max(1e-6, gyro.noise if gyro else 0.0),
        gyro_bias_std=math.hypot(gyro.bias, gyro.bias_std) if gyro else 0.0,
        gyro_bias_rw=gyro.bias_walk if gyro else 0.0,
        fix_std=max(1e-3, fix.noise if fix else 0.0),
    )


def odometry_track_width(geometry: DriveGeometry, sensors: SensorsConfig) -> float:
    """The track width the odometry model uses: the URDF's, off by the (drawn) relative error."""
    return geometry.track_width * (1.0 + sensors.encoders.track_width_error)
