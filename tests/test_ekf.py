"""The EKF against a pure-numpy differential-drive robot whose sensors have known noise.

The simulated robot moves on exact circular arcs (not the filter's midpoint model) with its own
track width and wheel scale factors. Its wheels turn as commanded; the encoders report that turning
(plus white noise, or quantised to ticks), the ground moves by the turning times the scale factor
with relative slip, and the gyro sees the true yaw rate plus a drifting bias and white noise: the
error models EkfNoise describes. Every random draw comes from a seeded numpy Generator; nothing
depends on the wall clock.
"""

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.stats import chi2

from runner.core.geometry import Pose, wrap_angle
from runner.estimation.ekf import EkfEstimator, EstimatorError
from runner.estimation.ekf_config import EkfConfig, EkfNoise, count_rounding_std, resolve_noise
from runner.estimation.ekf_models import (
    RateWindow,
    StateLayout,
    average_chi2_bounds,
    dead_reckoning_step,
    deweighting_factor,
    motion_jacobians,
    nees,
    process_noise,
    propagate,
)

TS = 0.1
TRACK = 0.28
RADIUS = 0.05


@dataclass(frozen=True)
class Robot:
    """The simulated robot and its sensors (the truth the filter does not see)."""

    track: float = TRACK
    scale: tuple[float, float] = (1.0, 1.0)
    scale_rw: float = 0.0
    bias: float = 0.0
    bias_rw: float = 0.0
    travel_std: float = 1e-4
    slip_std: float = 0.02
    ticks_per_rev: int | None = None
    gyro_std: float = 0.01
    gyro_per_tick: int = 1
    fix_std: float = 0.03


@dataclass
class Run:
    """One simulated run of n ticks: times (n+1,), true poses (n+1, 3), true travels and readings
    (n, 2), gyro samples per tick [(t, rate), ...], true scale factors (n+1, 2) and bias (n+1,).
    """

    t: np.ndarray
    truth: np.ndarray
    travel: np.ndarray
    readings: np.ndarray
    gyro: list
    scale: np.ndarray
    bias: np.ndarray
    track: float

    def pose(self, k: int) -> Pose:
        return Pose(*self.truth[k])

    def state(self, k: int, layout: StateLayout) -> np.ndarray:
        """The true state after tick k in the filter's layout: pose, the tick's mean yaw rate, bias, scale."""
        rate = (self.travel[k - 1, 1] - self.travel[k - 1, 0]) / (self.track * TS)
        extra = ([self.bias[k]] if layout.bias is not None else []) + (
            list(self.scale[k]) if layout.scale is not None else []
        )
        return np.array([*self.truth[k], rate, *extra])

    def truth_at(self, t: float) -> Pose:
        """The true pose at any t, on the exact arc of the tick that holds it (wheel speeds constant)."""
        k = min(int(math.ceil(t / TS - 1e-9)), len(self.t) - 1)
        share = (t - self.t[k - 1]) / TS if k > 0 else 0.0
        return Pose(*arc(self.truth[max(k - 1, 0)], *(share * self.travel[max(k - 1, 0)]), self.track))


def arc(pose, d_left: float, d_right: float, track: float) -> np.ndarray:
    """Exact circular-arc motion (eq 1 with constant v and w) by rim travels d_left, d_right (m)."""
    x, y, th = pose
    ds, dth = 0.5 * (d_left + d_right), (d_right - d_left) / track
    if abs(dth) < 1e-12:
        return np.array([x + ds * math.cos(th), y + ds * math.sin(th), th])
    r = ds / dth
    return np.array(
        [
            x + r * (math.sin(th + dth) - math.sin(th)),
            y - r * (math.cos(th + dth) - math.cos(th)),
            wrap_angle(th + dth),
        ]
    )


def wandering(t: float) -> tuple[float, float]:
    """A path that speeds up, slows down and turns both ways: (v m/s, w rad/s)."""
    return 0.4 + 0.15 * math.sin(0.4 * t), 0.5 * math.sin(0.13 * t) + 0.3 * math.cos(0.31 * t)


def spinning(t: float) -> tuple[float, float]:
    """A tight constant turn: the heading crosses +-pi every ~5 s."""
    return 0.3, 1.2


def simulate(rng: np.random.Generator, robot: Robot, n: int, command=wandering, start=(0.0, 0.0, 0.0)) -> Run:
    """The wheels turn as commanded (eqs 2-3 with the nominal track): the encoders see that rotation
    (plus white noise, or quantised), the ground sees it times the scale factor, plus slip.
    """
    pose = np.array(start, dtype=float)
    scale, bias = np.array(robot.scale, dtype=float), robot.bias
    quantum = None if robot.ticks_per_rev is None else 2 * math.pi * RADIUS / robot.ticks_per_rev
    turned = np.zeros(2)  # cumulative rotation of each wheel, as nominal rim travel, m
    ts, truths, travels, readings, gyros, scales, biases = [0.0], [pose], [], [], [], [scale.copy()], [bias]
    for k in range(n):
        v, w = command(k * TS)
        rotation = np.array([v - w * TRACK / 2, v + w * TRACK / 2]) * TS
        travel = scale * rotation * (1 + robot.slip_std * rng.standard_normal(2))
        if quantum is None:
            reading = rotation + robot.travel_std * rng.standard_normal(2)
        else:
            before = np.floor(turned / quantum)
            turned = turned + rotation
            reading = (np.floor(turned / quantum) - before) * quantum
        rate = (travel[1] - travel[0]) / (robot.track * TS)
        samples = []
        for i in range(robot.gyro_per_tick):
            bias += robot.bias_rw * math.sqrt(TS / robot.gyro_per_tick) * rng.standard_normal()
            t_g = k * TS + (i + 1) * TS / robot.gyro_per_tick
            samples.append((t_g, rate + bias + robot.gyro_std * rng.standard_normal()))
        pose = arc(pose, *travel, robot.track)
        scale = scale + robot.scale_rw * math.sqrt(TS) * rng.standard_normal(2)
        ts.append((k + 1) * TS)
        truths.append(pose)
        travels.append(travel)
        readings.append(reading)
        gyros.append(samples)
        scales.append(scale.copy())
        biases.append(bias)
    return Run(
        np.array(ts), np.array(truths), np.array(travels), np.array(readings), gyros,
        np.array(scales), np.array(biases), robot.track,
    )  # fmt: skip


def noise_of(robot: Robot, **overrides) -> EkfNoise:
    """The EkfNoise that matches `robot` exactly (what the sensor settings would give)."""
    counts = {}
    if robot.ticks_per_rev is not None:  # quantised: the errors are on the cumulative counts
        step = 2 * math.pi * RADIUS / robot.ticks_per_rev
        counts = dict(count_std=count_rounding_std(RADIUS, robot.ticks_per_rev), count_step=step)
    values = dict(
        wheel_travel_std=0.0 if counts else robot.travel_std,
        **counts,
        wheel_slip_std=robot.slip_std,
        wheel_scale_std=0.0,
        wheel_scale_rw=robot.scale_rw,
        track_width_rel_std=0.0,
        gyro_std=robot.gyro_std,
        gyro_bias_std=0.0,
        gyro_bias_rw=robot.bias_rw,
        fix_std=robot.fix_std,
    )
    values.update(overrides)
    return EkfNoise(**values)


def fixes_every(run: Run, rng, ticks: int, std: float, offset: float = 0.0, latency: float = 0.0):
    """Fixes of the pose at t_m = k ticks + offset (s), every `ticks` ticks, delivered latency s later
    at the first control tick that follows: {delivery tick: [(t_m, x, y)]}.
    """
    out = {}
    for k in range(ticks, len(run.t) - 1, ticks):
        t_m = run.t[k] + offset
        truth = run.truth_at(t_m)
        deliver = int(math.ceil((t_m + latency) / TS - 1e-9))
        if deliver < len(run.t):
            z = (truth.x + std * rng.standard_normal(), truth.y + std * rng.standard_normal())
            out.setdefault(deliver, []).append((t_m, *z))
    return out


def drive(ekf: EkfEstimator, run: Run, fixes: dict, as_if_current: bool = False, on_tick=None) -> list:
    """Feed `run` to `ekf` tick by tick (predict, gyro samples, fixes); returns every UpdateResult of
    the fixes. on_tick(k, ekf) is called after each tick's updates.
    """
    results = []
    for k in range(1, len(run.t)):
        t = run.t[k]
        ekf.predict(t, *run.readings[k - 1])
        for t_g, rate in run.gyro[k - 1]:
            ekf.update_gyro(t_g, rate)
        for t_m, x, y in fixes.get(k, []):
            results.append(ekf.update_fix(t, t if as_if_current else t_m, x, y))
        if on_tick is not None:
            on_tick(k, ekf)
    return results


def full_nees(ekf: EkfEstimator, run: Run, k: int) -> float:
    """NEES of the whole state after tick k (chi-square with n degrees of freedom if consistent)."""
    e = ekf.state - run.state(k, ekf.layout)
    e[2] = wrap_angle(e[2])
    return float(e @ np.linalg.solve(ekf.covariance, e))


def position_errors(ekf_poses: list[Pose], run: Run) -> np.ndarray:
    """Distance (m) from each pose (after ticks 1, 2, ...) to the truth."""
    return np.array(
        [math.hypot(p.x - run.truth[k + 1, 0], p.y - run.truth[k + 1, 1]) for k, p in enumerate(ekf_poses)]
    )


def collect_poses(ekf, run, fixes, **kw) -> tuple[list, list, list]:
    """drive(), keeping the pose and covariance after every tick."""
    poses, covs = [], []

    def keep(k, f):
        poses.append(f.pose)
        covs.append(f.covariance)

    results = drive(ekf, run, fixes, on_tick=keep, **kw)
    return poses, covs, results


# -- models ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("track", [False, True], ids=["scales", "scales+track"])
@pytest.mark.parametrize(
    "window", [None, RateWindow(0.3, False), RateWindow(0.3, True)], ids=["reading", "new period", "carry"]
)
def test_motion_jacobians_match_finite_differences(track, window):
    """Also for a gyro 3 readings slow: yaw_rate over a 0.3 s period, begun now or carried on."""
    layout = StateLayout.build(gyro_bias=True, wheel_scale=True, track=track)
    x = np.array([[0.3], [-0.2], [2.9], [0.4], [0.01], [1.02], [0.97]] + ([[1.03]] if track else []))
    u = (0.043, 0.061, 0.1)

    def f(x, d_left=u[0], d_right=u[1], track_width=TRACK):
        return propagate(x, layout, d_left, d_right, u[2], track_width, window)

    F, G, g = motion_jacobians(x, layout, *u, TRACK, window)
    h = 1e-7
    F_num = np.zeros_like(F)
    for i in range(layout.size):
        dx = np.zeros_like(x)
        dx[i] = h
        F_num[:, i] = ((f(x + dx) - f(x - dx)) / (2 * h))[:, 0]
    G_num = np.zeros_like(G)
    for i in range(2):
        up, down = list(u[:2]), list(u[:2])
        up[i] += h
        down[i] -= h
        G_num[:, i] = ((f(x, *up) - f(x, *down)) / (2 * h))[:, 0]
    np.testing.assert_allclose(F, F_num, atol=1e-6)
    np.testing.assert_allclose(G, G_num, atol=1e-6)
    # g answers an error on the heading increment: a track width larger by a fraction e shrinks
    # dtheta by about e * dtheta.
    e = 1e-6
    dtheta = (x[6, 0] * u[1] - x[5, 0] * u[0]) / TRACK * (x[7, 0] if track else 1.0)
    shift = (f(x, track_width=TRACK * (1 + e)) - f(x)) / e
    np.testing.assert_allclose(shift, -dtheta * g, atol=1e-5)
    carried = f(x)[3, 0] - (x[3, 0] if window and window.carry else 0.0)
    assert carried == pytest.approx(dtheta / (window.period if window else u[2]))


@pytest.mark.parametrize("closes", [True, False], ids=["ends at a count", "split before its count"])
def test_motion_jacobians_with_count_errors_match_finite_differences(closes):
    """The count states: a reading that ends at a count adds the old errors to its travels and
    starts the new ones at 0; the first piece of a split reading leaves them alone."""
    layout = StateLayout.build(gyro_bias=True, wheel_scale=True, track=True, counts=True)
    x = np.array([[0.3], [-0.2], [2.9], [0.4], [0.01], [1.02], [0.97], [1.03], [0.002], [-0.003]])
    u = (0.043, 0.061, 0.1)
    F, G, _ = motion_jacobians(x, layout, *u, TRACK, None, closes)
    h = 1e-7
    F_num = np.zeros_like(F)
    for i in range(layout.size):
        dx = np.zeros_like(x)
        dx[i] = h
        up, down = (propagate(x + s * dx, layout, *u, TRACK, None, closes) for s in (1, -1))
        F_num[:, i] = ((up - down) / (2 * h))[:, 0]
    np.testing.assert_allclose(F, F_num, atol=1e-6)
    after = propagate(x, layout, *u, TRACK, None, closes)
    plain = StateLayout.build(gyro_bias=True, wheel_scale=True, track=True)
    travels = (u[0] + x[8, 0], u[1] + x[9, 0]) if closes else u[:2]
    np.testing.assert_allclose(after[:8], propagate(x[:8], plain, *travels, u[2], TRACK))
    assert list(after[8:, 0]) == ([0.0, 0.0] if closes else [0.002, -0.003])
    Q = process_noise(G, np.zeros((10, 1)), layout, (0.0, 0.0), 0.0, 0.1, 0.0, 0.0, count_var=4e-6)
    assert Q[8, 8] == Q[9, 9] == 4e-6  # the new errors ...
    np.testing.assert_allclose(Q[:4, 8], -4e-6 * G[:4, 0])  # ... come off the travel they enter


def test_dead_reckoning_is_the_ekf_mean_and_follows_a_circle():
    noise = noise_of(Robot())
    ekf = EkfEstimator(EkfConfig(), noise, Pose(1.0, 2.0, 3.0), RADIUS, TRACK)
    pose = Pose(1.0, 2.0, 3.0)
    exact = np.array([1.0, 2.0, 3.0])
    d_left, d_right = 0.02, 0.05  # a circle of radius 0.49 m, heading up by 0.107 rad per reading
    for k in range(1, 60):
        ekf.predict(k * TS, d_left, d_right)
        pose = dead_reckoning_step(pose, d_left, d_right, TRACK)
        exact = arc(exact, d_left, d_right, TRACK)
    assert ekf.pose == pose  # the same midpoint model, bit for bit
    assert math.hypot(pose.x - exact[0], pose.y - exact[1]) < 2e-3
    assert abs(wrap_angle(pose.theta - exact[2])) < 1e-12


# -- consistency -------------------------------------------------------------------------------------


@pytest.mark.parametrize("augmented", [False, True], ids=["base", "augmented"])
def test_average_nees_and_nis_within_chi_square_bounds(augmented):
    runs, ticks = 30, 300
    robot = Robot(slip_std=0.03, gyro_std=0.02, fix_std=0.05)
    cfg = EkfConfig(
        estimate_gyro_bias=augmented,
        estimate_wheel_scale=augmented,
        initial_position_std=0.05,
        initial_heading_std=0.05,
    )
    rng = np.random.default_rng(1)
    pose_nees, state_nees = np.zeros((runs, ticks)), np.zeros((runs, ticks))
    fix_nis, fix_count, gyro_nis, gyro_count = 0.0, 0, 0.0, 0
    for r in range(runs):
        if augmented:
            robot = replace(
                robot, bias=0.02 * rng.standard_normal(), bias_rw=1e-3,
                scale=tuple(1 + 0.02 * rng.standard_normal(2)), scale_rw=1e-3,
            )  # fmt: skip
        # base: the robot's scales are exact, and a scale prior would be a consider state
        noise = noise_of(robot, wheel_scale_std=0.02 if augmented else 0.0, gyro_bias_std=0.02)
        run = simulate(rng, robot, ticks, start=0.05 * rng.standard_normal(3))
        ekf = EkfEstimator(cfg, noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)

        def record(k, f, r=r, run=run):
            pose_nees[r, k - 1] = nees(f.pose, f.covariance[:3, :3], run.pose(k))
            state_nees[r, k - 1] = full_nees(f, run, k)

        drive(ekf, run, fixes_every(run, rng, 10, robot.fix_std), on_tick=record)
        fix, gyro = ekf.stats["fix"], ekf.stats["gyro"]
        assert fix.rejected <= 2
        fix_nis, fix_count = fix_nis + fix.nis_sum, fix_count + fix.applied
        gyro_nis, gyro_count = gyro_nis + gyro.nis_sum, gyro_count + gyro.applied
    for name, values, dof in (("pose", pose_nees, 3), ("state", state_nees, ekf.layout.size)):
        per_tick = values.mean(axis=0)  # the average over runs at each tick
        lo, hi = average_chi2_bounds(runs, dof, 0.95)
        inside = np.mean((per_tick >= lo) & (per_tick <= hi))
        print(
            f"{name} NEES ({dof} dof) {per_tick.mean():.2f}, bounds [{lo:.2f}, {hi:.2f}], "
            f"ticks inside {inside:.1%}"
        )
        assert lo <= per_tick.mean() <= hi
        assert inside >= 0.9
    # The innovations of a consistent filter are white: NIS over all updates is chi-square.
    lo2, hi2 = average_chi2_bounds(fix_count, 2, 0.99)
    lo1, hi1 = average_chi2_bounds(gyro_count, 1, 0.99)
    print(
        f"mean NIS: fix {fix_nis / fix_count:.3f} [{lo2:.3f}, {hi2:.3f}], "
        f"gyro {gyro_nis / gyro_count:.3f} [{lo1:.3f}, {hi1:.3f}]"
    )
    assert lo2 <= fix_nis / fix_count <= hi2
    assert lo1 <= gyro_nis / gyro_count <= hi1


def test_heading_crossing_pi_repeatedly_does_not_upset_it():
    runs = 4
    robot = Robot()
    noise = noise_of(robot, fix_heading_std=0.1)
    rng = np.random.default_rng(2)
    crossings, straddling, rejected, fixes, worst, jump, values = [], [], 0, 0, 0.0, 0.0, []
    for _ in range(runs):
        run = simulate(rng, robot, 600, command=spinning, start=(0.0, 0.0, 3.0))
        ekf = EkfEstimator(EkfConfig(), noise, Pose(0.0, 0.0, 3.0), RADIUS, TRACK)
        thetas, errors = [], []
        for k in range(1, len(run.t)):
            t = run.t[k]
            ekf.predict(t, *run.readings[k - 1])
            for t_g, rate in run.gyro[k - 1]:
                ekf.update_gyro(t_g, rate)
            truth = run.pose(k)
            if k % 2 == 0:  # 5 Hz pose fixes with a heading, whatever side of +-pi they fall
                z = (truth.x + 0.03 * rng.standard_normal(), truth.y + 0.03 * rng.standard_normal())
                heading = wrap_angle(truth.theta + 0.1 * rng.standard_normal())
                before = ekf.pose.theta
                result = ekf.update_fix(t, t, *z, heading)
                if abs(heading) > 2.5 and before * heading < 0:
                    straddling.append(result)
            thetas.append(ekf.pose.theta)
            errors.append(wrap_angle(ekf.pose.theta - truth.theta))
            values.append(nees(ekf.pose, ekf.covariance[:3, :3], truth))
        thetas, errors = np.array(thetas), np.array(errors)
        assert np.all((thetas >= -math.pi) & (thetas < math.pi))
        crossings.append(int(np.sum(np.abs(np.diff(thetas)) > math.pi)))
        worst, jump = max(worst, np.abs(errors).max()), max(jump, np.abs(np.diff(errors)).max())
        rejected += ekf.stats["fix"].rejected
        fixes += ekf.stats["fix"].applied + ekf.stats["fix"].rejected
    lo, hi = average_chi2_bounds(runs, 3, 0.99)
    print(
        f"crossings per run {crossings}, {len(straddling)} fixes across +-pi from the estimate, "
        f"{rejected} of {fixes} fixes rejected, max heading error {worst:.4f} rad, largest change of "
        f"the error in a tick {jump:.4f} rad, mean NEES {np.mean(values):.2f} (bounds [{lo:.2f}, {hi:.2f}])"
    )
    assert min(crossings) >= 10
    assert worst < 0.05
    assert jump < 0.03  # no jumps in the error at the crossings
    assert len(straddling) >= 10
    assert all(r.applied and abs(r.innovation[2]) < 0.5 for r in straddling)
    assert rejected <= 0.01 * fixes  # 0.3 % expected
    assert lo <= np.mean(values) <= hi


def test_heading_residual_is_wrapped_across_pi():
    noise = noise_of(Robot(), fix_heading_std=0.05)
    ekf = EkfEstimator(
        EkfConfig(initial_heading_std=0.05), noise, Pose(0.0, 0.0, math.pi - 0.01), RADIUS, TRACK
    )
    ekf.predict(TS, 0.0, 0.0)
    result = ekf.update_fix(TS, TS, 0.0, 0.0, -math.pi + 0.01)
    assert result.innovation[2] == pytest.approx(0.02)
    assert result.nis < 1.0
    assert -math.pi <= ekf.pose.theta < math.pi
    assert abs(wrap_angle(ekf.pose.theta - math.pi)) < 0.01  # moved across pi, not round the circle


def test_covariance_stays_symmetric_positive_definite_under_very_precise_fixes():
    # A 1e3 m prior against 1e-6 m fixes: the short form (I - K H) P loses symmetry and positivity here
    # (correlations off by 0.25, a negative eigenvalue); the Joseph form keeps both.
    noise = noise_of(Robot(), fix_std=1e-6, fix_heading_std=1e-6)
    cfg = EkfConfig(initial_position_std=1e3, initial_heading_std=3.0, gate_probability=None)
    ekf = EkfEstimator(cfg, noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    for k in range(1, 30):
        ekf.predict(k * TS, 0.03, 0.04)
        ekf.update_gyro(k * TS, 0.3)
        ekf.update_fix(k * TS, k * TS, 0.0, 0.0, 0.0)
        P = ekf.covariance
        std = np.sqrt(np.diag(P))
        correlation = P / np.outer(std, std)
        assert np.abs(correlation - correlation.T).max() < 1e-8
        assert np.linalg.eigvalsh(correlation).min() > 0


# -- against odometry, through dropouts, latency and outliers -------------------------------------


def test_ekf_beats_dead_reckoning_under_scale_drift_and_a_wrong_track():
    robot = Robot(
        track=0.29, scale=(1.01, 0.99), scale_rw=2e-3, bias=0.01, bias_rw=5e-4,
        ticks_per_rev=1024, slip_std=0.01, fix_std=0.03,
    )  # fmt: skip
    rng = np.random.default_rng(3)
    run = simulate(rng, robot, 600)
    noise = noise_of(robot, wheel_scale_std=0.02, gyro_bias_std=0.02, track_width_rel_std=0.04)
    cfg = EkfConfig(estimate_gyro_bias=True, estimate_wheel_scale=True)
    ekf = EkfEstimator(cfg, noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    poses, _, _ = collect_poses(ekf, run, fixes_every(run, rng, 5, robot.fix_std, latency=0.2))
    odometry = [Pose(0.0, 0.0, 0.0)]
    for d_left, d_right in run.readings:
        odometry.append(dead_reckoning_step(odometry[-1], d_left, d_right, TRACK))
    ekf_err = position_errors(poses, run)
    odo_err = position_errors(odometry[1:], run)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    print(
        f"position RMS: EKF {rms(ekf_err):.4f} m, odometry {rms(odo_err):.3f} m; "
        f"final {ekf_err[-1]:.4f} m vs {odo_err[-1]:.3f} m"
    )
    assert rms(ekf_err) < 0.05
    assert rms(ekf_err) < 0.1 * rms(odo_err)
    assert ekf_err[-1] < 0.1 * odo_err[-1]


def test_dropout_grows_the_covariance_and_the_next_fix_shrinks_it():
    robot = Robot(slip_std=0.03, fix_std=0.01)
    rng = np.random.default_rng(4)
    run = simulate(rng, robot, 500)
    fixes = {k: v for k, v in fixes_every(run, rng, 10, robot.fix_std).items() if not 200 < k < 400}
    ekf = EkfEstimator(EkfConfig(), noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    poses, covs, _ = collect_poses(ekf, run, fixes)
    std = np.array([math.sqrt(P[0, 0] + P[1, 1]) for P in covs])  # std[k - 1]: after tick k
    last, end, back = std[199], std[398], std[399]
    print(f"position std: {last:.4f} m at the last fix, {end:.4f} m 20 s later, {back:.4f} m after the next")
    # Not monotonic: turning can undo cross-track error correlated with heading error.
    assert np.all(std[200:399] > last)
    assert end > 4 * last
    # The fix shrinks it to what one fix can give: (P^-1 + R^-1)^-1 on position (one predict before).
    fused = np.linalg.inv(np.linalg.inv(covs[398][:2, :2]) + np.eye(2) / robot.fix_std**2)
    assert back == pytest.approx(math.sqrt(np.trace(fused)), rel=0.01)
    assert nees(poses[398], covs[398][:3, :3], run.pose(399)) < 16.3  # chi-square(3) 99.9 %


def test_delayed_fix_matches_a_filter_that_received_it_on_time():
    robot = Robot(gyro_per_tick=5)
    rng = np.random.default_rng(5)
    run = simulate(rng, robot, 200)
    # Pairs of fixes measured at ticks 10 m + 2 and 10 m + 4, each delivered 0.4 s late: the second
    # rolls back past a reading the first one's replay rewrote.
    on_time = {k: v for k, v in fixes_every(run, rng, 2, robot.fix_std).items() if k % 10 in (2, 4)}
    late = {k + 4: v for k, v in on_time.items()}
    settled = [k for k in range(1, len(run.t)) if k % 10 in (8, 9, 0, 1)]  # every fix so far delivered
    reference = EkfEstimator(EkfConfig(), noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    delayed = EkfEstimator(EkfConfig(), noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    ref_states, states = {}, {}
    ref_results = drive(reference, run, on_time, on_tick=lambda k, f: ref_states.update({k: f.state}))
    results = drive(delayed, run, late, on_tick=lambda k, f: states.update({k: f.state}))
    assert all(r.replayed == 5 and r.latency == pytest.approx(0.4) for r in results)
    assert [r.nis for r in results] == pytest.approx([r.nis for r in ref_results], rel=1e-9)
    worst = max(np.abs(states[k] - ref_states[k]).max() for k in settled)
    print(f"{len(results)} late fixes; largest state difference once they are in: {worst:.1e}")
    assert worst < 1e-9
    in_flight = [k for k in range(1, len(run.t)) if k % 10 in (2, 3, 4, 5, 6, 7)]
    assert max(np.abs(states[k] - ref_states[k]).max() for k in in_flight) > 1e-4  # before, they differ
    np.testing.assert_allclose(delayed.covariance, reference.covariance, rtol=1e-9, atol=1e-15)


def test_delayed_fix_applied_at_its_time_beats_applying_it_as_current():
    robot = Robot(gyro_per_tick=5)
    rng = np.random.default_rng(6)
    run = simulate(rng, robot, 600)
    fixes = fixes_every(run, rng, 5, robot.fix_std, offset=0.04, latency=0.35)  # between ticks, 0.36 s late
    cfg = EkfConfig(gate_probability=None)
    in_place = EkfEstimator(cfg, noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    poses, _, results = collect_poses(in_place, run, fixes)
    as_current = EkfEstimator(cfg, noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    naive_poses, _, _ = collect_poses(as_current, run, fixes, as_if_current=True)
    rms = float(np.sqrt(np.mean(position_errors(poses, run)[50:] ** 2)))
    naive = float(np.sqrt(np.mean(position_errors(naive_poses, run)[50:] ** 2)))
    nis = in_place.stats["fix"].mean_nis
    print(
        f"position RMS: fix applied at its time {rms:.4f} m, as if current {naive:.4f} m; fix NIS {nis:.2f}"
    )
    assert all(r.replayed == 5 for r in results)  # the split reading and the four after it
    assert rms < 0.5 * naive
    assert rms < 0.03
    lo, hi = average_chi2_bounds(len(results), 2, 0.99)
    assert lo <= nis <= hi


@pytest.mark.parametrize("action", ["reject", "deweight"])
def test_gate_catches_injected_outliers_and_counts_them(action):
    """Jumps of 0.5-2 m in 10 % of the fixes: every one is caught by the gate, few good fixes are,
    and the position error is far below the ungated filter's, whether outliers are rejected or
    applied with their noise scaled to put them on the gate."""
    robot = Robot()
    rng = np.random.default_rng(7)
    run = simulate(rng, robot, 600)
    fixes = fixes_every(run, rng, 5, robot.fix_std, latency=0.1)
    outliers = set()
    for batch in fixes.values():
        if rng.random() < 0.1:
            t_m, x, y = batch[0]
            direction, jump = rng.uniform(-math.pi, math.pi), rng.uniform(0.5, 2.0)
            batch[0] = (t_m, x + jump * math.cos(direction), y + jump * math.sin(direction))
            outliers.add(t_m)
    gated = EkfEstimator(EkfConfig(gate_action=action), noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    poses, _, results = collect_poses(gated, run, fixes)
    ungated = EkfEstimator(
        EkfConfig(gate_probability=None), noise_of(robot), Pose(0.0, 0.0, 0.0), RADIUS, TRACK
    )
    ungated_poses, _, _ = collect_poses(ungated, run, fixes)
    status = "rejected" if action == "reject" else "deweighted"
    caught = {r.t for r in results if r.status == status}
    stats = gated.stats["fix"]
    rms = float(np.sqrt(np.mean(position_errors(poses, run) ** 2)))
    rms_ungated = float(np.sqrt(np.mean(position_errors(ungated_poses, run) ** 2)))
    print(
        f"{len(outliers)} outliers in {len(results)} fixes, {len(caught)} {status} "
        f"({len(caught - outliers)} good ones); position RMS {rms:.4f} m gated, {rms_ungated:.3f} m not"
    )
    assert len(outliers) >= 8
    assert outliers <= caught
    assert len(caught - outliers) <= 3  # 0.3 % of ~100 good fixes expected
    counts = (stats.rejected, stats.applied, stats.deweighted)
    if action == "reject":
        assert counts == (len(caught), len(results) - len(caught), 0)
    else:
        assert counts == (0, len(results), len(caught))
    assert rms < 0.3 * rms_ungated


def test_augmented_states_converge_to_the_true_bias_and_scales():
    robot = Robot(scale=(1.02, 0.985), bias=0.03, gyro_per_tick=5, slip_std=0.01)
    rng = np.random.default_rng(8)
    run = simulate(rng, robot, 1200)
    noise = noise_of(robot, wheel_scale_std=0.03, gyro_bias_std=0.05, wheel_scale_rw=1e-5, gyro_bias_rw=1e-5)
    cfg = EkfConfig(estimate_gyro_bias=True, estimate_wheel_scale=True)
    ekf = EkfEstimator(cfg, noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    drive(ekf, run, fixes_every(run, rng, 5, robot.fix_std))
    std = np.sqrt(np.diag(ekf.covariance))
    bias_err = ekf.gyro_bias - robot.bias
    scale_err = np.array(ekf.wheel_scale) - robot.scale
    print(f"bias error {bias_err:.5f} rad/s (std {std[4]:.5f}); scale errors {scale_err} (std {std[5:]})")
    assert abs(bias_err) < 0.002 and abs(bias_err) < 3 * std[4]
    assert np.all(np.abs(scale_err) < 0.002) and np.all(np.abs(scale_err) < 3 * std[5:])
    assert std[4] < 0.1 * 0.05 and np.all(std[5:] < 0.1 * 0.03)
    assert ekf.wheel_radii == pytest.approx((ekf.wheel_scale[0] * RADIUS, ekf.wheel_scale[1] * RADIUS))


def test_wheels_spinning_on_ice_are_caught_by_the_gyro_and_the_calibration_stays_physical():
    """For 3 s the right wheel spins at three times the ground's travel (a low-friction patch): the
    gyro's innovations leave the gate, are taken as slip of those readings' wheels (not as a
    calibration change), and the scale, track and bias states stay inside their priors' 5 sigma."""
    robot = Robot(slip_std=0.005, gyro_std=0.005)
    rng = np.random.default_rng(11)
    run = simulate(rng, robot, 400)
    spinning = range(150, 180)
    run.readings[list(spinning), 1] *= 3.0
    noise = noise_of(robot, wheel_scale_std=0.01, gyro_bias_std=0.01, track_width_rel_std=0.02)
    config = EkfConfig(estimate_gyro_bias=True, estimate_wheel_scale=True, estimate_track_width=True)
    ekf = EkfEstimator(config, noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    gyro = []
    fixes = fixes_every(run, rng, 10, robot.fix_std)
    states = []
    for k in range(1, len(run.t)):
        ekf.predict(run.t[k], *run.readings[k - 1])
        gyro += [ekf.update_gyro(t_g, rate) for t_g, rate in run.gyro[k - 1]]
        for t_m, x, y in fixes.get(k, []):
            ekf.update_fix(run.t[k], t_m, x, y)
        states.append(ekf.state)
    slipped = {k for k, result in enumerate(gyro) if result.status == "deweighted"}
    assert len(slipped & set(spinning)) >= 25 and len(slipped - set(spinning)) <= 3
    states = np.array(states)
    layout = ekf.layout
    assert np.all(np.abs(states[:, list(layout.scale)] - 1.0) <= 5 * 0.01 + 1e-12)
    assert np.all(np.abs(states[:, layout.track] - 1.0) <= 5 * 0.02 + 1e-12)
    assert np.all(np.abs(states[:, layout.bias]) <= 5 * 0.01 + 1e-12)
    final = math.hypot(ekf.pose.x - run.truth[-1, 0], ekf.pose.y - run.truth[-1, 1])
    assert final < 0.1


def test_a_slip_that_builds_up_below_each_readings_gate_is_found_by_the_summed_innovations():
    """For 3 s the right wheel reads 1.5 % more than the ground's travel: no gyro reading alone leaves
    the slip gate, and filtered reading by reading (slip_window 0) the track factor takes the slip
    for calibration (0.05 off, 2.5 of its prior's sigmas). The innovations summed over 1 s find it:
    most of those readings are taken as slip, the track factor stays within 0.03 and the pose ends
    closer."""
    robot = Robot(slip_std=0.005, gyro_std=0.005)
    creeping = range(150, 180)
    noise = noise_of(robot, wheel_scale_std=0.01, gyro_bias_std=0.01, track_width_rel_std=0.02)
    outcome = {}
    for window in (0.0, 1.0):
        rng = np.random.default_rng(11)
        run = simulate(rng, robot, 400)
        run.readings[list(creeping), 1] *= 1.015
        config = EkfConfig(
            estimate_gyro_bias=True, estimate_wheel_scale=True, estimate_track_width=True, slip_window=window
        )
        ekf = EkfEstimator(config, noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
        fixes = fixes_every(run, rng, 10, robot.fix_std)
        gyro, track = [], []
        for k in range(1, len(run.t)):
            ekf.predict(run.t[k], *run.readings[k - 1])
            gyro += [ekf.update_gyro(t_g, rate) for t_g, rate in run.gyro[k - 1]]
            for t_m, x, y in fixes.get(k, []):
                ekf.update_fix(run.t[k], t_m, x, y)
            track.append(ekf.state[ekf.layout.track])
        slipped = {k for k, result in enumerate(gyro) if result.status == "deweighted"}
        error = math.hypot(ekf.pose.x - run.truth[-1, 0], ekf.pose.y - run.truth[-1, 1])
        outcome[window] = slipped, max(abs(np.array(track) - 1.0)), error
        assert all(gyro[k].nis < chi2.ppf(config.slip_gate_probability, 1) for k in creeping)
    (alone, track_alone, error_alone), (summed, track_summed, error_summed) = outcome[0.0], outcome[1.0]
    assert not alone and track_alone > 0.05
    assert len(summed & set(creeping)) >= 20 and len(summed - set(creeping)) <= 3
    assert track_summed < 0.03 and error_summed < 0.5 * error_alone


def test_a_scale_prior_the_filter_does_not_estimate_is_a_consider_state():
    """estimate_wheel_scale: false with a scale prior: the scales are in the state and covariance
    (their prior grows the pose's covariance as the travel does) but no update (the gyro's here)
    moves them."""
    robot = Robot(scale=(1.02, 0.98))
    rng = np.random.default_rng(5)
    run = simulate(rng, robot, 5)  # 0.5 s: before the gyro finds the unmodelled scales a slip
    fixes: dict = {}
    filters = {}
    for prior in (0.0, 0.02):
        ekf = EkfEstimator(EkfConfig(), noise_of(robot, wheel_scale_std=prior), Pose(0, 0, 0), RADIUS, TRACK)
        drive(ekf, run, fixes)
        filters[prior] = ekf
    considered = filters[0.02]
    assert considered.layout.scale is not None and considered.wheel_scale is None
    np.testing.assert_array_equal(considered.state[list(considered.layout.scale)], [1.0, 1.0])
    assert filters[0.0].layout.scale is None
    P_with, P_without = considered.covariance[:2, :2], filters[0.0].covariance[:2, :2]
    assert np.all(np.linalg.eigvalsh(P_with - P_without) > 0)


# -- bookkeeping and misuse ----------------------------------------------------------------------


def test_fix_older_than_the_history_is_stale_and_leaves_the_state_alone():
    ekf = EkfEstimator(EkfConfig(history_duration=0.5), noise_of(Robot()), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    for k in range(1, 11):
        ekf.predict(k * TS, 0.04, 0.04)
    before = ekf.state
    result = ekf.update_fix(1.0, 0.35, 0.5, 0.5)
    assert result.status == "stale" and not result.applied and math.isnan(result.nis)
    np.testing.assert_array_equal(ekf.state, before)
    assert ekf.update_fix(1.0, 0.55, 0.22, 0.0).applied  # inside the 0.5 s kept
    assert (ekf.stats["fix"].stale, ekf.stats["fix"].applied) == (1, 1)


def test_out_of_order_calls_raise():
    ekf = EkfEstimator(EkfConfig(), noise_of(Robot()), Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    ekf.predict(0.1, 0.01, 0.01)
    with pytest.raises(EstimatorError, match="predict first"):
        ekf.update_gyro(0.15, 0.0)
    with pytest.raises(EstimatorError, match="does not advance"):
        ekf.predict(0.1, 0.01, 0.01)
    with pytest.raises(EstimatorError, match="after its delivery"):
        ekf.update_fix(0.05, 0.1, 0.0, 0.0)
    with pytest.raises(EstimatorError, match="fix_heading_std"):
        ekf.update_fix(0.1, 0.1, 0.0, 0.0, 0.0)


def test_config_is_strict_and_overrides_replace_the_sensor_noise():
    with pytest.raises(ValidationError, match="extra"):
        EkfConfig(gate=0.99)
    with pytest.raises(ValidationError):
        EkfConfig(gate_probability=1.0)
    with pytest.raises(ValidationError):
        EkfConfig(fix_std=0.0)
    with pytest.raises(ValueError, match="gyro_std"):
        noise_of(Robot(), gyro_std=-1.0)
    noise = noise_of(Robot())
    resolved = resolve_noise(EkfConfig(fix_std=0.5, gyro_bias_rw=0.0), noise)
    assert resolved == replace(noise, fix_std=0.5, gyro_bias_rw=0.0)
    ekf = EkfEstimator(EkfConfig(fix_std=0.5, initial_position_std=1e-9), noise, Pose(0, 0, 0), RADIUS, TRACK)
    ekf.predict(TS, 0.0, 0.0)
    assert ekf.update_fix(TS, TS, 0.5, 0.0).nis == pytest.approx(1.0, rel=1e-3)  # (0.5 / 0.5)^2
    assert count_rounding_std(0.05, 1024) == pytest.approx(2 * math.pi * 0.05 / 1024 / math.sqrt(12))


def test_a_fix_at_the_start_time_is_applied_on_time_or_late():
    robot = Robot()
    on_time = EkfEstimator(
        EkfConfig(initial_position_std=0.05), noise_of(robot), Pose(0, 0, 0), RADIUS, TRACK
    )
    late = EkfEstimator(EkfConfig(initial_position_std=0.05), noise_of(robot), Pose(0, 0, 0), RADIUS, TRACK)
    assert on_time.update_fix(0.0, 0.0, 0.03, -0.02).applied  # before any reading
    for k in range(1, 4):
        on_time.predict(k * TS, 0.04, 0.045)
        late.predict(k * TS, 0.04, 0.045)
    result = late.update_fix(3 * TS, 0.0, 0.03, -0.02)  # measured at t = 0, delivered 0.3 s late
    assert result.applied and result.replayed == 3
    np.testing.assert_allclose(late.state, on_time.state, atol=1e-12)
    np.testing.assert_allclose(late.covariance, on_time.covariance, atol=1e-15)


@pytest.mark.parametrize("action", ["reject", "deweight"])
def test_a_drifted_overconfident_filter_reacquires_the_fixes(action):
    """The filter believes it is 1 m from where it is, to 1 mm: the first fixes are outliers (R-scaling
    cannot move a P that small), then one goes through with P inflated, and the estimate comes back
    and stays."""
    robot = Robot()
    rng = np.random.default_rng(11)
    run = simulate(rng, robot, 400)
    cfg = EkfConfig(initial_position_std=1e-3, gate_reset_after=3, gate_action=action)
    ekf = EkfEstimator(cfg, noise_of(robot), Pose(1.0, 0.0, 0.0), RADIUS, TRACK)
    poses, _, results = collect_poses(ekf, run, fixes_every(run, rng, 5, robot.fix_std))
    statuses = [r.status for r in results]
    outlier = "rejected" if action == "reject" else "deweighted"
    print(statuses[:8])
    assert statuses[:3] == [outlier] * 3 and statuses[3] == "applied"
    assert all(np.isfinite(r.nis) for r in results)  # rejected fixes report their NIS too
    assert statuses[10:].count(outlier) <= 1
    assert np.max(position_errors(poses, run)[100:]) < 0.1


def test_deweighting_puts_the_fix_on_the_gate():
    """Chang's factor: y^T (A + lambda R)^-1 y equals the gate, for a correlated A and R."""
    y = np.array([[0.9], [-0.4], [0.2]])
    A = np.array([[0.02, 0.01, 0.0], [0.01, 0.03, 0.005], [0.0, 0.005, 0.01]])
    R = np.diag([0.01, 0.02, 0.005])
    gate = 7.8
    assert y[:, 0] @ np.linalg.solve(A + R, y[:, 0]) > gate
    lam = deweighting_factor(y, A, R, gate)
    assert lam > 1.0
    assert y[:, 0] @ np.linalg.solve(A + lam * R, y[:, 0]) == pytest.approx(gate, rel=1e-9)


def test_history_shorter_than_the_fix_latency_is_refused_at_load(write_yaml):
    from runner.errors import ScenarioError
    from runner.scenario.load import load_scenario

    text = """
name: h
duration: 1
robot:
  sensors: {fix: {latency: 0.5}}
  estimator: {type: ekf, history_duration: HISTORY}
path: {type: circle, radius: 1.0, period: 20}
"""
    with pytest.raises(ScenarioError, match="history_duration"):
        load_scenario(write_yaml(text.replace("HISTORY", "0.5")))
    assert load_scenario(write_yaml(text.replace("HISTORY", "0.7")))
    assert load_scenario(write_yaml(text.replace("HISTORY", "null")))


@pytest.mark.parametrize(
    ("encoder_hz", "gyro_hz", "refused"),
    [(10, 10, False), (10, 40, False), ("null", 20, False), (10, 5, False), (20, "null", False)]
    + [(10, 15, True), (15, 10, True), (20, 8, True)],
)
def test_a_gyro_that_does_not_tile_the_encoder_interval_is_refused_for_the_ekf(
    write_yaml, encoder_hz, gyro_hz, refused
):
    """The EKF fuses the gyro over whole encoder readings: one rate must be a whole multiple of the
    other (null: the control rate, 10 Hz). Odometry ignores the gyro, so it takes any rate."""
    from runner.errors import ScenarioError
    from runner.scenario.load import load_scenario

    text = f"""
name: g
duration: 1
robot:
  sensors: {{encoders: {{rate: {encoder_hz}}}, gyro: {{rate: {gyro_hz}}}}}
  estimator: ESTIMATOR
path: {{type: circle, radius: 1.0, period: 20}}
"""
    assert load_scenario(write_yaml(text.replace("ESTIMATOR", "odometry")))
    if refused:
        with pytest.raises(ScenarioError, match=r"sensors\.gyro\.rate .* must divide one into the other"):
            load_scenario(write_yaml(text.replace("ESTIMATOR", "ekf")))
    else:
        assert load_scenario(write_yaml(text.replace("ESTIMATOR", "ekf")))


def test_with_a_slower_gyro_yaw_rate_is_the_mean_over_its_period():
    """gyro_period 0.3 s over 0.1 s readings: yaw_rate restarts at each gyro sample time (0, 0.3,
    0.6 s) and holds the heading change since then over 0.3 s, whatever each reading turned."""
    noise = noise_of(Robot())
    slow = EkfEstimator(EkfConfig(), noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK, gyro_period=0.3)
    fast = EkfEstimator(EkfConfig(), noise, Pose(0.0, 0.0, 0.0), RADIUS, TRACK)
    turns = [0.001, 0.004, -0.002, 0.003, 0.006]  # right minus left travel per reading, m
    for k, turn in enumerate(turns, start=1):
        for ekf in (slow, fast):
            ekf.predict(k * TS, 0.03, 0.03 + turn)
    yaw_rate = StateLayout.build(False, False).names.index("yaw_rate")
    since_0_3 = sum(turns[3:]) / TRACK  # readings (0.3, 0.4] and (0.4, 0.5]
    assert slow.state[yaw_rate] == pytest.approx(since_0_3 / 0.3, rel=1e-12)
    assert fast.state[yaw_rate] == pytest.approx(turns[-1] / TRACK / TS, rel=1e-12)
