"""Monte Carlo consistency of an estimator over the seeds of one scenario variant. Pure numpy.

Bar-Shalom, Li and Kirubarajan, *Estimation with Applications to Tracking and Navigation*, sec. 5.4:
over N independent runs the ensemble-average NEES at tick k, eps_bar(k) = (1/N) sum_i eps_i(k), has
N eps_bar(k) ~ chi2(N dof) for a consistent filter, so its two-sided 95 % interval is
[chi2.ppf(0.025, N dof), chi2.ppf(0.975, N dof)] / N (`average_chi2_bounds`). NEES is taken on the
3-dof pose (x, y, theta), on position alone (2 dof) and on heading alone (1 dof), each with its own
block of the recorded covariance.

NIS per sensor: at tick k the average over the runs that had that sensor's updates there (the fix
NIS of every gated fix, applied or rejected; the gyro's mean NIS per tick), with the bounds for that
many runs. Innovations of a consistent filter are white in time, so the time average over all M
samples after settling (M = total count over runs and ticks) is bounded by the same formula with M.

Settling: the ticks with t >= `settle_time` (default `SETTLE_TIME`, 5 s: the first fixes, at 1 Hz,
have pulled the estimate in and the scale and bias states have seen a few turns of the wheels). The
metrics (`ensemble_metrics`): per NEES kind the share of those ticks whose ensemble average lies
inside its bounds and its time average there; per sensor the time-average NIS and its bounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runner.core.geometry import wrap_angle
from runner.estimation.ekf_models import average_chi2_bounds
from runner.trace.record import RobotTrace

#: s: ticks before this are left out of the shares and time averages (see the module docstring).
SETTLE_TIME = 5.0
#: NEES kinds: name -> (state indices of (x, y, theta), degrees of freedom).
NEES_KINDS = {"pose": ((0, 1, 2), 3), "position": ((0, 1), 2), "heading": ((2,), 1)}
#: NIS per sensor: name -> (trace column, degrees of freedom, columns counting the samples it averages).
NIS_SENSORS = {
    "fix": ("estimator.fix_nis", 2, ("estimator.fix_applied", "estimator.fix_rejected")),
    "gyro": ("estimator.gyro_nis", 1, ("estimator.gyro_applied",)),
}

_COV = {(0, 0): "P_xx", (0, 1): "P_xy", (1, 1): "P_yy", (2, 2): "P_tt", (0, 2): "P_xt", (1, 2): "P_yt"}


def estimation_errors(robot: RobotTrace) -> tuple[np.ndarray, np.ndarray]:
    """Per tick: e = estimate - truth, shape (ticks, 3), heading wrapped; P, shape (ticks, 3, 3)."""
    e = np.column_stack(
        [
            robot["x_est"] - robot["x"],
            robot["y_est"] - robot["y"],
            wrap_angle(robot["theta_est"] - robot["theta"]),
        ]
    )
    P = np.empty((len(e), 3, 3))
    for (i, j), name in _COV.items():
        P[:, i, j] = P[:, j, i] = robot[name]
    return e, P


def nees_per_tick(robot: RobotTrace, kind: str = "pose") -> np.ndarray:
    """NEES e_s^T P_s^-1 e_s of the sub-state `kind` (see NEES_KINDS) at every tick, shape (ticks,);
    NaN at a tick whose covariance is not positive definite (singular, or not recorded)."""
    idx = list(NEES_KINDS[kind][0])
    e, P = estimation_errors(robot)
    e, P = e[:, idx], P[:, idx][:, :, idx]
    det = np.linalg.det(P)
    ok = np.isfinite(det) & (det > 0.0)
    nees = np.full(len(e), np.nan)
    nees[ok] = np.einsum("ki,ki->k", e[ok], np.linalg.solve(P[ok], e[ok][:, :, None])[:, :, 0])
    return nees


@dataclass(frozen=True)
class Ensemble:
    """One robot's consistency over N runs of a variant, on the common ticks t (s), shape (ticks,).

    nees[kind]: ensemble-average NEES per tick; nees_bounds[kind]: (lo, hi) for N runs.
    nis[sensor]: per tick the average NIS over the runs with a sample there (NaN where none);
    nis_count[sensor]: samples averaged per tick; nis_bounds[sensor]: (lo, hi) per tick for that count.
    nis_mean / nis_mean_bounds: the time average over every sample after settling and its bounds.
    """

    robot: str
    runs: int
    settle_time: float
    t: np.ndarray
    nees: dict[str, np.ndarray]
    nees_bounds: dict[str, tuple[float, float]]
    nis: dict[str, np.ndarray]
    nis_count: dict[str, np.ndarray]
    nis_bounds: dict[str, tuple[np.ndarray, np.ndarray]]
    nis_mean: dict[str, float]
    nis_mean_bounds: dict[str, tuple[float, float]]

    @property
    def settled(self) -> np.ndarray:
        """Mask of the ticks after the settling time."""
        return self.t >= self.settle_time - 1e-9


def ensemble(robots: list[RobotTrace], settle_time: float = SETTLE_TIME) -> Ensemble:
    """The ensemble statistics of one robot's traces from N runs (same robot, different seeds).

    Runs may differ in length (a run that ended early): only the ticks all of them have are used.
    """
    if not robots:
        raise ValueError("no runs to average")
    ticks = min(len(r["t"]) for r in robots)
    t = robots[0]["t"][:ticks]
    runs = len(robots)
    nees, nees_bounds = {}, {}
    for kind, (_, dof) in NEES_KINDS.items():
        nees[kind] = np.mean([nees_per_tick(r, kind)[:ticks] for r in robots], axis=0)
        lo, hi = average_chi2_bounds(runs, dof)
        nees_bounds[kind] = (float(lo), float(hi))
    settled = t >= settle_time - 1e-9
    nis, nis_count, nis_bounds, nis_mean, nis_mean_bounds = {}, {}, {}, {}, {}
    for sensor, (column, dof, counted) in NIS_SENSORS.items():
        values = np.array([r.get(column)[:ticks] for r in robots])
        counts = [sum(np.nan_to_num(r.get(c)[:ticks]) for c in counted) for r in robots]
        weights = np.array(counts) * np.isfinite(values)
        total = np.sum(np.nan_to_num(values) * weights, axis=0)
        count = np.sum(weights, axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            nis[sensor] = np.where(count > 0, total / count, np.nan)
        nis_count[sensor] = count
        nis_bounds[sensor] = average_chi2_bounds(count, dof)
        m = float(np.sum(count[settled]))
        nis_mean[sensor] = float(np.sum(total[settled]) / m) if m else float("nan")
        lo, hi = average_chi2_bounds(m, dof)
        nis_mean_bounds[sensor] = (float(lo), float(hi))
    return Ensemble(
        robots[0].name, runs, settle_time, t, nees, nees_bounds, nis, nis_count, nis_bounds, nis_mean,
        nis_mean_bounds,
    )  # fmt: skip


def ensemble_metrics(ens: Ensemble) -> dict:
    """The registry's ensemble metrics of one robot (see `runner.analysis.registry`, scope "ensemble")."""
    s = ens.settled
    out: dict = {"runs": ens.runs, "settle_time": ens.settle_time}
    for kind in NEES_KINDS:
        lo, hi = ens.nees_bounds[kind]
        values = ens.nees[kind][s]
        inside = float(np.mean((values >= lo) & (values <= hi))) if values.size else None
        out[f"ensemble_{kind}_nees_in_95"] = inside  # None: the runs end before they settle
        out[f"ensemble_{kind}_nees_mean"] = float(np.mean(values)) if values.size else None
        out[f"ensemble_{kind}_nees_bounds"] = [lo, hi]
    for sensor in NIS_SENSORS:
        mean = ens.nis_mean[sensor]
        lo, hi = ens.nis_mean_bounds[sensor]
        out[f"ensemble_{sensor}_nis_mean"] = None if not np.isfinite(mean) else mean
        out[f"ensemble_{sensor}_nis_bounds"] = None if not np.isfinite(lo) else [lo, hi]
    return out


def has_covariance(robot: RobotTrace) -> bool:
    """Whether the robot's estimator recorded a covariance (the EKF does; truth and odometry do not)."""
    return bool(np.all(np.isfinite(robot["P_xx"])))
