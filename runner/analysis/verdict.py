"""The verdict on a batch: one pure function from what ran, the baselines and the criteria to a
status and reasons per row (one variant, one robot) and the exit code.

The table, JUnit, JSON, Markdown and HTML reports only format these rows, so they cannot disagree.
A row's status is one of STATUSES, which also says what each means; a row takes the first status
in that order that one of its reasons gives it.
"""

from __future__ import annotations

import signal
from dataclasses import dataclass, field

from runner.analysis.baselines import Baseline, Comparison, compare, summarise
from runner.analysis.criteria import evaluate, worst_recorded

#: Every status a row can have, most severe first, with what it means (docs/reference/ci.md prints
#: this one; a test keeps them in step).
STATUSES = {
    "not run": "the batch was stopped before every seed of the variant finished",
    "error": "a run crashed, its worker died (killed by a signal or the out-of-memory killer, or its"
    " Ray node lost) or its baseline cannot be used; metrics over fewer seeds than asked (partial)"
    " are shown but not judged, and their rows are errors too",
    "failed": "a run diverged, a criterion does not hold, a metric regressed, or a robot of the"
    " baseline is not in the run",
    "new": "(check) the variant or robot has no baseline yet: nothing to compare with; --strict fails it",
    "unchecked": "it ran, but no criterion applies to it and no baseline was compared (runner, bless)",
    "passed": "every criterion holds and every compared statistic is within its tolerance",
}
#: The statuses that leave the exit code at 0.
OK_STATUSES = ("passed", "new", "unchecked")
EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2
MODES = ("run", "bless", "check")
_NOTE = "note"  # a reason that changes no status (a seed that finished on its retry)


@dataclass(frozen=True)
class SeedRun:
    """One seed of a variant that ran: `kind` is "finished" (metrics; `failure` says why it ended
    early), "crashed", "invalid" (an unusable robot model) or "died" (its worker process was killed,
    or its Ray node lost). `attempts`: how many times it was started (2: retried after a death)."""

    seed: int
    kind: str
    metrics: dict | None
    failure: str | None
    wall_time: float  # s
    attempts: int = 1


@dataclass(frozen=True)
class Variant:
    """One scenario variant of the batch: what it asks for and the seeds of it that ran."""

    name: str
    variant: dict
    robots: tuple[str, ...]
    seeds: tuple[int, ...]  # every seed planned
    runs: tuple[SeedRun, ...]  # those that ran
    criteria: dict = field(default_factory=dict)  # metric -> Criterion, every robot (or the scenario)
    robot_criteria: dict = field(default_factory=dict)  # robot -> {metric: Criterion}
    tolerances: dict = field(default_factory=dict)  # metric -> Tolerance


@dataclass(frozen=True)
class BatchVerdict:
    """The rows, the exit code, a message for the whole batch (or None) and what `bless` writes."""

    rows: list[dict]
    exit_code: int
    message: str | None
    bless: list[tuple[str, list[int], dict]]  # (name, seeds, summary)


@dataclass(frozen=True)
class _Judged:
    """What `_judge` found for one variant."""

    reasons: list  # [(robot or None, severity, text)]
    summary: dict | None  # over the seeds that finished (None: none did)
    aggregated: int  # how many seeds the summary is over
    checked: frozenset  # robots something was checked for (None: every robot)
    gone: tuple[str, ...] = ()  # robots of the baseline the run does not have


def decide(
    variants: list[Variant],
    mode: str = "run",
    baselines: dict[str, Baseline] | None = None,
    stopped: int | None = None,
    strict: bool = False,
) -> BatchVerdict:
    """Judge a batch. `baselines` (mode "check"): each variant's by name; `stopped`: the signal that
    stopped the batch; `strict`: a "new" row fails. Exit code: 128 + `stopped`, else 2 with nothing
    to run or an invalid model, else 1 if any row is not passed, new or unchecked, else 0."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES} (got {mode!r})")
    if not variants:
        return BatchVerdict([], EXIT_INVALID, "nothing to run: no scenario was given or found", [])
    rows, bless = [], []
    for variant in variants:
        baseline = (baselines or {}).get(variant.name) if mode == "check" else None
        judged = _judge(variant, mode, baseline, stopped, strict)
        rows += _rows(variant, judged, baseline)
        if mode == "bless" and judged.summary is not None and _blessable(variant, judged.summary):
            bless.append((variant.name, list(variant.seeds), judged.summary))
    message = None
    if stopped is not None:
        not_run = sum(r["status"] == "not run" for r in rows)
        message = (
            f"interrupted by {signal.Signals(stopped).name}: {not_run} of {len(rows)} rows not run; "
            "the results written are complete"
        )
        code = 128 + stopped
    elif any(run.kind == "invalid" for v in variants for run in v.runs):
        code = EXIT_INVALID
    else:
        code = EXIT_OK if all(r["status"] in OK_STATUSES for r in rows) else EXIT_FAILED
    return BatchVerdict(rows, code, message, bless)


def _blessable(variant: Variant, summary: dict) -> bool:
    """Whether a baseline may be made: every seed ran to the end and some statistic is not null."""
    complete = len(variant.runs) == len(variant.seeds)
    clean = all(run.kind == "finished" and run.failure is None for run in variant.runs)
    values = [s for m in summary["robots"].values() for s in m.values()] + [
        summary["scenario"]["min_robot_distance"]
    ]
    return complete and clean and any(s is not None for s in values)


def _seed_reason(run: SeedRun) -> tuple:
    """(None, severity, text) for a seed that did not end well, or that needed a retry."""
    retried = "" if run.attempts == 1 else f" (after {run.attempts} attempts)"
    if run.failure is None:
        return (
            None,
            _NOTE,
            f"seed {run.seed}: its worker died; retried, it finished on attempt {run.attempts}",
        )
    severity = "failed" if run.kind == "finished" else "error"  # crashed, invalid, died: not the model's
    return (None, severity, f"seed {run.seed}: {run.failure}{retried}")


def _judge(variant: Variant, mode: str, baseline: Baseline | None, stopped: int | None, strict: bool):
    """The reasons of a variant's rows, and the summary over the seeds that finished.

    A summary over fewer seeds than planned is partial: shown, but neither checked (criteria,
    baseline) nor blessed, with an error reason saying so (a stopped batch's rows stay "not run").
    """
    reasons = [_seed_reason(run) for run in variant.runs if run.failure or run.attempts > 1]
    if len(variant.runs) < len(variant.seeds):
        why = f" (stopped by {signal.Signals(stopped).name})" if stopped is not None else ""
        reasons.insert(
            0, (None, "not run", f"not run{why}: {len(variant.runs)} of {len(variant.seeds)} seeds finished")
        )
    finished = [run for run in variant.runs if run.kind == "finished" and run.metrics is not None]
    gone = _gone_robots(variant, baseline)
    reasons += [
        (robot, "failed", f"{robot} is in baseline {baseline.path} but not in this run (removed or renamed?)")
        for robot in gone
        if baseline is not None  # (the robots gone are those of a baseline)
    ]
    metrics = [run.metrics for run in finished if run.metrics is not None]  # (all of them)
    if not metrics:
        return _Judged(reasons, None, 0, frozenset(), gone)
    summary = summarise(metrics)
    if len(finished) < len(variant.seeds):
        reasons.append(
            (None, "error", f"not judged: the aggregate is over {len(finished)} of {len(variant.seeds)} "
             "seeds (partial), so neither criteria nor baseline were checked")
        )  # fmt: skip
        return _Judged(reasons, summary, len(finished), frozenset(), gone)
    medians = _medians(summary, metrics[0]["units"], worst_recorded(metrics))
    verdicts = evaluate(medians, variant.criteria, variant.robot_criteria)
    reasons += [(v.robot, "failed", f"criterion failed: {v.line()}") for v in verdicts if not v.passed]
    checked = {v.robot for v in verdicts}
    ran_clean = not any(run.failure for run in variant.runs)
    if mode == "bless" and not _blessable(variant, summary):
        why = "a run failed" if not ran_clean else "every statistic is null"
        reasons.append((None, "failed", f"not blessed: {why}"))
    if mode == "check" and ran_clean:
        reasons += _baseline_reasons(variant, summary, baseline, strict)
        checked.add(None)  # compared, new or an error: each robot has its answer
    return _Judged(reasons, summary, len(finished), frozenset(checked), gone)


def _usable_content(baseline: Baseline | None) -> dict | None:
    """The content of a baseline read without a problem; else None."""
    return baseline.content if baseline is not None and baseline.problem is None else None


def _gone_robots(variant: Variant, baseline: Baseline | None) -> tuple[str, ...]:
    """The robots of a usable baseline that the variant no longer has (removed or renamed)."""
    content = _usable_content(baseline)
    if content is None:
        return ()
    return tuple(robot for robot in content["robots"] if robot not in variant.robots)


def _baseline_reasons(variant: Variant, summary: dict, baseline: Baseline | None, strict: bool) -> list:
    new = "failed" if strict else "new"
    mark = "new (--strict fails it)" if strict else "new"
    if baseline is None or baseline.missing:
        where = baseline.path if baseline is not None else f"for {variant.name}"
        return [(None, new, f"{mark}: no baseline {where} (make one with: runner bless)")]
    if baseline.problem:
        return [(None, "error", baseline.problem)]
    mismatch = baseline.seed_problem(list(variant.seeds))
    if mismatch:
        return [(None, "error", mismatch)]
    content = _usable_content(baseline)
    assert content is not None  # neither missing nor a problem: read
    reasons = [
        (c.robot, "failed", f"regression: {c.line()}")
        for c in compare(content, summary, variant.tolerances)
        if not c.passed
    ]
    return reasons + [
        (robot, new, f"{mark}: {robot} is not in baseline {baseline.path} (runner bless adds it)")
        for robot in variant.robots
        if robot not in content["robots"]
    ]


def _medians(summary: dict, units: dict, recorded: dict[str, dict]) -> dict:
    """metrics.json-shaped medians over the seeds, with each robot's `recorded` block (its worst seed's)."""
    robots = {
        robot: {m: (None if s is None else s["median"]) for m, s in stats.items()}
        | {"recorded": recorded[robot]}
        for robot, stats in summary["robots"].items()
    }
    distance = summary["scenario"]["min_robot_distance"]
    return {
        "units": units,
        "robots": robots,
        "min_robot_distance": None if distance is None else distance["median"],
    }


_UNCHECKED = "unchecked: no criterion applies and no baseline was compared"


def _status(severities: list[str], checked: bool) -> str:
    """The first status of STATUSES that a severity gives; else passed if checked, else unchecked."""
    found = next((s for s in STATUSES if s in severities), None)
    return found or ("passed" if checked else "unchecked")


def _rows(variant: Variant, judged: _Judged, baseline: Baseline | None) -> list[dict]:
    """One row per robot of the variant, then one per robot of its baseline that it lacks."""
    out = []
    for robot in variant.robots + judged.gone:
        own = robot in judged.gone
        mine = [(sev, text) for who, sev, text in judged.reasons if who == robot or (who is None and not own)]
        checked = bool(judged.checked & {robot, None})
        status = _status([sev for sev, _ in mine], checked)
        reasons = [text for _, text in mine] + ([_UNCHECKED] if status == "unchecked" else [])
        stats = (judged.summary or {"robots": {}})["robots"].get(robot, {})
        out.append(
            {
                "scenario": variant.name,
                "robot": robot,
                "variant": variant.variant,
                "seeds": len(variant.seeds),
                "aggregated": judged.aggregated,  # seeds the metrics are the median over
                "partial": 0 < judged.aggregated < len(variant.seeds),
                "status": status,
                "reasons": reasons,
                "metrics": {m: (None if s is None else s["median"]) for m, s in stats.items()},
                "wall_time": 0.0 if own else sum(run.wall_time for run in variant.runs),
                "robots_in_scenario": len(variant.robots),
                "baseline": _baseline_data(variant, robot, judged, baseline),
            }
        )
    return out


def _baseline_data(variant: Variant, robot: str, judged: _Judged, baseline: Baseline | None):
    """Baseline against now for one robot (and the scenario's metrics), for reports that show it."""
    if baseline is None:
        return None
    content = _usable_content(baseline)
    if content is None:
        return {"file": baseline.path, "seeds": None, "comparisons": []}
    complete = judged.summary if judged.aggregated == len(variant.seeds) else None  # not partial
    comparisons: list[Comparison] = (
        compare(content, complete, variant.tolerances)
        if complete is not None and baseline.seed_problem(list(variant.seeds)) is None
        else []
    )
    return {
        "file": baseline.path,
        "seeds": content.get("seed_list", content["seeds"]),
        "comparisons": [
            {"robot": c.robot, "metric": c.metric, "statistic": c.statistic, "baseline": c.baseline,
             "now": c.now, "allowed": c.allowed, "passed": c.passed, "absent": c.absent}
            for c in comparisons
            if c.robot in (robot, None)
        ],
    }  # fmt: skip
