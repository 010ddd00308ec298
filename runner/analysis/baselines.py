"""Baselines: bless the metrics of a run, and check a later run against them within tolerances.

A baseline file `baselines/<scenario name>.json` holds, per robot and metric, the median and the
90th percentile over the scenario's seeds (one seed: both are the value). A check passes when every
statistic is within `abs + rel * |baseline|` of the baseline, in the direction that counts: error
and time metrics may only grow that much (shrinking is an improvement), `min_robot_distance` and
`nees_in_95` may only shrink that much, and every other metric (g, NEES, counts) may move either way.
A metric of the baseline that the run lacks fails; a null on one side is judged by what null means
for that metric (the registry's `null_means`): "never" is worse than any number, "not applicable"
must be null on both sides, and any other null fails.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runner.analysis.criteria import with_unit
from runner.analysis.registry import METRICS, Tolerance
from runner.results import write_atomically

BASELINE_VERSION = 1


def summarise(runs: list[dict]) -> dict:
    """Median and 90th percentile of every numeric metric over the metrics of several seeds.

    A metric that is null in any seed (a run that never settled) summarises to null.
    """
    first = runs[0]
    out: dict[str, dict] = {"robots": {}, "scenario": {}}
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


def write_baseline(path: Path, name: str, seeds: list[int], summary: dict) -> None:
    """Write baselines/<name>.json (atomically): the summary over `seeds`, and the variant's `name`
    (the summary's own "scenario" key holds the scenario-level metrics)."""
    content = {
        **summary,
        "version": BASELINE_VERSION,
        "name": name,
        "seeds": len(seeds),
        "seed_list": seeds,
    }
    path.parent.mkdir(parents=True, exist_ok=True)

    def write(tmp: Path) -> None:
        tmp.write_text(json.dumps(content, indent=2, sort_keys=True) + "\n", encoding="utf-8")

    write_atomically(path, write)


@dataclass(frozen=True)
class Baseline:
    """A baseline file as found: its content, or why it cannot be used (missing, or a problem)."""

    path: str
    content: dict | None = None
    missing: bool = False
    problem: str | None = None

    def seed_problem(self, seeds: list[int]) -> str | None:
        """Why this baseline was not made over `seeds` (None: it was, as far as it records)."""
        assert self.content is not None, "a baseline not read records no seeds"
        made = self.content.get("seed_list")
        if made == seeds or (made is None and self.content["seeds"] == len(seeds)):
            return None
        had = f"seeds {made}" if made is not None else f"{self.content['seeds']} seeds"
        return f"baseline {self.path} was made over {had}, this run has seeds {seeds}: runner bless again"


def load_baseline(path: Path) -> Baseline:
    """Read and check a baseline file; never raises for its content."""
    if not path.exists():
        return Baseline(str(path), missing=True)
    try:
        content = json.loads(path.read_text(encoding="utf-8"), parse_constant=_no_constant)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return Baseline(str(path), problem=f"baseline {path} is unreadable: {exc}")
    problem = _shape_problem(content)
    if problem is None and _all_null(content):
        problem = "holds no values (every statistic is null): bless it from a run that finished"
    return Baseline(str(path), content, problem=None if problem is None else f"baseline {path} {problem}")


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def _shape_problem(content) -> str | None:
    """What is wrong with the shape of a baseline file's content (None: nothing)."""
    if not isinstance(content, dict):
        return "is not a JSON object"
    if content.get("version") != BASELINE_VERSION:
        return f"has version {content.get('version')!r}, expected {BASELINE_VERSION}"
    seeds = content.get("seeds")
    if not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1:
        return f"has seeds {seeds!r}, expected a count >= 1"
    seed_list = content.get("seed_list", [0] * seeds)
    if (
        not isinstance(seed_list, list)
        or len(seed_list) != seeds
        or not all(isinstance(s, int) for s in seed_list)
    ):
        return f"has seed_list {seed_list!r}, expected {seeds} seeds"
    robots, scenario = content.get("robots"), content.get("scenario")
    if not isinstance(robots, dict) or not robots or not all(isinstance(m, dict) for m in robots.values()):
        return "has no robots mapping of metrics"
    empty = [robot for robot, metrics in robots.items() if not metrics]
    if empty:
        return f"has robot {empty[0]} with no metrics: bless it again"
    if not isinstance(scenario, dict) or "min_robot_distance" not in scenario:
        return "has no scenario.min_robot_distance"
    for where, metric, stats in _entries(content):
        if metric not in METRICS:
            return f"names an unknown metric {where}{metric}"
        if stats is not None and not (
            isinstance(stats, dict)
            and all(isinstance(stats.get(k), (int, float)) and not isinstance(stats.get(k), bool)
                    for k in ("median", "p90"))
        ):  # fmt: skip
            return f"has {where}{metric} = {stats!r}, expected null or {{median, p90}} numbers"
    return None


def _entries(content: dict):
    yield "", "min_robot_distance", content["scenario"]["min_robot_distance"]
    for robot, metrics in content["robots"].items():
        for metric, stats in metrics.items():
            yield f"{robot}.", metric, stats


def _all_null(content: dict) -> bool:
    return all(stats is None for _, _, stats in _entries(content))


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
    absent: bool = False  # the run has no such metric (`now` is None)

    def line(self) -> str:
        """E.g. "robot: rms_position_error (median): baseline 0.0855 m, now 0.0931 m, allowed <= 0.0918 m:
        REGRESSION". Numbers to 4 significant digits, as the tables; a regressed value to the 6 of
        `allowed`, so that it cannot read as within it."""
        who = f"{self.robot}: " if self.robot else ""
        unit = with_unit(METRICS[self.metric].unit) if self.metric in METRICS else ""
        fmt = lambda v, digits=4: "null" if v is None else f"{v:.{digits}g}{unit}"  # noqa: E731
        now = "absent" if self.absent else fmt(self.now, 4 if self.passed else 6)
        numeric = self.baseline is not None and self.now is not None
        verdict = "ok" if self.passed else "REGRESSION"
        return (
            f"{who}{self.metric} ({self.statistic}): baseline {fmt(self.baseline)}, now {now}, "
            f"allowed {self.allowed}{unit if numeric else ''}: {verdict}"
        )


def compare(baseline: dict, summary: dict, tolerances: dict) -> list[Comparison]:
    """Compare a summary (see `summarise`) with a baseline file's content, for the robots both have
    (a robot only one side has is the verdict's business: gone, or new).

    With one seed the median is the value and the 90th percentile adds nothing: only the median is compared.
    """
    statistics = ("median",) if baseline["seeds"] == 1 else ("median", "p90")
    out = []
    pairs = [(None, "min_robot_distance", baseline["scenario"].get("min_robot_distance"),
              summary["scenario"])]  # fmt: skip
    for robot, metrics in baseline["robots"].items():
        if robot in summary["robots"]:
            pairs += [(robot, metric, stats, summary["robots"][robot]) for metric, stats in metrics.items()]
    for robot, metric, base, run in pairs:
        absent, now = metric not in run, run.get(metric)
        if base is None and now is None and not absent:
            continue
        tolerance = tolerances.get(metric) or METRICS[metric].tolerance
        for statistic in statistics:
            b = None if base is None else base[statistic]
            n = None if now is None else now[statistic]
            out.append(_judge(robot, metric, statistic, b, n, tolerance, absent))
    return out


def _judge(robot, metric, statistic, base, now, tolerance: Tolerance, absent: bool) -> Comparison:
    if absent:
        return Comparison(robot, metric, statistic, base, None, "the metric in this run", False, absent=True)
    if base is None or now is None:
        allowed, passed = _with_a_null(METRICS[metric].null_means, now is None)
        return Comparison(robot, metric, statistic, base, now, allowed, passed)
    slack = tolerance.abs + tolerance.rel * abs(base)
    better = METRICS[metric].better
    if better == "lower":
        allowed, passed = f"<= {base + slack:.6g}", now <= base + slack
    elif better == "higher":
        allowed, passed = f">= {base - slack:.6g}", now >= base - slack
    else:
        allowed, passed = f"{base:.6g} +- {slack:.3g}", abs(now - base) <= slack
    return Comparison(robot, metric, statistic, base, now, allowed, bool(passed) and math.isfinite(now))


def _with_a_null(null_means: str | None, now_null: bool) -> tuple[str, bool]:
    """(allowed, passed) when exactly one side is null, by what null means for the metric."""
    if null_means == "never":  # worse than any number, whichever way is better
        return "a number, or null (never) where the baseline is null", not now_null
    if null_means == "not applicable":  # the set-up changed: a covariance, a second robot gained or lost
        return "null on both sides (not applicable) or a number on both", False
    return "a number on both sides", False
