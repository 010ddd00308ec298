"""Metrics computed from a Trace (never inside the loop). Pure numpy.

Per robot, all from the true pose against the reference (SI units):
- position error e_p(t) = |(x_ref, y_ref) - (x, y)| (m); heading error = wrap(theta_ref - theta) (rad)
- rms_position_error, max_position_error, final_position_error (m); iae_position_error, the sum of
  e_p times the control period (m s); rms_heading_error (rad)
- settling_time (s): the first tick time after which e_p stays below `metrics.settle_tolerance`
  (default 0.02 m) to the end of the run; null if the last tick is not below it
- g_final, g_min_seen, g_max_seen: the gain used for the last command, and its extremes
- g_settling_time (s): the first tick time after which g stays within `metrics.g_settle_tolerance`
  (default 1 %) of g_final; g_bound_hits: ticks at which eq 23 was clipped to g_min or g_max; all
  from what the adaptive controller records (`controller.g`, `controller.g_bound`), null for a
  controller that records no g
- estimation (the believed pose against the truth): rms_estimation_error, final_estimation_error (m),
  final_heading_estimation_error (rad); for odometry, the final values are its drift;
  rms_odometry_error, final_odometry_error (m): the same for odometry alone on the same encoder
  readings (the trace's x_odo, y_odo), what an estimator has to beat; null in traces without them
- rms_heading_estimation_error (rad); with an estimator that has a covariance (the EKF): mean_nees,
  the average NEES of (x, y, theta) against the truth, nees_in_95, the share of ticks whose NEES lies
  inside the two-sided 95 % chi-square(3) interval, both over the ticks from the settling time
  (`consistency.SETTLE_TIME`, 5 s) on as the ensemble figures are (null if the run ends before it),
  fixes_applied, fixes_rejected (by the gate),
  fixes_deweighted (outside the gate, applied with their noise scaled up; null in older traces),
  fixes_stale (older than the filter's history), mean_fix_nis (over every gated fix, applied or
  rejected) and mean_gyro_nis (a consistent filter has them near 2 and 1); null without one
- disturbances: for each one that started on the robot, its time, label, the peak position error
  from its start to the next disturbance's start (or the end), and the recovery time: from its start
  until the position error is back below `metrics.settle_tolerance` for good within that stretch
  (0 if it never left; null if it did not come back), and `window_cut_short`: whether a null
  recovery time is the next disturbance's doing (its start ended the stretch before the error came
  back: not known) rather than the robot's (still above at the end of the run: never recovered)
- commands_dropped: ticks whose command the control link lost
- recorded: for each column a plug-in records (`controller.<name>`, `estimator.<name>`), the min,
  max and final (the last) of its finite values, as recorded (SI); null without a finite value.
  Criteria on a recorded column are judged from it (runner.analysis.criteria); baselines ignore it

Scenario-wide: min_robot_distance (m), the smallest distance between two robots' axle midpoints
over the common ticks (null with one robot).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from runner.analysis.consistency import SETTLE_TIME, has_covariance, nees_per_tick
from runner.analysis.criteria import is_recorded
from runner.analysis.registry import ROBOT_METRICS, units
from runner.core.geometry import wrap_angle
from runner.trace.record import RobotTrace, Trace

#: The keys of a robot's entry in metrics.json: the registry's robot metrics, then its disturbances.
ROBOT_KEYS = ROBOT_METRICS + ("disturbances",)


def settling_time(t: np.ndarray, inside: np.ndarray) -> float | None:
    """First t[k] such that inside[k:] are all true; None when the last sample is outside."""
    if len(inside) == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[0] if len(outside) == 0 else t[outside[-1] + 1])


def robot_metrics(
    robot: RobotTrace, ts: float, settle_tolerance: float, g_tolerance: float, events: Sequence[dict] = ()
) -> dict:
    """The metrics of one robot (see the module docstring for definitions); None before its first tick."""
    t = robot["t"]
    if len(t) == 0:
        return {**dict.fromkeys(ROBOT_KEYS), "recorded": recorded_extremes(robot)}
    position_error = np.hypot(robot["x_ref"] - robot["x"], robot["y_ref"] - robot["y"])
    heading_error = wrap_angle(robot["theta_ref"] - robot["theta"])
    return {
        "rms_position_error": float(np.sqrt(np.mean(position_error**2))),
        "max_position_error": float(np.max(position_error)),
        "final_position_error": float(position_error[-1]),
        "iae_position_error": float(np.sum(position_error) * ts),
        "rms_heading_error": float(np.sqrt(np.mean(heading_error**2))),
        "settling_time": settling_time(t, position_error < settle_tolerance),
        **gain_metrics(robot, g_tolerance),
        **estimation_metrics(robot),
        "commands_dropped": int(np.nansum(robot["cmd_dropped"])),
        "disturbances": disturbance_metrics(t, position_error, settle_tolerance, events),
        "recorded": recorded_extremes(robot),
    }


def recorded_extremes(robot: RobotTrace) -> dict[str, dict]:
    """{column: {min, max, final}} of each plug-in column's finite values (None without one)."""
    out = {}
    for column in robot.columns:
        if is_recorded(column):
            values = robot[column][np.isfinite(robot[column])]
            found = len(values) > 0
            out[column] = {
                key: float(pick(values)) if found else None
                for key, pick in (("min", np.min), ("max", np.max), ("final", lambda v: v[-1]))
            }
    return out


def gain_metrics(robot: RobotTrace, g_tolerance: float) -> dict:
    """The adaptive gain's metrics, from the controller's recorded g; null without one."""
    g, bound = robot.get("controller.g"), robot.get("controller.g_bound")
    if not np.all(np.isfinite(g)):
        return dict.fromkeys(("g_final", "g_min_seen", "g_max_seen", "g_settling_time", "g_bound_hits"))
    return {
        "g_final": float(g[-1]),
        "g_min_seen": float(np.min(g)),
        "g_max_seen": float(np.max(g)),
        "g_settling_time": settling_time(robot["t"], np.abs(g - g[-1]) <= g_tolerance * abs(g[-1])),
        "g_bound_hits": int(np.count_nonzero(bound)),
    }


def estimation_metrics(robot: RobotTrace) -> dict:
    """How far the believed pose was from the truth, and how consistent the estimator's covariance was."""
    error = np.hypot(robot["x_est"] - robot["x"], robot["y_est"] - robot["y"])
    heading = wrap_angle(robot["theta_est"] - robot["theta"])
    odometry = np.hypot(robot["x_odo"] - robot["x"], robot["y_odo"] - robot["y"])
    out = {
        "rms_estimation_error": float(np.sqrt(np.mean(error**2))),
        "rms_heading_estimation_error": float(np.sqrt(np.mean(heading**2))),
        "final_estimation_error": float(error[-1]),
        "final_heading_estimation_error": float(abs(heading[-1])),
        "rms_odometry_error": _nan_to_none(np.sqrt(np.mean(odometry**2))),
        "final_odometry_error": _nan_to_none(odometry[-1]),
        **dict.fromkeys(CONSISTENCY_METRICS),
    }
    if has_covariance(robot):
        nees = per_tick_nees(robot)[robot["t"] >= SETTLE_TIME - 1e-9]
        from scipy.stats import chi2  # scipy loads in ~0.5 s: only for a run with a covariance

        low, high = chi2.ppf([0.025, 0.975], 3)
        out.update(
            mean_nees=_nan_to_none(np.mean(nees)) if len(nees) else None,
            nees_in_95=float(np.mean((nees >= low) & (nees <= high))) if len(nees) else None,
            fixes_applied=_count(robot.get("estimator.fix_applied")),
            fixes_rejected=_count(robot.get("estimator.fix_rejected")),
            fixes_deweighted=_count(robot.get("estimator.fix_deweighted")),  # NaN in traces before format 4
            fixes_stale=_count(robot.get("estimator.fix_stale")),
            mean_fix_nis=_finite_mean(robot.get("estimator.fix_nis")),
            mean_gyro_nis=_finite_mean(robot.get("estimator.gyro_nis")),
        )
    return out


CONSISTENCY_METRICS = (
    "mean_nees",
    "nees_in_95",
    "fixes_applied",
    "fixes_rejected",
    "fixes_deweighted",
    "fixes_stale",
    "mean_fix_nis",
    "mean_gyro_nis",
)


def per_tick_nees(robot: RobotTrace) -> np.ndarray:
    """NEES of (x, y, theta) at every tick, from the recorded estimate, covariance and truth."""
    return nees_per_tick(robot, "pose")


def _count(values: np.ndarray) -> int | None:
    """The sum of per-tick counts; None where the estimator did not record them (NaN)."""
    total = np.sum(values)
    return None if not np.isfinite(total) else int(total)


def _finite_mean(values: np.ndarray) -> float | None:
    """The mean of the finite values, None without any."""
    return _nan_to_none(np.nanmean(values) if np.any(np.isfinite(values)) else np.nan)


def _nan_to_none(value: float) -> float | None:
    return None if not np.isfinite(value) else float(value)


def disturbance_metrics(
    t: np.ndarray, error: np.ndarray, tolerance: float, events: Sequence[dict]
) -> list[dict]:
    """Peak error and recovery time after each disturbance start (events of one robot, in time order)."""
    starts = [e for e in events if e["phase"] == "start"]
    out = []
    for i, event in enumerate(starts):
        end = starts[i + 1]["t"] if i + 1 < len(starts) else np.inf
        stretch = (t >= event["t"]) & (t < end)
        if not np.any(stretch):
            continue
        settled = settling_time(t[stretch], error[stretch] < tolerance)
        out.append(
            {
                "t": event["t"],
                "kind": event["kind"],
                "label": event["label"],
                "peak_position_error": float(np.max(error[stretch])),
                "recovery_time": None if settled is None else max(0.0, settled - event["t"]),
                "window_cut_short": settled is None and end != np.inf,
            }
        )
    return out


def min_robot_distance(trace: Trace) -> float | None:
    """Smallest distance between any two robots over the ticks they share (None with one robot, or when
    no two robots share a tick: a run stopped by a guard before some robot's first tick)."""
    best = None
    for i, a in enumerate(trace.robots):
        for b in trace.robots[i + 1 :]:
            _, ia, ib = np.intersect1d(np.round(a["t"], 9), np.round(b["t"], 9), return_indices=True)
            if len(ia) == 0:
                continue
            d = float(np.min(np.hypot(a["x"][ia] - b["x"][ib], a["y"][ia] - b["y"][ib])))
            best = d if best is None else min(best, d)
    return best


def compute_metrics(trace: Trace) -> dict:
    """metrics.json content: per-robot metrics and their units. Deterministic for a deterministic trace."""
    config = trace.scenario["metrics"]
    specs = {r["name"]: r for r in trace.scenario["robots"]}
    return {
        "scenario": trace.scenario["name"],
        "units": units(),
        "robots": {
            robot.name: robot_metrics(
                robot,
                specs[robot.name]["controller"]["Ts"],
                config["settle_tolerance"],
                config["g_settle_tolerance"],
                [e for e in trace.events if e["robot"] == robot.name],
            )
            for robot in trace.robots
        },
        "min_robot_distance": min_robot_distance(trace),
        "failure": trace.failure,
    }
