"""The invariant EKF (runner.estimation.iekf): SE(2)'s exp, log and adjoint, the invariant Jacobians
against finite differences of the group error, the fix's state-free Jacobian, the update along exp,
the belief's second moment against sampling, and the filter's consistency over 30 replayed runs."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm
from test_consistency import replay_run

from runner.analysis.consistency import ensemble, ensemble_metrics
from runner.core.geometry import Pose, wrap_angle
from runner.estimation import ekf_models as models
from runner.estimation.ekf_config import EkfConfig, EkfNoise
from runner.estimation.estimators import IekfFusion
from runner.estimation.iekf import (
    InvariantEkf,
    adjoint,
    chart_jacobian,
    exp_se2,
    invariant_jacobians,
    log_se2,
    pose_matrix,
    pose_second_moment,
    right_jacobian,
)
from runner.plugins import resolve
from runner.scenario.load import load_scenario

LAYOUT = models.StateLayout.build(True, True, True, counts=True)
TRACK = 0.28
NOISE = EkfNoise(
    wheel_travel_std=1e-3, wheel_slip_std=5e-4, wheel_scale_std=0.03, wheel_scale_rw=0.01,
    track_width_rel_std=0.05, gyro_std=0.02, gyro_bias_std=0.15, gyro_bias_rw=0.005, fix_std=0.05,
    count_std=0.002, count_step=0.006,
)  # fmt: skip
CONFIG = EkfConfig(estimate_gyro_bias=True, estimate_wheel_scale=True, estimate_track_width=True)


def hat(xi) -> np.ndarray:
    """The Lie algebra element (3, 3) of the twist (rho_x, rho_y, phi)."""
    return np.array([[0.0, -xi[2], xi[0]], [xi[2], 0.0, xi[1]], [0.0, 0.0, 0.0]])


@pytest.mark.parametrize("xi", [(0.3, -0.2, 0.0), (0.3, -0.2, 1e-9), (1.0, 2.0, 0.7), (-0.5, 0.1, -3.0)])
def test_exp_is_the_matrix_exponential_and_log_its_inverse(xi):
    assert np.allclose(exp_se2(np.array(xi)), expm(hat(xi)), atol=1e-12)
    assert np.allclose(log_se2(exp_se2(np.array(xi))), xi, atol=1e-12)


def test_the_adjoint_carries_a_twist_across_a_pose():
    T, xi = pose_matrix(1.5, -0.4, 2.2), np.array([0.2, -0.7, 0.9])
    assert np.allclose(T @ exp_se2(xi) @ np.linalg.inv(T), exp_se2(adjoint(T) @ xi), atol=1e-12)


@pytest.mark.parametrize("xi", [(0.3, -0.2, 0.7), (0.3, -0.2, 1e-8), (-1.0, 2.0, -2.5)])
def test_the_right_jacobian_is_that_of_exp_and_carries_the_error_to_the_corrected_estimate(xi):
    """exp(xi + e) = exp(xi) exp(J_r e), and (E5): exp(-xi + e) exp(xi) = exp(J_r(xi) e), to first order."""
    xi, h = np.array(xi), 1e-6
    J_r = right_jacobian(xi)
    step = [log_se2(np.linalg.inv(exp_se2(xi)) @ exp_se2(xi + h * e)) / h for e in np.eye(3)]
    numeric = np.column_stack(step)
    assert np.allclose(numeric, J_r, atol=1e-5)
    e = np.array([0.4, -0.3, 0.2]) * h
    assert np.allclose(log_se2(exp_se2(-xi + e) @ exp_se2(xi)), J_r @ e, atol=1e-10)


def state(x: float, y: float, theta: float) -> np.ndarray:
    """A full state (n, 1) at the pose (x, y, theta), its other states off their priors."""
    return np.array([[x, y, theta, 0.4, 0.05, 1.03, 0.97, 1.04, 0.002, -0.001]]).T


def group_error(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(E1): log(X^-1 X_hat) for the pose, estimate - truth for the other states, shape (n,)."""
    e = estimate[:, 0] - truth[:, 0]
    e[:3] = log_se2(np.linalg.inv(pose_matrix(*truth[:3, 0])) @ pose_matrix(*estimate[:3, 0]))
    return e


def with_error(estimate: np.ndarray, e: np.ndarray) -> np.ndarray:
    """The truth whose `group_error` to the estimate is e: X = X_hat exp(-xi), the rest estimate - e."""
    truth = estimate - e.reshape(-1, 1)
    X = pose_matrix(*estimate[:3, 0]) @ exp_se2(-e[:3])
    truth[:3, 0] = X[0, 2], X[1, 2], math.atan2(X[1, 0], X[0, 0])
    return truth


READING = (0.031, 0.046, 0.1)  # d_left, d_right (m), dt (s)


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (3.0, -2.0, 2.5), (-40.0, 25.0, -1.2)])
def test_the_invariant_jacobians_are_the_derivatives_of_the_group_error(pose):
    x, h = state(*pose), 1e-6
    F, G, _ = invariant_jacobians(x, LAYOUT, *READING, TRACK)
    after = models.propagate(x, LAYOUT, *READING, TRACK)
    for j in range(LAYOUT.size):
        step = h * np.eye(LAYOUT.size)[j]
        up, down = (models.propagate(with_error(x, s), LAYOUT, *READING, TRACK) for s in (step, -step))
        column = (group_error(after, up) - group_error(after, down)) / (2.0 * h)
        assert np.allclose(column, F[:, j], atol=1e-6), LAYOUT.names[j]
    for i in range(2):
        up, down = list(READING), list(READING)
        up[i] += h
        down[i] -= h
        column = (
            group_error(models.propagate(x, LAYOUT, *up, TRACK), after)
            - group_error(models.propagate(x, LAYOUT, *down, TRACK), after)
        ) / (2.0 * h)
        assert np.allclose(column, G[:, i], atol=1e-6), i


def test_the_pose_block_is_the_adjoint_of_the_inverse_increment_wherever_the_robot_is():
    """B&B's log-linear property: the error propagates by Ad(D^-1), the same at every pose."""
    blocks = []
    for pose in [(0.0, 0.0, 0.0), (3.0, -2.0, 2.5), (-40.0, 25.0, -1.2)]:
        x = state(*pose)
        F, _, _ = invariant_jacobians(x, LAYOUT, *READING, TRACK)
        after = models.propagate(x, LAYOUT, *READING, TRACK)
        D = np.linalg.inv(pose_matrix(*x[:3, 0])) @ pose_matrix(*after[:3, 0])
        assert np.allclose(F[:3, :3], adjoint(np.linalg.inv(D)), atol=1e-12)
        blocks.append(F[:3])
    assert np.allclose(blocks[0], blocks[1], atol=1e-12) and np.allclose(blocks[0], blocks[2], atol=1e-12)


def filter_at(pose: Pose) -> InvariantEkf:
    return InvariantEkf(CONFIG, NOISE, pose, wheel_radius=0.05, track_width=TRACK)


@pytest.mark.parametrize("pose", [Pose(0.0, 0.0, 0.0), Pose(30.0, -20.0, 2.5)])
def test_a_fix_s_innovation_is_minus_the_body_frame_position_error_at_any_pose(pose):
    """(E4): d(innovation) / d(xi) = -[I_2, 0], whatever the estimate."""
    f, h = filter_at(pose), 1e-6
    estimate = f.state.reshape(-1, 1)
    for j in range(3):
        step = h * np.eye(LAYOUT.size)[j]
        ys = []
        for s in (step, -step):
            truth = with_error(estimate, s)
            ys.append(f.fix_residual(truth[:2].copy(), estimate[:2].copy())[:, 0])
        assert np.allclose((ys[0] - ys[1]) / (2.0 * h), -np.eye(3)[:2, j], atol=1e-8)


def test_an_update_moves_the_pose_along_exp_of_the_gain_times_the_innovation():
    f = filter_at(Pose(1.0, 2.0, 0.6))
    for k in range(1, 21):  # a turn with the heading uncertain: the correction has a rotation in it
        f.predict(0.1 * k, 0.02, 0.06)
    before, theta = f.state, f.pose.theta
    T = chart_jacobian(theta, LAYOUT.size)
    P = np.linalg.solve(T, np.linalg.solve(T, f.covariance).T)  # P of xi: T^-1 covariance T^-T
    H = np.eye(LAYOUT.size)[:2]
    z = np.array([before[0] + 0.05, before[1] - 0.08])
    y = np.array(f.fix_residual(z.reshape(-1, 1), before[:2].reshape(-1, 1)))
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + NOISE.fix_std**2 * np.eye(2))
    dx = (K @ y)[:, 0]
    I_KH = np.eye(LAYOUT.size) - K @ H
    reset = np.eye(LAYOUT.size)
    reset[:3, :3] = right_jacobian(dx[:3])
    result = f.update_fix(f.t, f.t, *z)
    assert result.status == "applied"
    expected = pose_matrix(*before[:3]) @ exp_se2(dx[:3])
    assert np.allclose(f.state[:2], expected[:2, 2], atol=1e-12)
    assert f.pose.theta == pytest.approx(wrap_angle(theta + dx[2]), abs=1e-12)
    assert abs(dx[2]) > 1e-3  # the exp's rotation matters here
    joseph = I_KH @ P @ I_KH.T + K @ (NOISE.fix_std**2 * np.eye(2)) @ K.T
    T = chart_jacobian(f.pose.theta, LAYOUT.size)
    assert np.allclose(f.covariance, T @ reset @ joseph @ reset.T @ T.T, rtol=1e-9, atol=1e-15)  # (E5)


def test_the_belief_s_second_moment_is_that_of_samples_and_the_tangent_one_when_it_is_tight():
    rng = np.random.default_rng(5)
    A = rng.normal(size=(3, 3)) * np.array([[0.3], [0.3], [0.8]])
    P, theta = A @ A.T, 0.7
    xi = rng.multivariate_normal(np.zeros(3), P, size=400_000)
    rho, phi = xi[:, :2], xi[:, 2]
    s = np.where(np.abs(phi) < 1e-9, 1.0, np.sin(phi) / np.where(phi == 0, 1, phi))
    c = np.where(np.abs(phi) < 1e-9, 0.0, (1 - np.cos(phi)) / np.where(phi == 0, 1, phi))
    # p_hat - p = R(theta) V(-phi) rho, V(-phi) = [[s, c], [-c, s]]
    body = np.column_stack([s * rho[:, 0] + c * rho[:, 1], -c * rho[:, 0] + s * rho[:, 1]])
    R = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    e = np.column_stack([body @ R.T, wrap_angle(phi)])
    sampled = e.T @ e / len(e)
    assert np.allclose(pose_second_moment(theta, P), sampled, atol=0.01 * np.max(np.abs(sampled)))
    tight = P * 1e-6
    T = chart_jacobian(theta, 3)
    tangent = T @ tight @ T.T  # the moment's terms beyond it are of second order in P
    assert np.abs(pose_second_moment(theta, tight) - tangent).max() <= 1e-5 * np.abs(tangent).max()


def test_iekf_is_a_built_in_estimator_with_the_ekf_s_options():
    assert resolve("estimator", "iekf") is IekfFusion
    robot = load_scenario("scenarios/circle_drift.yaml").robots[1]
    choice = robot.estimator.model_copy(update={"type": "iekf"})
    assert isinstance(choice.params, EkfConfig)


def test_a_gyro_that_does_not_tile_the_encoder_interval_is_refused_for_the_iekf_too(write_yaml):
    """The IEKF fuses the gyro as the EKF does, over whole encoder readings."""
    from runner.errors import ScenarioError

    text = """
name: g
duration: 1
robot:
  sensors: {encoders: {rate: 10}, gyro: {rate: 15}}
  estimator: {type: iekf}
path: {type: circle, radius: 1.0, period: 20}
"""
    with pytest.raises(ScenarioError, match=r"sensors\.gyro\.rate .* must divide one into the other"):
        load_scenario(write_yaml(text))


@pytest.fixture(scope="module")
def circle_drift_iekf():
    robot = next(r for r in load_scenario("scenarios/circle_drift.yaml").robots if r.name == "ekf")
    return robot.model_copy(update={"estimator": robot.estimator.model_copy(update={"type": "iekf"})})


def test_circle_drift_iekf_is_consistent_over_30_runs(circle_drift_iekf):
    """The EKF's criteria (tests/test_consistency.py) on the same 30 replayed runs of 20 s."""
    runs = [replay_run(circle_drift_iekf, seed, 20.0) for seed in range(1, 31)]
    metrics = ensemble_metrics(ensemble(runs))
    assert metrics["ensemble_pose_nees_in_95"] >= 0.90
    assert 2.5 <= metrics["ensemble_pose_nees_mean"] <= 3.5
    for sensor in ("fix", "gyro"):
        lo, hi = metrics[f"ensemble_{sensor}_nis_bounds"]
        assert lo <= metrics[f"ensemble_{sensor}_nis_mean"] <= hi, sensor


SEVERE = Path(__file__).parent / "scenarios" / "severe_faults.yaml"


def replayed(spec, kind: str, seeds: int, duration: float) -> dict:
    """Ensemble metrics of robot `spec` with estimator `kind` over seeds 1..seeds of `duration` s
    replayed (tests/test_consistency.py), with `rms_position_error` over every run and tick (m)."""
    robot = spec.model_copy(update={"estimator": spec.estimator.model_copy(update={"type": kind})})
    runs = [replay_run(robot, seed, duration) for seed in range(1, seeds + 1)]
    squared = np.concatenate([(r["x_est"] - r["x"]) ** 2 + (r["y_est"] - r["y"]) ** 2 for r in runs])
    return {**ensemble_metrics(ensemble(runs)), "rms_position_error": float(np.sqrt(np.mean(squared)))}


@pytest.mark.slow
def test_under_severe_faults_the_iekf_is_less_overconfident_than_the_ekf_on_the_same_readings():
    """Issue 21: the IEKF is kept because it beats the EKF where the EKF is overconfident (fixes
    missing 51 of 60 s, heading std up to 40 degrees): 30 replayed runs each, seeds 1-30. Measured:
    pose NEES 12.3 -> 5.7 (still above 3), position 7.7 -> 3.1, heading 1.48 -> 1.37, ticks inside
    4.7 -> 6.2 %, RMS 0.520 -> 0.491 m (benchmarks/iekf_vs_ekf.py)."""
    spec = load_scenario(SEVERE).robots[0]
    ekf, iekf = (replayed(spec, kind, 30, 60.0) for kind in ("ekf", "iekf"))
    for kind in ("pose", "position"):
        assert iekf[f"ensemble_{kind}_nees_mean"] < 0.6 * ekf[f"ensemble_{kind}_nees_mean"], kind
    assert iekf["ensemble_heading_nees_mean"] < ekf["ensemble_heading_nees_mean"]
    assert iekf["ensemble_pose_nees_in_95"] >= ekf["ensemble_pose_nees_in_95"]
    assert iekf["rms_position_error"] <= ekf["rms_position_error"]
