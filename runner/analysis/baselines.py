"""Baselines: bless the metrics of a run, and check a later run against them within tolerances.

A baseline file `baselines/<scenario name>.json` holds, per robot and metric, the median and the
90th percentile over the scenario's seeds (one seed: both are the value). A check passes when every
statistic is within `abs + rel * |baseline|` of the baseline, in the direction that counts: error
and time metrics may only grow that much (shrinking is an improvement), `min_robot_distance` and
`nees_in_95` may only shrink that much, and every other metric (g, NEES, counts) may move either way.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runner.analysis.registry import METRICS, Tolerance
from runner.results import write_atomically

BASELINE_VERSION = 1


def summarise(runs: list[dict]) -> dict:
    """Median and 90th percentile of every numeric metric over the metrics of several seeds.

    A metric that is null in any seed (a run that never settled) summarises to null.
    """
    first = runs[0]
    out = {"robots": {}, "scenario": {}}
    for robot in first["robots"]:
        out["robots"][robot] = {
            metric: _stats([run["robots"][robot][metric] for run in runs])
            for metric, value in first["robots"][robot].items()
            if metric != "disturbances" and (value is None or isinstance(value, (int, float)))
        }
    out["scenario"]["min_robot_distance"] = _stats([run["min_robot_distance"] for run in runs])
    return out


def _stats(values: list) -> dict | None:
    if any(v is None for v in values):
        return None
    return {"median": float(np.median(values)), "p90": float(np.percentile(values, 90))}


def write_baseline(path: Path, name: str, seeds: int, summary: dict) -> None:
    """Write baselines/<name>.json (atomically)."""
    content = {"version": BASELINE_VERSION, "scenario": name, "seeds": seeds, **summary}
    path.parent.mkdir(parents=True, exist_ok=True)

    def write(tmp: Path) -> None:
        tmp.write_text(json.dumps(content, indent=2, sort_keys=True) + "\n", encoding="utf-8")

    write_atomically(path, write)


@dataclass(frozen=True)
class Comparison:
    """One statistic of one metric against its baseline."""

    robot: str | None
    metric: str
    statistic: str
    baseline: float | None
    now: float | None
    allowed: str
    passed: bool

    def line(self) -> str:
        who = f"{self.robot}: " if self.robot else ""
        fmt = lambda v: "null" if v is None else f"{v:.6g}"  # noqa: E731
        verdict = "ok" if self.passed else "REGRESSION"
        return (
            f"{who}{self.metric} ({self.statistic}): baseline {fmt(self.baseline)}, now {fmt(self.now)}, "
            f"allowed {self.allowed}: {verdict}"
        )


def compare(baseline: dict, summary: dict, tolerances: dict) -> list[Comparison]:
    """Compare a summary (see `summarise`) with a baseline file's content.

    With one seed the median is the value and the 90th percentile adds nothing: only the median is compared.
    """
    statistics = ("median",) if baseline["seeds"] == 1 else ("median", "p90")
    out = []
    pairs = [(None, "min_robot_distance", baseline["scenario"].get("min_robot_distance"),
              summary["scenario"].get("min_robot_distance"))]  # fmt: skip
    for robot, metrics in baseline["robots"].items():
        now = summary["robots"].get(robot, {})
        pairs += [(robot, metric, stats, now.get(metric)) for metric, stats in metrics.items()]
    for robot, metric, base, now in pairs:
        if base is None and now is None:
            continue
        tolerance = tolerances.get(metric) or METRICS[metric].tolerance
        for statistic in statistics:
            b = None if base is None else base[statistic]
            n = None if now is None else now[statistic]
            out.append(_judge(robot, metric, statistic, b, n, tolerance))
    return out


def _judge(robot, metric, statistic, base, now, tolerance: Tolerance) -> Comparison:
    if base is None or now is None:
        # null means "never" (settled): from a number to null is worse, from null to a number better
        worse = now is None if METRICS[metric].better == "lower" else base is None
        return Comparison(robot, metric, statistic, base, now, "a value on both sides", not worse)
    slack = tolerance.abs + tolerance.rel * abs(base)
    better = METRICS[metric].better
    if better == "lower":
        allowed, passed = f"<= {base + slack:.6g}", now <= base + slack
    elif better == "higher":
        allowed, passed = f">= {base - slack:.6g}", now >= base - slack
    else:
        allowed, passed = f"{base:.6g} +- {slack:.3g}", abs(now - base) <= slack
    return Comparison(robot, metric, statistic, base, now, allowed, bool(passed) and math.isfinite(now))
