"""The metric registry: every fact about a metric in one place.

Metrics, criteria, baselines, reports, the scenario schema and the docs' metric reference all read this
table, so a new metric is one entry here (and its computation in `metrics`). It imports nothing
heavy: the schema loads it to know which names `criteria:` and `tolerances:` may use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import Field, NonNegativeFloat

from runner.core.config import Strict

Better = Literal["lower", "higher", "either"]
Scope = Literal["robot", "scenario", "disturbance", "ensemble"]
NullMeans = Literal["never", "not applicable"]


class Tolerance(Strict):
    """How far a metric may move from its baseline: abs (in the metric's unit) + rel * |baseline|."""

    abs: NonNegativeFloat = Field(0.0, description="absolute tolerance, the metric's unit")
    rel: NonNegativeFloat = Field(0.0, description="relative tolerance, fraction of the baseline")


@dataclass(frozen=True)
class MetricInfo:
    """One metric: its unit, which way is better, its default baseline tolerance, scope and meaning.

    `better` decides regressions: "lower" may only grow by the tolerance (shrinking is an improvement),
    "higher" may only shrink by it, "either" may move by it both ways. `null_means` says what a null
    value is, for a baseline check: "never" (the event never happened: worse than any number),
    "not applicable" (nothing to measure: null on one side only is a change of set-up, a failure);
    None: null is no legitimate outcome (no ticks), and a null on either side fails.
    """

    name: str
    unit: str
    better: Better
    tolerance: Tolerance
    scope: Scope
    description: str
    null_means: NullMeans | None = None


def _tol(abs_: float, rel: float) -> Tolerance:
    return Tolerance(abs=abs_, rel=rel)


_ERROR = _tol(0.002, 0.05)
_OTHER = _tol(1e-3, 0.05)
_GAIN = _tol(0.05, 0.01)
_TIME = _tol(0.25, 0.05)

_TABLE = (
    (
        "rms_position_error",
        "m",
        "lower",
        _ERROR,
        "robot",
        "RMS of the true position error against the reference",
    ),
    ("max_position_error", "m", "lower", _tol(0.005, 0.05), "robot", "largest true position error"),
    (
        "final_position_error",
        "m",
        "lower",
        _tol(0.005, 0.10),
        "robot",
        "true position error at the last tick",
    ),
    (
        "iae_position_error",
        "m s",
        "lower",
        _tol(0.01, 0.05),
        "robot",
        "integral of the true position error over time (sum of error x Ts)",
    ),
    (
        "rms_heading_error",
        "rad",
        "lower",
        _tol(0.005, 0.05),
        "robot",
        "RMS of the wrapped true heading error",
    ),
    (
        "settling_time",
        "s",
        "lower",
        _TIME,
        "robot",
        "first tick time after which the true position error stays below metrics.settle_tolerance;"
        " null if never",
        "never",
    ),
    ("g_final", "1/m^2", "either", _GAIN, "robot", "the gain g used for the last command (eq 15: 1/m^2)"),
    ("g_min_seen", "1/m^2", "either", _GAIN, "robot", "smallest g used"),
    ("g_max_seen", "1/m^2", "either", _GAIN, "robot", "largest g used"),
    (
        "g_settling_time",
        "s",
        "lower",
        _TIME,
        "robot",
        "first tick time after which g stays within metrics.g_settle_tolerance of g_final",
        "never",
    ),
    ("g_bound_hits", "ticks", "lower", _OTHER, "robot", "ticks at which eq 23 was clipped to g_min or g_max"),
    (
        "rms_estimation_error",
        "m",
        "lower",
        _OTHER,
        "robot",
        "RMS distance of the believed position from the truth",
    ),
    (
        "rms_heading_estimation_error",
        "rad",
        "lower",
        _OTHER,
        "robot",
        "RMS of the wrapped heading error of the believed pose",
    ),
    (
        "final_estimation_error",
        "m",
        "lower",
        _OTHER,
        "robot",
        "distance of the believed position from the truth at the last tick (odometry: its drift)",
    ),
    (
        "final_heading_estimation_error",
        "rad",
        "lower",
        _OTHER,
        "robot",
        "heading error of the believed pose at the last tick",
    ),
    (
        "rms_odometry_error",
        "m",
        "lower",
        _OTHER,
        "robot",
        "RMS distance from the truth of odometry alone on the same encoder readings (what an"
        " estimator has to beat)",
        "not applicable",
    ),
    (
        "final_odometry_error",
        "m",
        "lower",
        _OTHER,
        "robot",
        "distance from the truth of odometry alone on the same encoder readings at the last tick",
        "not applicable",
    ),
    (
        "mean_nees",
        "1",
        "either",
        _OTHER,
        "robot",
        "average NEES of (x, y, theta) against the truth over the ticks after the settling time"
        " (5 s, as the ensemble figures; 3 for a consistent filter); null without a covariance or"
        " in a run shorter than that",
        "not applicable",
    ),
    (
        "nees_in_95",
        "1",
        "higher",
        _OTHER,
        "robot",
        "share of the ticks after the settling time (5 s) whose NEES lies inside the two-sided 95 %"
        " chi-square(3) interval",
        "not applicable",
    ),
    (
        "fixes_applied",
        "fixes",
        "either",
        _OTHER,
        "robot",
        "position fixes the estimator applied",
        "not applicable",
    ),
    (
        "fixes_rejected",
        "fixes",
        "lower",
        _OTHER,
        "robot",
        "position fixes the estimator's gate rejected",
        "not applicable",
    ),
    (
        "fixes_deweighted",
        "fixes",
        "lower",
        _OTHER,
        "robot",
        "position fixes outside the gate applied with their noise scaled to put them on it (counted in"
        " fixes_applied)",
        "not applicable",
    ),
    (
        "fixes_stale",
        "fixes",
        "lower",
        _OTHER,
        "robot",
        "position fixes older than the estimator's history (not applied; see history_duration)",
        "not applicable",
    ),
    (
        "mean_fix_nis",
        "1",
        "either",
        _OTHER,
        "robot",
        "average NIS of the gated fixes, applied or rejected (2 for a consistent filter)",
        "not applicable",
    ),
    (
        "mean_gyro_nis",
        "1",
        "either",
        _OTHER,
        "robot",
        "average NIS of the applied gyro readings (1 for a consistent filter)",
        "not applicable",
    ),
    ("commands_dropped", "ticks", "lower", _OTHER, "robot", "ticks whose command the control link lost"),
    (
        "ensemble_pose_nees_in_95",
        "1",
        "higher",
        _OTHER,
        "ensemble",
        "share of ticks after the settling time whose ensemble-average pose NEES lies inside its 95 %"
        " bounds for N runs; null when the runs end before the settling time",
        "not applicable",
    ),
    (
        "ensemble_pose_nees_mean",
        "1",
        "either",
        _OTHER,
        "ensemble",
        "time average after the settling time of the ensemble-average pose NEES (3 if consistent);"
        " null when the runs end before the settling time",
        "not applicable",
    ),
    (
        "ensemble_position_nees_in_95",
        "1",
        "higher",
        _OTHER,
        "ensemble",
        "share of ticks after the settling time whose ensemble-average position NEES lies inside its 95 %"
        " bounds for N runs; null when the runs end before the settling time",
        "not applicable",
    ),
    (
        "ensemble_position_nees_mean",
        "1",
        "either",
        _OTHER,
        "ensemble",
        "time average after the settling time of the ensemble-average position NEES (2 if consistent);"
        " null when the runs end before the settling time",
        "not applicable",
    ),
    (
        "ensemble_heading_nees_in_95",
        "1",
        "higher",
        _OTHER,
        "ensemble",
        "share of ticks after the settling time whose ensemble-average heading NEES lies inside its 95 %"
        " bounds for N runs; null when the runs end before the settling time",
        "not applicable",
    ),
    (
        "ensemble_heading_nees_mean",
        "1",
        "either",
        _OTHER,
        "ensemble",
        "time average after the settling time of the ensemble-average heading NEES (1 if consistent);"
        " null when the runs end before the settling time",
        "not applicable",
    ),
    (
        "ensemble_fix_nis_mean",
        "1",
        "either",
        _OTHER,
        "ensemble",
        "average fix NIS over every run and tick after the settling time (2 if consistent)",
    ),
    (
        "ensemble_gyro_nis_mean",
        "1",
        "either",
        _OTHER,
        "ensemble",
        "average gyro NIS over every run and tick after the settling time (1 if consistent)",
    ),
    (
        "peak_position_error",
        "m",
        "lower",
        _ERROR,
        "disturbance",
        "largest true position error from a disturbance's start to the next one's (or the end)",
    ),
    (
        "recovery_time",
        "s",
        "lower",
        _TIME,
        "disturbance",
        "time from a disturbance's start until the error is back below metrics.settle_tolerance for good"
        " within its window (to the next disturbance's start, or the end); null if still above it when"
        " the window ended: `window_cut_short` says whether the next disturbance cut it short (true:"
        " not known) or the run ended (false: never recovered)",
        "never",
    ),
    (
        "min_robot_distance",
        "m",
        "higher",
        _tol(0.01, 0.05),
        "scenario",
        "smallest distance between two robots' axle midpoints over their common ticks; null with one robot",
        "not applicable",
    ),
)

#: Every metric by name, in metrics.json order.
METRICS: dict[str, MetricInfo] = {row[0]: MetricInfo(*row) for row in _TABLE}

#: Per-robot metrics (metrics.json's `robots.<name>` keys besides `disturbances`), in order.
ROBOT_METRICS = tuple(name for name, m in METRICS.items() if m.scope == "robot")
#: Monte Carlo consistency metrics of a robot over a variant's seeds (runner.analysis.consistency).
ENSEMBLE_METRICS = tuple(name for name, m in METRICS.items() if m.scope == "ensemble")
#: Metrics of the whole scenario.
SCENARIO_METRICS = tuple(name for name, m in METRICS.items() if m.scope == "scenario")
#: Metrics a criterion or a tolerance may name.
CHECKABLE_METRICS = ROBOT_METRICS + SCENARIO_METRICS


def units() -> dict[str, str]:
    """metrics.json's `units`: every metric's unit."""
    return {name: m.unit for name, m in METRICS.items()}
