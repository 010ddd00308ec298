"""Monte Carlo consistency (Bar-Shalom, Li and Kirubarajan sec. 5.4) of circle_drift's EKF robot.

Physics-free: the robot drives its path exactly (each tick an arc at the reference's speed and turn
rate at the tick's start, the wheels turning as commanded, the ground moving by the wheels' rim
travel: PyBullet's slip on dry floor is ~5e-4 of it), and the project's own sensor
models (`runner.core.sensors`, with this seed's calibration drawn by `draw_calibration`) read that
motion at the control rate. The robot's estimator (`EkfFusion`, or `IekfFusion` for `type: iekf`)
gets the readings as the engine hands them over, and each
run is recorded in trace columns so that `runner.analysis.consistency` judges the ensemble exactly
as it judges a batch of PyBullet runs. The filter's prior is true by construction: it derives its
noise from the same settings the sensors draw from.
"""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from runner.analysis.consistency import NEES_KINDS, ensemble, ensemble_metrics
from runner.analysis.registry import ENSEMBLE_METRICS
from runner.core.drive import DriveGeometry
from runner.core.geometry import Pose, wrap_angle
from runner.core.plugins import EstimatorContext, Measurements
from runner.core.seeding import stream
from runner.core.sensors import Encoders, FixReading, Gyro, PositionFix, draw_calibration
from runner.estimation.estimators import OdometryEstimator, OdometryParams, odometry_track_width
from runner.plugins import resolve
from runner.scenario.load import load_scenario
from runner.trace.record import Recorder, RobotTrace

GEOMETRY = DriveGeometry(wheel_radius=0.05, track_width=0.28, max_wheel_speed=20.0)
SCENARIO = "scenarios/circle_drift.yaml"


def replay_run(
    spec, seed: int, duration: float, odometry: list | None = None, gyro_hz: float | None = None
) -> RobotTrace:
    """One run of robot `spec` on its path, recorded like the engine's agent records it; with a
    list `odometry`, the dead-reckoned pose of the same encoder readings is appended to it per tick.
    The encoders read once per control tick, the gyro at `gyro_hz` (None: its configured rate, or
    the control rate; a whole number of readings per tick, or of ticks per reading)."""
    ts = spec.controller.Ts
    gyro_hz = gyro_hz or spec.sensors.gyro.rate
    period = ts if gyro_hz is None else 1.0 / gyro_hz
    per_tick, every = max(1, round(ts / period)), max(1, round(period / ts))
    settings = spec.sensors.with_rates(1.0 / ts)
    settings = settings.model_copy(update={"gyro": settings.gyro.model_copy(update={"rate": 1.0 / period})})
    sensors = draw_calibration(spec.sensors, stream(seed, spec.name, "calibration"))
    encoders = Encoders(sensors.encoders, stream(seed, spec.name, "encoders"), ts)
    gyro = Gyro(sensors.gyro, stream(seed, spec.name, "gyro"), period)
    fix = PositionFix(sensors.fix, stream(seed, spec.name, "fix"))
    fix_every = round(1.0 / (sensors.fix.rate * ts))
    ref = spec.path.reference(0.0, spec.speed_profile)
    pose = Pose(ref.x, ref.y, ref.theta)
    model = dataclasses.replace(GEOMETRY, track_width=odometry_track_width(GEOMETRY, sensors))
    context = EstimatorContext(pose, model, settings, stream(seed, spec.name, "estimator"))
    fusion = resolve("estimator", spec.estimator.type)(spec.estimator.params, context)
    dead_reckoning = OdometryEstimator(OdometryParams(), context)
    half, r = 0.5 * GEOMETRY.track_width, GEOMETRY.wheel_radius
    ticks = round(duration / ts) + 1
    record = Recorder(ticks)
    angles, turned, dth = np.zeros(2), 0.0, 0.0
    for k in range(ticks):
        t = k * ts
        if k:  # an exact arc over the tick: constant wheel speeds, the reference's at its start
            ref = spec.path.reference(t - ts, spec.speed_profile)
            angles = angles + np.array([ref.v - ref.w * half, ref.v + ref.w * half]) / r * ts
            ds, dth = ref.v * ts, ref.w * ts
            chord = ds if abs(dth) < 1e-12 else 2.0 * ds / dth * math.sin(0.5 * dth)
            mid = pose.theta + 0.5 * dth
            pose = Pose(
                pose.x + chord * math.cos(mid), pose.y + chord * math.sin(mid), wrap_angle(pose.theta + dth)
            )
            turned += dth
        readings = [encoders.read(t, tuple(angles))]
        if k % every == 0:  # the mean rate over the gyro's period: the tick's, or over `every` ticks
            times = [t - period * j for j in reversed(range(per_tick if k else 1))]
            rate = dth / ts if per_tick > 1 else turned / (every * ts)
            readings += [gyro.read(t_gyro, rate) for t_gyro in times]
            turned = 0.0
        if k % fix_every == 0:
            fix.measure(t, pose.x, pose.y)
        readings += fix.deliver(t)
        est = fusion.update(Measurements(t, pose, readings))
        if odometry is not None:
            odometry.append(dead_reckoning.update(Measurements(t, pose, readings[:1])))
        P = fusion.covariance
        record.add(
            {f"estimator.{name}": value for name, value in fusion.recorded().items()},
            t=t, x=pose.x, y=pose.y, theta=pose.theta, x_est=est.x, y_est=est.y, theta_est=est.theta,
            P_xx=P[0, 0], P_xy=P[0, 1], P_yy=P[1, 1], P_tt=P[2, 2], P_xt=P[0, 2], P_yt=P[1, 2],
        )  # fmt: skip
        assert not any(isinstance(x, FixReading) for x in fusion.waiting)
    return record.trace(spec.name)


@pytest.fixture(scope="module")
def circle_drift_ekf():
    scenario = load_scenario(SCENARIO)
    return next(r for r in scenario.robots if r.name == "ekf")


def test_circle_drift_ekf_is_consistent_over_30_runs(circle_drift_ekf):
    """Issue 13's goal with N = 30 (20 s runs to stay fast): >= 90 % of ticks after settling inside
    the ensemble 95 % bounds, time-average NEES in [2.5, 3.5], each NIS mean inside its bounds."""
    runs = [replay_run(circle_drift_ekf, seed, 20.0) for seed in range(1, 31)]
    metrics = ensemble_metrics(ensemble(runs))
    print({k: v for k, v in metrics.items() if not k.endswith("bounds")})
    assert metrics["ensemble_pose_nees_in_95"] >= 0.90
    assert 2.5 <= metrics["ensemble_pose_nees_mean"] <= 3.5
    for sensor in ("fix", "gyro"):
        lo, hi = metrics[f"ensemble_{sensor}_nis_bounds"]
        assert lo <= metrics[f"ensemble_{sensor}_nis_mean"] <= hi, sensor


def test_runs_that_end_before_they_settle_have_no_ensemble_nees_not_nan(circle_drift_ekf):
    """Runs of 3 s (the settling time is 5 s): no tick to judge, so null in consistency.json, where
    NaN would not be JSON at all (a browser's JSON.parse refuses it)."""
    metrics = ensemble_metrics(ensemble([replay_run(circle_drift_ekf, seed, 3.0) for seed in (1, 2)]))
    for kind in NEES_KINDS:
        assert metrics[f"ensemble_{kind}_nees_in_95"] is None
        assert metrics[f"ensemble_{kind}_nees_mean"] is None
    json.loads(json.dumps(metrics), parse_constant=lambda name: pytest.fail(f"{name} in the JSON"))


def test_an_overconfident_filter_fails_the_ensemble_test(circle_drift_ekf):
    """The test can fail: the same runs with a gyro believed 5x better than it is."""
    choice = circle_drift_ekf.estimator
    estimator = choice.model_copy(update={"params": choice.params.model_copy(update={"gyro_std": 0.001})})
    spec = circle_drift_ekf.model_copy(update={"estimator": estimator})
    metrics = ensemble_metrics(ensemble([replay_run(spec, seed, 15.0) for seed in range(1, 11)]))
    lo, hi = metrics["ensemble_gyro_nis_bounds"]
    assert metrics["ensemble_gyro_nis_mean"] > hi


def test_a_gyro_five_times_faster_than_the_encoders_is_fused_consistently(circle_drift_ekf):
    """Five gyro readings tile each encoder interval: their mean, with a fifth of one's variance, is
    one update per reading (a gyro NIS mean of 1, not 1/5 as with the single reading's R)."""
    runs = [replay_run(circle_drift_ekf, seed, 20.0, gyro_hz=50.0) for seed in range(1, 31)]
    metrics = ensemble_metrics(ensemble(runs))
    assert all(np.array_equal(r["estimator.gyro_applied"][1:], np.ones(len(r["t"]) - 1)) for r in runs)
    lo, hi = metrics["ensemble_gyro_nis_bounds"]
    assert lo <= metrics["ensemble_gyro_nis_mean"] <= hi
    assert 2.5 <= metrics["ensemble_pose_nees_mean"] <= 3.5


def test_a_gyro_three_times_slower_than_the_encoders_is_fused_over_its_period(circle_drift_ekf):
    """One gyro reading per three encoder readings: the filter's yaw_rate accumulates over the
    gyro's 0.3 s, one update per gyro reading, and the pose stays consistent. The gyro NIS is inside
    its bounds (0.97): the count errors are in the state, so over three readings they telescope to
    one difference (a white model of each reading's error had it at 0.57, conservative)."""
    runs = [replay_run(circle_drift_ekf, seed, 20.0, gyro_hz=10.0 / 3.0) for seed in range(1, 31)]
    metrics = ensemble_metrics(ensemble(runs))
    for run in runs:
        applied = np.nan_to_num(run["estimator.gyro_applied"])
        assert np.array_equal(np.flatnonzero(applied), np.arange(0, len(applied), 3)) and applied.max() == 1
    assert 2.5 <= metrics["ensemble_pose_nees_mean"] <= 3.5 and metrics["ensemble_pose_nees_in_95"] >= 0.9
    lo, hi = metrics["ensemble_gyro_nis_bounds"]
    assert lo <= metrics["ensemble_gyro_nis_mean"] <= hi


def test_ensemble_bounds_are_the_chi_square_ones_for_n_runs(circle_drift_ekf):
    ens = ensemble([replay_run(circle_drift_ekf, seed, 3.0) for seed in (1, 2)], settle_time=1.0)
    from scipy.stats import chi2

    for kind, (_, dof) in NEES_KINDS.items():
        lo, hi = ens.nees_bounds[kind]
        assert lo == pytest.approx(chi2.ppf(0.025, 2 * dof) / 2)
        assert hi == pytest.approx(chi2.ppf(0.975, 2 * dof) / 2)
    assert ens.runs == 2 and np.all(ens.t[ens.settled] >= 1.0)
    assert set(ENSEMBLE_METRICS) <= set(ensemble_metrics(ens))


SEVERE = Path(__file__).parent / "scenarios" / "severe_faults.yaml"


def test_under_severe_faults_the_ekf_is_never_much_worse_than_odometry_on_the_same_encoders():
    """Every fault at once, fixes missing 51 of 60 s. "Much worse" is more than 1.25 x odometry's
    error + 0.1 m: per run for the RMS; for the final error, at every quantile over the seeds (the
    k-th smallest against the k-th smallest). Per run the final error cannot be promised: odometry's
    error on the circle swings through small values, and the last tick may catch it there."""
    spec = load_scenario(SEVERE).robots[0]
    rows = []
    for seed in range(1, 21):
        odometry: list = []
        run = replay_run(spec, seed, 60.0, odometry)
        ekf = np.hypot(run["x_est"] - run["x"], run["y_est"] - run["y"])
        odo = np.hypot([p.x for p in odometry] - run["x"], [p.y for p in odometry] - run["y"])
        rows.append((np.sqrt(np.mean(ekf**2)), ekf[-1], np.sqrt(np.mean(odo**2)), odo[-1]))
    ekf_rms, ekf_final, odo_rms, odo_final = np.array(rows).T
    print("EKF rms, final; odometry rms, final (m):", np.round(rows, 3).tolist())
    assert np.all(ekf_rms <= 1.25 * odo_rms + 0.1)
    assert np.all(np.sort(ekf_final) <= 1.25 * np.sort(odo_final) + 0.1)
