"""An extended Kalman filter fusing wheel encoders, a gyro and delayed absolute position fixes.

`EkfEstimator` is pure: it is handed readings with their times and never looks at a clock or a
simulator. The models (state layout, eqs 1-3, measurement hooks) live in `runner.estimation.ekf_models`.

Timing. `predict(t, d_left, d_right)` closes the encoder reading over (t_prev, t]. A measurement
describing time t_m is applied after the predict of the reading whose interval holds t_m, in time
order; a fix inside an interval splits that reading at t_m (travel and variance shared in proportion
to time, i.e. constant wheel speeds over the reading). A measurement that lands anywhere but at the end
of the history (a late fix, the usual case) rolls the filter back to the checkpoint before that
reading, applies it in its place, and re-propagates the later readings and measurements: the result is
the filter that would have received it on time (bit for bit when t_m falls on a reading's end; else
that filter with the reading split at t_m). A measurement at the filter's start time t0 applies to the
initial state (before every reading) while the start is still in the history. One older than the
history is "stale": counted in `stats` and returned, never applied. Measurements re-applied in a
replay keep the gate decision (and R scaling or P inflation) they got first.

Gate. A fix whose NIS y^T S^-1 y exceeds the chi-square quantile gamma is an outlier of the filter's
belief: either the fix is bad or the filter has drifted (after a long dropout with a large heading
uncertainty the EKF's linearised position covariance is too small, see README). `gate_action`
decides what is done with it:
- "deweight" (default): applied with its R scaled by the lambda >= 1 that puts its NIS on the gate,
  y^T (H P H^T + lambda R)^-1 y = gamma (Chang, "Robust Kalman filtering based on Mahalanobis
  distance as outlier judging criterion", J. Geodesy 2014). A filter whose covariance has the wrong
  shape is pulled back a part of the way by every fix; a wild fix (|y| large) moves it by about
  P gamma / |y|.
- "reject": not applied.
Either way, after `gate_reset_after` outliers in a row the filter is taken to be the one at fault (an
overconfident P that R-scaling cannot overcome): the next outlier is applied with P scaled by the
smallest power of 2 that puts its NIS inside the gate, so a drifted filter re-acquires the fixes.

Slip. A gyro reading outside its gate (chi-square(1) at `slip_gate_probability`, 0.9999: stricter
than the fixes', since a false alarm costs a reading's worth of position variance) means the wheels
and the gyro disagree beyond their noise: the wheels slipped. The gyro is then the sensor to trust: its
reading's wheels get the slip variance that explains the disagreement and the reading's x and y its
whole travel as variance, the reading is re-propagated, and the gyro is applied ("deweighted" in
its stats: applied, its reading's wheels deweighted); the fixes, whose gate the larger covariance
now holds, pull the pose back. The calibration states are kept inside what is physically possible
(`_project`), so a slip taken for calibration cannot drive a scale factor negative.

Gyro. A reading measures yaw_rate + gyro_bias, where yaw_rate is the state holding the mean yaw rate
of the current encoder reading (see `runner.estimation.ekf_models`): it shares that reading's noise
with theta, so the update corrects theta (and the scale factors) through their covariance. The gyro
reports the mean rate over its own sample period. Sampled with the encoders (the engine reads both
at the same physics step) that is the same interval, and R is the gyro's white noise alone; a gyro k
times faster tiles the interval with k readings, whose mean is that interval's mean rate exactly,
with R / k (`update_gyro(..., samples=k)`); over a gyro m times slower (`gyro_period`) yaw_rate
accumulates across its m readings.

Covariance. filterpy 2.0's `ExtendedKalmanFilter.update` (filterpy/kalman/EKF.py) computes the
Joseph form P = (I - K H) P (I - K H)^T + K R K^T; every update here goes through it.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from scipy.stats import chi2

from runner.core.geometry import Pose, wrap_angle
from runner.errors import RunnerError
from runner.estimation import ekf_models as models
from runner.estimation.ekf_config import HISTORY_MARGIN, EkfConfig, EkfNoise, resolve_noise

_EPS = 1e-9  # s: times closer than this are the same instant
#: The calibration states are kept within this many prior stds of their prior mean (see _project).
CALIBRATION_SIGMAS = 5.0
#: ... and the scale and track factors within 1 +- this (positive, whatever their prior).
MAX_FACTOR_ERROR = 0.5

Sensor = Literal["gyro", "fix"]
Status = Literal["applied", "deweighted", "rejected", "stale"]


class EstimatorError(RunnerError):
    """The estimator was called out of order (time going backwards, a measurement from its future)."""


@dataclass(frozen=True, slots=True)
class UpdateResult:
    """What one measurement did.

    t: the time it describes, s; status: applied, deweighted (applied with R scaled, see the gate),
    rejected (gate) or stale (older than the history);
    nis: y^T S^-1 y (nan if stale); innovation: y = z - h(x) before the update, heading wrapped (empty
    if stale); latency: delivery time - t, s; replayed: readings re-propagated to apply it (0: in order).
    """

    sensor: Sensor
    t: float
    status: Status
    nis: float
    innovation: tuple[float, ...]
    latency: float
    replayed: int

    @property
    def applied(self) -> bool:
        return self.status in ("applied", "deweighted")


@dataclass(frozen=True, slots=True)
class SensorStats:
    """Bookkeeping of one sensor's updates: counts (applied includes deweighted), and the NIS summed
    over applied updates."""

    applied: int = 0
    deweighted: int = 0
    rejected: int = 0
    stale: int = 0
    nis_sum: float = 0.0

    @property
    def mean_nis(self) -> float:
        return self.nis_sum / self.applied if self.applied else math.nan

    def add(self, result: UpdateResult) -> SensorStats:
        if result.applied:
            return dataclasses.replace(
                self,
                applied=self.applied + 1,
                deweighted=self.deweighted + (result.status == "deweighted"),
                nis_sum=self.nis_sum + result.nis,
            )
        if result.status == "rejected":
            return dataclasses.replace(self, rejected=self.rejected + 1)
        return dataclasses.replace(self, stale=self.stale + 1)


@dataclass(frozen=True, slots=True)
class _Measurement:
    """A measurement ready for filterpy: z (m, 1), R (m, m), H (m, n), residual hook, gated or not."""

    sensor: Sensor
    t: float
    z: np.ndarray
    R: np.ndarray
    H: np.ndarray
    residual: Callable[[np.ndarray, np.ndarray], np.ndarray]
    gated: bool
    inflate: float = 1.0  # P is scaled by this before the update (a gate re-acquisition)


@dataclass(slots=True)
class _Reading:
    """One encoder reading (or a piece of one) over (t0, t1]: travels (m), their variances (m^2), the
    state and covariance before it (the rollback checkpoint), and the measurements applied after it.
    """

    t0: float
    t1: float
    d_left: float
    d_right: float
    var_left: float
    var_right: float
    x0: np.ndarray
    P0: np.ndarray
    measurements: list[_Measurement] = field(default_factory=list)
    closes: bool = True  # ends at an encoder count (not the first piece of a split reading)
    slip_var: float = 0.0  # m^2 per wheel: the slip a gyro update found in it (see _slip)
    slide_var: float = 0.0  # m^2 on each of x and y: where the body went while slipping (see _slip)
    G: np.ndarray | None = None  # the predict's input Jacobian (set by _propagate)
    input_terms: list = field(default_factory=list)  # per wheel (variance, dP'/dd, G column): see _debias


class _UnicycleEKF(ExtendedKalmanFilter):
    """filterpy's EKF with the unicycle motion model in predict_x (its own is linear: x = F x + B u).

    `predict(u)` with u = (d_left, d_right, dt, rate window, closes) (see `models.propagate`) then runs
    x = f(x, u), P = F P F^T + Q, with F and Q set by the caller at the prior state.
    """

    def __init__(self, layout: models.StateLayout, track_width: float):
        super().__init__(dim_x=layout.size, dim_z=2)
        self.layout = layout
        self.track_width = track_width

    def predict_x(self, u: tuple = 0) -> None:  # type: ignore[assignment]  # filterpy's default
        d_left, d_right, dt, *window = u
        self.x: np.ndarray = models.propagate(
            self.x, self.layout, d_left, d_right, dt, self.track_width, *window
        )


class EkfEstimator:
    """EKF on (x, y, theta, yaw_rate[, gyro_bias][, scale_left, scale_right][, track_factor]).

    wheel_radius (m) is the nominal radius the readings were computed with (it turns the scale factors
    into effective radii); track_width (m) the one the odometry model assumes; t0 (s) the time of
    initial_pose. The robot starts at rest with unit scale factors and zero estimated bias.
    gyro_period (s): the gyro's sample period when it spans several encoder readings (its samples at
    whole multiples of it from t = 0, as the engine takes them); None: each reading is one period.

    Per control tick call `predict(t, ...)` first, then `update_gyro` for the gyro samples taken in
    (t_prev, t], then `update_fix` for the fixes delivered by t; a measurement ahead of the last
    predict raises EstimatorError.
    """

    # The invariant EKF (runner.estimation.iekf) overrides these two, `_jacobian`, `_update`, `_correct`.
    motion_jacobians = staticmethod(models.motion_jacobians)
    fix_residual = staticmethod(models.fix_residual)

    def __init__(
        self,
        config: EkfConfig,
        noise: EkfNoise,
        initial_pose: Pose,
        wheel_radius: float,
        track_width: float,
        t0: float = 0.0,
        gyro_period: float | None = None,
    ):
        self.config = config
        self.gyro_period = gyro_period
        self.noise = resolve_noise(config, noise)
        # A scale or track error with a prior but not estimated is a "consider" state (Schmidt):
        # in the state and its covariance, so its prior is in every predict, but never updated.
        scale = config.estimate_wheel_scale or self.noise.wheel_scale_std > 0.0
        track = config.estimate_track_width or self.noise.track_width_rel_std > 0.0
        self.layout = models.StateLayout.build(
            config.estimate_gyro_bias, scale, track, counts=self.noise.count_std > 0.0
        )
        considered = [] if config.estimate_wheel_scale or not scale else list(self.layout.scale or ())
        if self.layout.track is not None and not config.estimate_track_width:
            considered.append(self.layout.track)
        self._considered = considered
        self.wheel_radius = wheel_radius
        self._kf = _UnicycleEKF(self.layout, track_width)
        self._kf.x, self._kf.P = self._initial_state(initial_pose)
        self._t = t0
        self._t0 = t0
        self._history: list[_Reading] = []
        self._start: _Reading | None = _Reading(
            t0, t0, 0.0, 0.0, 0.0, 0.0, self._kf.x.copy(), self._kf.P.copy()
        )
        self._history_duration = (
            HISTORY_MARGIN if config.history_duration is None else config.history_duration
        )
        self._stats: dict[Sensor, SensorStats] = {"gyro": SensorStats(), "fix": SensorStats()}
        self._outliers_in_a_row = 0
        p = config.gate_probability
        self._gate = {} if p is None else {dof: float(chi2.ppf(p, dof)) for dof in (2, 3)}
        slip = config.slip_gate_probability
        self._slip_gate = None if slip is None else float(chi2.ppf(slip, 1))
        self._gyro_window: deque[tuple[float, float, float, float]] = deque()  # see _disagree
        rows = np.eye(self.layout.size)
        self._H_fix = {2: rows[[models.X, models.Y]], 3: rows[[models.X, models.Y, models.THETA]]}
        self._H_gyro = rows[[models.YAW_RATE]].copy()
        if self.layout.bias is not None:
            self._H_gyro[0, self.layout.bias] = 1.0
        fix_var = [self.noise.fix_std**2] * 2
        self._R_fix = {2: np.diag(fix_var)}
        if self.noise.fix_heading_std is not None:
            self._R_fix[3] = np.diag(fix_var + [self.noise.fix_heading_std**2])
        self._R_gyro = np.array([[self.noise.gyro_std**2]])

    def _initial_state(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        layout, cfg = self.layout, self.config
        x = np.zeros((layout.size, 1))
        x[: models.THETA + 1, 0] = pose.x, pose.y, wrap_angle(pose.theta)
        var = np.zeros(layout.size)
        var[: models.THETA + 1] = (
            cfg.initial_position_std**2,
            cfg.initial_position_std**2,
            cfg.initial_heading_std**2,
        )
        if layout.bias is not None:
            var[layout.bias] = self.noise.gyro_bias_std**2
        if layout.scale is not None:
            x[list(layout.scale), 0] = 1.0
            var[list(layout.scale)] = self.noise.wheel_scale_std**2
        if layout.track is not None:
            x[layout.track, 0] = 1.0
            var[layout.track] = self.noise.track_width_rel_std**2
        if layout.counts is not None:  # the first counts: zero, bar the tick noise (see EkfNoise)
            n = self.noise
            x[list(layout.counts), 0] = 0.5 * n.count_step
            var[list(layout.counts)] = max(0.0, n.count_std**2 - n.count_step**2 / 12.0)
        return x, np.diag(var)

    # -- what the filter believes --------------------------------------------------------------------

    @property
    def t(self) -> float:
        """Time of the last reading, s."""
        return self._t

    @property
    def pose(self) -> Pose:
        x = self._kf.x
        return Pose(float(x[models.X, 0]), float(x[models.Y, 0]), float(x[models.THETA, 0]))

    @property
    def state(self) -> np.ndarray:
        """The state vector (n,), in the order of `layout.names`."""
        return self._kf.x[:, 0].copy()

    @property
    def covariance(self) -> np.ndarray:
        """The full covariance P (n, n); its top-left (3, 3) block is the pose's."""
        return self._kf.P.copy()

    @property
    def gyro_bias(self) -> float | None:
        """Estimated gyro bias, rad/s (None if not estimated)."""
        return None if self.layout.bias is None else float(self._kf.x[self.layout.bias, 0])

    @property
    def wheel_scale(self) -> tuple[float, float] | None:
        """Estimated (left, right) scale factors, true / reported travel (None if not estimated)."""
        if self.layout.scale is None or not self.config.estimate_wheel_scale:
            return None
        return tuple(float(self._kf.x[i, 0]) for i in self.layout.scale)  # type: ignore[return-value]  # two indices

    @property
    def wheel_radii(self) -> tuple[float, float] | None:
        """Estimated effective (left, right) wheel radii, m: scale factor times the nominal radius."""
        scale = self.wheel_scale
        return None if scale is None else (scale[0] * self.wheel_radius, scale[1] * self.wheel_radius)

    @property
    def stats(self) -> dict[Sensor, SensorStats]:
        """Per-sensor counts and NIS sums so far."""
        return dict(self._stats)

    # -- readings --------------------------------------------------------------------------------------

    def predict(self, t: float, d_left: float, d_right: float) -> None:
        """Propagate to time t (s) by the wheels' rim travels (m) since the last reading, eqs 1-3."""
        if not t > self._t + _EPS:
            raise EstimatorError(f"predict at t = {t:.6f} s does not advance the filter (at {self._t:.6f} s)")
        var_left, var_right = (self._travel_var(d) for d in (d_left, d_right))
        reading = _Reading(
            self._t, t, d_left, d_right, var_left, var_right, self._kf.x.copy(), self._kf.P.copy()
        )
        self._propagate(reading)
        self._history.append(reading)
        self._t = t
        while len(self._history) > 1 and self._history[0].t1 <= t - self._history_duration:
            self._history.pop(0)
            self._start = None

    def _travel_var(self, d: float) -> float:
        """Variance (m^2) of a wheel's reading of d m (see EkfNoise's wheel model)."""
        n = self.noise
        return n.wheel_travel_std**2 + n.wheel_loss_var * abs(d) + (n.wheel_slip_std * d) ** 2

    def update_gyro(self, t: float, rate: float, samples: int = 1) -> UpdateResult:
        """A gyro yaw rate (rad/s) for the encoder reading ending at t (s): one reading over the same
        interval, or the mean of `samples` readings that tile it (a gyro k times faster than the
        encoders), whose white noise has 1/samples the variance of one."""
        if samples < 1:
            raise EstimatorError(f"a gyro update needs at least one reading (got {samples})")
        z = np.array([[rate]])
        m = _Measurement("gyro", t, z, self._R_gyro / samples, self._H_gyro, np.subtract, False)
        return self._process(m, latency=0.0)

    def update_fix(
        self, t_now: float, t_measured: float, x: float, y: float, theta: float | None = None
    ) -> UpdateResult:
        """An absolute fix (x, y in m, theta in rad if the sensor gives one) of the pose at t_measured,
        delivered at t_now >= t_measured (s). Gated; applied at t_measured however late it arrives.
        """
        if t_measured > t_now + _EPS:
            raise EstimatorError(f"fix measured at {t_measured:.6f} s after its delivery at {t_now:.6f} s")
        values = [x, y] if theta is None else [x, y, theta]
        if len(values) not in self._R_fix:
            raise EstimatorError("a fix with a heading needs fix_heading_std in the noise or the config")
        z = np.array(values, dtype=float).reshape(-1, 1)
        dof = len(values)
        m = _Measurement("fix", t_measured, z, self._R_fix[dof], self._H_fix[dof], self.fix_residual, True)
        return self._process(m, latency=t_now - t_measured)

    # -- machinery -------------------------------------------------------------------------------------

    def _propagate(self, reading: _Reading) -> None:
        """One predict through filterpy with F and Q linearised at the prior state."""
        kf, n = self._kf, self.noise
        dt = reading.t1 - reading.t0
        rate = self._rate_window(reading)
        u = (reading.d_left, reading.d_right, dt, rate, reading.closes)
        F, G, g = self.motion_jacobians(kf.x, self.layout, *u[:3], kf.track_width, *u[3:])
        _, dtheta = models.body_increments(reading.d_left, reading.d_right, kf.track_width)
        # A track error not in the state is taken as white noise on each heading increment.
        track_var = 0.0 if self.layout.track is not None else (n.track_width_rel_std * dtheta) ** 2
        reading.input_terms = self._input_terms(reading, F, G)
        reading.G = G
        kf.F = F
        kf.Q = models.process_noise(
            G, g, self.layout, (reading.var_left + reading.slip_var, reading.var_right + reading.slip_var),
            track_var, dt, n.gyro_bias_rw, n.wheel_scale_rw, self._count_var(reading),
        )  # fmt: skip
        kf.Q[models.X, models.X] += reading.slide_var
        kf.Q[models.Y, models.Y] += reading.slide_var
        kf.predict(u)
        kf.x[models.THETA, 0] = wrap_angle(kf.x[models.THETA, 0])

    def _count_var(self, reading: _Reading) -> float:
        """Variance (m^2) of the new count errors a reading draws: none unless it ends at a count."""
        return self.noise.count_std**2 if reading.closes else 0.0

    def _rate_window(self, reading: _Reading) -> models.RateWindow | None:
        """The gyro period a reading belongs to (None: the reading alone), carried on unless the
        reading starts at a gyro sample time."""
        if self.gyro_period is None:
            return None
        phase = reading.t0 / self.gyro_period
        return models.RateWindow(self.gyro_period, abs(phase - round(phase)) > 1e-6)

    def _input_terms(self, reading: _Reading, F: np.ndarray, G: np.ndarray) -> list:
        """Per wheel i: the variance of its reading's own error (the new count's error, lost ticks:
        not the slip, which is on the ground's side), dP'/dd_i = dF_i P F^T + F P dF_i^T (the
        prior's covariance through the Jacobian's dependence on the noisy reading; dF_i by central
        differences) and G's column i. Taken at the state and covariance before the predict."""
        kf, h = self._kf, 1e-6
        u = [reading.d_left, reading.d_right, reading.t1 - reading.t0]
        slip, count_var = self.noise.wheel_slip_std, self._count_var(reading)
        own = [
            max(0.0, v - (slip * d) ** 2) + count_var
            for v, d in ((reading.var_left, u[0]), (reading.var_right, u[1]))
        ]
        terms = []
        for i, var in enumerate(own):
            up, down = list(u), list(u)
            up[i] += h
            down[i] -= h
            dF = (self._jacobian(reading, up) - self._jacobian(reading, down)) / (2.0 * h)
            FPdF = F @ kf.P @ dF.T
            terms.append((var, FPdF.T + FPdF, G[:, [i]]))
        return terms

    def _jacobian(self, reading: _Reading, u: list[float]) -> np.ndarray:
        """F of `reading` at the prior state with its (d_left, d_right, dt) replaced by u."""
        rate = self._rate_window(reading)
        x, track_width = self._kf.x, self._kf.track_width
        return self.motion_jacobians(x, self.layout, u[0], u[1], u[2], track_width, rate, reading.closes)[0]

    def _debias(self, m: _Measurement, reading: _Reading | None) -> np.ndarray | None:
        """First-order bias of a gyro update from its reading's noise (errors in variables).

        The gain K depends on the reading d through the Jacobian F (its scale and track columns
        are proportional to d), and the innovation holds -H G n for the reading's noise n: so
        E[K y] = -sum_i var_i (dK/dd_i) H G_i, with dK = dP' H^T S^-1 - K dS S^-1, dS = H dP' H^T.
        Uncorrected it pulls the scale factors towards zero by about P_ss var / (S (b dt)^2) per
        update, which matters when the per-reading noise is large (coarse encoders, lost ticks).
        Returns the correction to add after the update (None for other measurements).
        """
        if m.sensor != "gyro" or reading is None or not reading.input_terms:
            return None
        P, H = self._kf.P, m.H
        S_inv = np.linalg.inv(H @ P @ H.T + m.R)
        K = P @ H.T @ S_inv
        correction = np.zeros((self.layout.size, 1))
        for var, dP, G_i in reading.input_terms:
            dK = dP @ H.T @ S_inv - K @ (H @ dP @ H.T) @ S_inv
            correction += var * (dK @ (H @ G_i))
        return correction

    def _apply(self, m: _Measurement, reading: _Reading | None = None) -> None:
        """filterpy's update (Joseph form; with consider states, `_consider_update`), the
        errors-in-variables correction of a gyro update (`_debias`, for the reading it belongs to),
        then the heading wrapped back into [-pi, pi)."""
        kf = self._kf
        correction = self._debias(m, reading)
        if m.inflate != 1.0:
            kf.P = kf.P * m.inflate
        self._update(m)
        if correction is not None:
            correction[self._considered] = 0.0
            self._correct(correction)
        kf.x[models.THETA, 0] = wrap_angle(kf.x[models.THETA, 0])
        self._project(m.t)

    def _update(self, m: _Measurement) -> None:
        """The Kalman update of m: filterpy's, or with consider states `_consider_update`."""
        if self._considered:
            self._consider_update(m)
        else:
            self._kf.update(
                m.z, models.constant_jacobian, models.linear_measurement, R=m.R,
                args=(m.H,), hx_args=(m.H,), residual=m.residual,
            )  # fmt: skip

    def _correct(self, dx: np.ndarray) -> None:
        """Move the state by the correction dx (n, 1): x + dx."""
        self._kf.x = self._kf.x + dx

    def _consider_update(self, m: _Measurement) -> None:
        """The Schmidt-Kalman update: the Kalman gain with the consider states' rows zeroed, so their
        means stay at their prior, and the Joseph form, which holds for any gain, so P stays the
        covariance of that estimate (filterpy's update cannot take a gain)."""
        kf = self._kf
        y = m.residual(m.z, m.H @ kf.x)
        PHt = kf.P @ m.H.T
        K = PHt @ np.linalg.inv(m.H @ PHt + m.R)
        K[self._considered] = 0.0
        self._correct(K @ y)
        I_KH = np.eye(self.layout.size) - K @ m.H
        kf.P = I_KH @ kf.P @ I_KH.T + K @ m.R @ K.T

    def _project(self, t: float) -> None:
        """Clip the calibration states into what is physically possible at time t (s): each within
        `CALIBRATION_SIGMAS` of its prior's std (grown by its random walk since the start) about its
        prior mean, and the scale and track factors within 1 +- `MAX_FACTOR_ERROR`. The truth lies in
        that box, so moving the mean into it only shortens each component's error: P, left as it is,
        still bounds it (Simon, "Kalman filtering with state constraints", 2010: estimate projection).
        A slip the filter took for calibration (see _slip) otherwise drove a track factor to 0.18 and
        a wheel scale below zero.
        """
        layout, n, x = self.layout, self.noise, self._kf.x
        elapsed = max(0.0, t - self._t0)
        boxes = []
        if layout.bias is not None:
            std = math.sqrt(n.gyro_bias_std**2 + n.gyro_bias_rw**2 * elapsed)
            boxes.append((layout.bias, 0.0, CALIBRATION_SIGMAS * std))
        if layout.scale is not None:
            std = math.sqrt(n.wheel_scale_std**2 + n.wheel_scale_rw**2 * elapsed)
            boxes += [(i, 1.0, min(MAX_FACTOR_ERROR, CALIBRATION_SIGMAS * std)) for i in layout.scale]
        if layout.track is not None:
            half = min(MAX_FACTOR_ERROR, CALIBRATION_SIGMAS * n.track_width_rel_std)
            boxes.append((layout.track, 1.0, half))
        for i, mean, half in boxes:
            x[i, 0] = min(max(x[i, 0], mean - half), mean + half)

    def _considered_share(self, H: np.ndarray) -> float:
        """The part of a scalar measurement's innovation variance (H, (1, n)) that the consider states
        explain: h P_cc^-1 h^T with h its covariance with them. It is the same error at every reading
        (the consider states are never updated), so it does not average out in a sum."""
        c = self._considered
        if not c:
            return 0.0
        h = (H @ self._kf.P)[:, c]
        return float((h @ np.linalg.solve(self._kf.P[np.ix_(c, c)], h.T))[0, 0])

    def _disagree(self, t: float, y: float, s: float, persistent: float, gate: float) -> float | None:
        """The slip test of a gyro reading at t (s) with innovation y (rad/s) of variance s, of which
        `persistent` is the consider states' (`_considered_share`): None if the wheels and the gyro
        agree, else the excess ((rad/s)^2) its reading's wheels are given (see _slip).

        Two tests at the slip gate (gate): the reading's own NIS, y^2 / s (a sudden slip), and that of the
        innovations summed over the last `slip_window` s, (sum y)^2 / var(sum y). A consistent filter's
        innovations are white but for the consider states' share, which is one error seen again and
        again: var(sum y) = sum (s - persistent) + (sum sqrt(persistent))^2. On ice the disagreement
        builds up over a second or so, each reading's share of it well inside its own noise, which
        the sum of ten readings shows before the filter has taken it for calibration. The excess is
        the reading's own, or the squared mean disagreement of the window if larger; a reading outside
        the gate alone is explained by its own excess and stays out of the sums (else a spin of a few
        readings would hold the sum outside for a whole window after it).
        """
        window, span = self._gyro_window, self.config.slip_window
        if y * y / s > gate:  # a slip of its own, explained by its own excess: not for the sum
            excess: float | None = y * y - s
        else:
            window.append((t, y, s, persistent))
            excess = None
        while window and window[0][0] <= t - span + _EPS:
            window.popleft()
        if window and span > 0.0:
            total = math.fsum(w[1] for w in window)
            white = math.fsum(w[2] - w[3] for w in window)
            if total**2 / (white + math.fsum(math.sqrt(w[3]) for w in window) ** 2) > gate:
                excess = max(y * y - s, (total / len(window)) ** 2)
        return excess

    def _slip(self, reading: _Reading, pos: int, excess: float, H: np.ndarray) -> None:
        """The wheels and the gyro disagree beyond their noise: take the excess of the gyro's squared
        innovation over its variance (excess, (rad/s)^2) as slip of the reading's wheels, on the
        ground's side, the same variance on each, and re-propagate the reading (from its checkpoint,
        with its first pos measurements) with it: var = excess / |H G|^2. The gyro's innovation then
        has the variance its square shows (NIS 1), the update trusts the gyro over the wheels, and the
        calibration states, whose covariance with the wheels' readings is unchanged, learn little from
        it. A slipping wheel says little of where the body went (on ice it slides out of the bend,
        which neither wheels nor gyro see): the reading's x and y each get its whole travel as
        variance. Both stay with the reading, so a replay (a late fix) keeps them.
        """
        reading.slip_var += max(0.0, excess) / float(np.sum((H @ reading.G) ** 2))
        reading.slide_var = (0.5 * (reading.d_left + reading.d_right)) ** 2
        self._kf.x, self._kf.P = reading.x0.copy(), reading.P0.copy()
        self._propagate(reading)
        for q in reading.measurements[:pos]:
            self._apply(q, reading)

    def _gate_and_apply(
        self, m: _Measurement, reading: _Reading | None, pos: int = 0
    ) -> tuple[Status, float, np.ndarray, _Measurement]:
        """Gate m and apply it as the gate decides (see the module docstring); returns the status,
        the NIS and innovation before the update, and m as applied (with its R or P scaled). A gyro
        reading outside the gate is applied after its reading's wheels were given the slip that
        explains it (`_slip`: "deweighted")."""
        kf = self._kf
        y = m.residual(m.z, m.H @ kf.x)
        A = m.H @ kf.P @ m.H.T
        nis = float(y[:, 0] @ np.linalg.solve(A + m.R, y[:, 0]))
        if m.sensor == "gyro" and self._slip_gate is not None:
            s = float(A[0, 0] + m.R[0, 0])
            excess = self._disagree(m.t, float(y[0, 0]), s, self._considered_share(m.H), self._slip_gate)
            if excess is not None and reading is not None and reading.G is not None:
                self._slip(reading, pos, excess, m.H)
                self._apply(m, reading)
                return "deweighted", nis, y, m
        reset = self.config.gate_reset_after
        gate = self._gate.get(len(y)) if m.gated else None  # None: ungated, or no gate configured
        if gate is not None and nis > gate:
            if reset is None or self._outliers_in_a_row < reset:
                self._outliers_in_a_row += 1
                if self.config.gate_action == "reject":
                    return "rejected", nis, y, m
                m = dataclasses.replace(m, R=m.R * models.deweighting_factor(y, A, m.R, gate))
                self._apply(m, reading)
                return "deweighted", nis, y, m
            inflate = 2.0
            while inflate < 2.0**60 and y[:, 0] @ np.linalg.solve(inflate * A + m.R, y[:, 0]) > gate:
                inflate *= 2.0
            m = dataclasses.replace(m, inflate=inflate)
        if m.gated:
            self._outliers_in_a_row = 0
        self._apply(m, reading)
        return "applied", nis, y, m

    def _process(self, m: _Measurement, latency: float) -> UpdateResult:
        """Apply m in its place in time (see the module docstring), record and return what happened."""
        history = self._history
        if m.t > self._t + _EPS:
            raise EstimatorError(
                f"{m.sensor} at t = {m.t:.6f} s is ahead of the filter ({self._t:.6f} s): predict first"
            )
        if self._start is not None and abs(m.t - self._start.t0) <= _EPS:
            return self._record(m, latency, *self._insert(self._start, len(self._start.measurements), m, -1))
        if not history or m.t <= history[0].t0 + _EPS:
            return self._record(m, latency, "stale", math.nan, np.zeros((0, 1)), 0)
        j = len(history) - 1
        while history[j].t0 >= m.t - _EPS:
            j -= 1
        if m.sensor == "fix" and m.t < history[j].t1 - _EPS:
            self._split(j, m.t)
        reading = history[j]
        pos = sum(1 for q in reading.measurements if q.t <= m.t + _EPS)
        return self._record(m, latency, *self._insert(reading, pos, m, j))

    def _insert(
        self, reading: _Reading, pos: int, m: _Measurement, j: int
    ) -> tuple[Status, float, np.ndarray, int]:
        """Gate and apply m after reading j's predict (j = -1: the start) and its first pos
        measurements, then replay what follows; returns status, NIS, innovation, readings replayed."""
        history = self._history
        in_order = j == len(history) - 1 and pos == len(reading.measurements)
        if not in_order:
            self._kf.x, self._kf.P = reading.x0.copy(), reading.P0.copy()
            if j >= 0:
                self._propagate(reading)
            for q in reading.measurements[:pos]:
                self._apply(q, reading)
        status, nis, y, applied = self._gate_and_apply(m, reading, pos)
        if status in ("applied", "deweighted"):  # replays re-apply it as it was applied
            reading.measurements.insert(pos, applied)
            pos += 1
        if in_order:
            return status, nis, y, 0
        for q in reading.measurements[pos:]:
            self._apply(q, reading)
        for later in history[j + 1 :]:
            later.x0, later.P0 = self._kf.x.copy(), self._kf.P.copy()
            self._propagate(later)
            for q in later.measurements:
                self._apply(q, later)
        return status, nis, y, len(history) - max(j, 0)

    def _record(
        self, m: _Measurement, latency: float, status: Status, nis: float, y: np.ndarray, replayed: int
    ) -> UpdateResult:
        result = UpdateResult(m.sensor, m.t, status, nis, tuple(float(v) for v in y[:, 0]), latency, replayed)
        self._stats[m.sensor] = self._stats[m.sensor].add(result)
        return result

    def _split(self, j: int, t: float) -> None:
        """Cut reading j at t into two, travel and variance shared in proportion to time; the counts'
        errors stay with the second piece (the first ends at no count). The second piece's
        checkpoint is a placeholder: the replay that follows every split rewrites it.
        """
        r = self._history[j]
        a = (t - r.t0) / (r.t1 - r.t0)
        before = [q for q in r.measurements if q.t <= t]
        after = [q for q in r.measurements if q.t > t]
        pieces = []
        for t0, t1, share, kept, closes in ((r.t0, t, a, before, False), (t, r.t1, 1.0 - a, after, r.closes)):
            d_l, d_r, v_l, v_r, slip, slide = (
                share * v for v in (r.d_left, r.d_right, r.var_left, r.var_right, r.slip_var, r.slide_var)
            )
            pieces.append(_Reading(t0, t1, d_l, d_r, v_l, v_r, r.x0, r.P0, kept, closes, slip, slide))
        self._history[j : j + 1] = pieces
