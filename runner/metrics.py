"""Metrics computed from a Trace (never inside the loop). Pure numpy.

Per robot, all from the true pose against the reference (SI units):
- position error e_p(t) = |(x_ref, y_ref) - (x, y)| (m); heading error = wrap(theta_ref - theta) (rad)
- rms_position_error, max_position_error, final_position_error (m); iae_position_error, the sum of
  e_p times the control period (m s); rms_heading_error (rad)
- settling_time (s): the first tick time after which e_p stays below `metrics.settle_tolerance`
  (default 0.02 m) to the end of the run; null if the last tick is not below it
- g_final, g_min_seen, g_max_seen: the gain used for the last command, and its extremes
- g_settling_time (s): the first tick time after which g stays within `metrics.g_settle_tolerance`
  (default 1 %) of g_final; g_bound_hits: ticks at which eq 23 was clipped to g_min or g_max
"""

from __future__ import annotations

import numpy as np

from runner.geometry import wrap_angle
from runner.trace import RobotTrace, Trace

UNITS = {
    "rms_position_error": "m",
    "max_position_error": "m",
    "final_position_error": "m",
    "iae_position_error": "m s",
    "rms_heading_error": "rad",
    "settling_time": "s",
    "g_final": "1",
    "g_min_seen": "1",
    "g_max_seen": "1",
    "g_settling_time": "s",
    "g_bound_hits": "ticks",
}


def settling_time(t: np.ndarray, inside: np.ndarray) -> float | None:
    """First t[k] such that inside[k:] are all true; None when the last sample is outside."""
    if len(inside) == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[0] if len(outside) == 0 else t[outside[-1] + 1])


def robot_metrics(robot: RobotTrace, ts: float, settle_tolerance: float, g_tolerance: float) -> dict:
    """The metrics of one robot (see the module docstring for definitions)."""
    t = robot["t"]
    position_error = np.hypot(robot["x_ref"] - robot["x"], robot["y_ref"] - robot["y"])
    heading_error = wrap_angle(robot["theta_ref"] - robot["theta"])
    g = robot["g"]
    return {
        "rms_position_error": float(np.sqrt(np.mean(position_error**2))),
        "max_position_error": float(np.max(position_error)),
        "final_position_error": float(position_error[-1]),
        "iae_position_error": float(np.sum(position_error) * ts),
        "rms_heading_error": float(np.sqrt(np.mean(heading_error**2))),
        "settling_time": settling_time(t, position_error < settle_tolerance),
        "g_final": float(g[-1]),
        "g_min_seen": float(np.min(g)),
        "g_max_seen": float(np.max(g)),
        "g_settling_time": settling_time(t, np.abs(g - g[-1]) <= g_tolerance * abs(g[-1])),
        "g_bound_hits": int(np.count_nonzero(robot["g_bound"])),
    }


def compute_metrics(trace: Trace) -> dict:
    """metrics.json content: per-robot metrics and their units. Deterministic for a deterministic trace."""
    config = trace.scenario["metrics"]
    specs = {r["name"]: r for r in trace.scenario["robots"]}
    return {
        "scenario": trace.scenario["name"],
        "units": UNITS,
        "robots": {
            robot.name: robot_metrics(
                robot,
                specs[robot.name]["controller"]["Ts"],
                config["settle_tolerance"],
                config["g_settle_tolerance"],
            )
            for robot in trace.robots
        },
    }
