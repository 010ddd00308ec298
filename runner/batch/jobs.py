"""Running many scenarios: worker processes, seeds, criteria, and a verdict per scenario variant.

Each job (one variant, one seed) runs in its own process with its own PyBullet client and writes its
own results folder, so results do not depend on the number of jobs. A job that crashes or diverges
is a failed job with its reason; the others carry on. Ctrl-C cancels what has not started and
keeps every folder already written.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import time
import traceback
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from runner.analysis.baselines import summarise
from runner.analysis.criteria import Verdict, evaluate
from runner.api import run
from runner.errors import RobotModelError
from runner.progress import bar
from runner.scenario.schema import Scenario


@dataclass(frozen=True)
class Job:
    """One simulation to do: a scenario variant at one seed, and where to write it (None: nowhere)."""

    scenario: Scenario
    group: str  # the variant's name: seeds of one variant share it
    out_root: Path | None
    show_progress: bool = False  # a bar over simulated time (only when jobs run in this process)


@dataclass
class JobResult:
    """What one job gave: metrics (None if it crashed), the failure if any, wall time (s), folder."""

    job_name: str
    group: str
    seed: int
    metrics: dict | None
    failure: str | None
    invalid: bool
    wall_time: float
    out_dir: str | None


@dataclass
class Outcome:
    """The verdict on one scenario variant over its seeds."""

    name: str
    scenario: Scenario
    results: list[JobResult]
    summary: dict | None = None
    verdicts: list[Verdict] = field(default_factory=list)

    @property
    def failures(self) -> list[tuple[str | None, str]]:
        """Why it failed, as (robot or None for all, reason): crashes and divergences, then criteria."""
        reasons = [(None, f"seed {r.seed}: {r.failure}") for r in self.results if r.failure]
        return reasons + [(v.robot, f"criterion failed: {v.line()}") for v in self.verdicts if not v.passed]

    @property
    def invalid(self) -> bool:
        return any(r.invalid for r in self.results)

    @property
    def median_metrics(self) -> dict | None:
        """metrics.json-shaped medians over the seeds (the metrics themselves with one seed)."""
        if self.summary is None:
            return None
        first = next(r.metrics for r in self.results if r.metrics)
        robots = {
            robot: {m: (None if s is None else s["median"]) for m, s in stats.items()}
            for robot, stats in self.summary["robots"].items()
        }
        distance = self.summary["scenario"]["min_robot_distance"]
        median_distance = None if distance is None else distance["median"]
        return {"units": first["units"], "robots": robots, "min_robot_distance": median_distance}


def jobs_for(scenarios: list[Scenario], seeds: int | None, out_root: Path | None) -> list[Job]:
    """Every (variant, seed) job: `seeds` (or each scenario's own `seeds`) seeds from its seed on."""
    jobs = []
    for scenario in scenarios:
        count = seeds or scenario.seeds
        for i in range(count):
            name = scenario.name if count == 1 else f"{scenario.name}__seed={scenario.seed + i}"
            seeded = scenario.model_copy(update={"seed": scenario.seed + i, "name": name})
            jobs.append(Job(seeded, scenario.name, out_root))
    return jobs


def run_job(job: Job) -> JobResult:
    """Run one job (in a worker process), write its folder, and report; never raises for the run itself."""
    scenario = job.scenario
    start = time.perf_counter()
    try:
        with bar(scenario.duration if job.show_progress else 0, scenario.name, "s") as update:
            result = run(scenario, update if job.show_progress else None)
        out = None
        if job.out_root is not None:
            # Alone, a run's video may use the idle cores; in a parallel batch the runs share them.
            frames = round(scenario.duration * scenario.video.fps) if job.show_progress else 0
            with bar(frames, f"{scenario.name} video", "frame") as shown:
                on_frame = (lambda done, total: shown(done)) if shown else None
                out = result.write(job.out_root, on_frame, None if job.show_progress else 1)
        failure = result.trace.failure
        metrics, invalid = result.metrics, False
    except RobotModelError as exc:
        metrics, failure, out, invalid = None, str(exc), None, True
    except Exception as exc:  # a crash in one scenario must not take the batch down
        last = traceback.extract_tb(exc.__traceback__)[-1]
        where = f" ({Path(last.filename).name}:{last.lineno})"
        metrics, failure, out, invalid = None, f"crashed: {type(exc).__name__}: {exc}{where}", None, False
    return JobResult(
        scenario.name, job.group, scenario.seed, metrics, failure, invalid, time.perf_counter() - start,
        None if out is None else str(out),
    )  # fmt: skip


def run_jobs(
    jobs: list[Job], workers: int, on_done: Callable[[JobResult], None] | None = None
) -> list[JobResult]:
    """Run jobs on `workers` processes (1: in this process); results in job order.

    On Ctrl-C, jobs not started are cancelled, running ones stop, and KeyboardInterrupt propagates
    after the finished results were passed to `on_done`.
    """
    done: dict[int, JobResult] = {}

    def finish(index: int, result: JobResult) -> None:
        done[index] = result
        if on_done:
            on_done(result)

    if workers <= 1 or len(jobs) <= 1:
        for index, job in enumerate(jobs):
            finish(index, run_job(dataclasses.replace(job, show_progress=True)))
        return [done[i] for i in range(len(jobs))]
    context = multiprocessing.get_context("forkserver")
    with (
        ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool,
        bar(len(jobs), "runs", "run") as update,
    ):
        pending = {pool.submit(run_job, job): i for i, job in enumerate(jobs)}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    finish(pending.pop(future), future.result())
                if update:
                    update(len(done))
        except KeyboardInterrupt:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return [done[i] for i in range(len(jobs))]


def judge(scenarios: list[Scenario], results: list[JobResult]) -> list[Outcome]:
    """Group job results by variant, summarise them over seeds, check the criteria on the medians."""
    outcomes = []
    for scenario in scenarios:
        mine = [r for r in results if r.group == scenario.name]
        outcome = Outcome(scenario.name, scenario, mine)
        runs = [r.metrics for r in mine if r.metrics is not None]
        if runs and len(runs) == len(mine):
            outcome.summary = summarise(runs)
            robot_criteria = {r.name: r.criteria for r in scenario.robots}
            outcome.verdicts = evaluate(outcome.median_metrics, scenario.criteria, robot_criteria)
        outcomes.append(outcome)
    return outcomes


def comparison_figures(outcomes: list[Outcome], out_root: Path) -> list[Path]:
    """For each group of two or more variants, figures with all of them overlaid (their first seeds),
    in `out_root/compare-<group>/`; variants without a written run are left out."""
    from runner.figures.plots import write_comparison_figures
    from runner.trace.record import Trace

    groups: dict[str, list[tuple[str, Trace]]] = {}
    for outcome in outcomes:
        group = outcome.scenario.group
        folder = next((r.out_dir for r in outcome.results if r.out_dir), None)
        if group is None or folder is None or not outcome.scenario.figures:
            continue
        label = outcome.name.removeprefix(f"{group}__")
        groups.setdefault(group, []).append((label, Trace.load_npz(Path(folder) / "trace.npz")))
    written = []
    for group, traces in groups.items():
        if len(traces) > 1:
            written += write_comparison_figures(traces, out_root / f"compare-{group}")
    return written


def consistency_reports(outcomes: list[Outcome], out_root: Path) -> list[Path]:
    """Monte Carlo consistency (issue 13) of every variant run with two or more seeds, for each robot
    whose estimator has a covariance: `out_root/<variant>__consistency/consistency.json` with the
    ensemble metrics of `runner.analysis.consistency`, and its figures when the scenario wants them."""
    import json

    from runner.analysis.consistency import ensemble, ensemble_metrics, has_covariance
    from runner.trace.record import Trace

    written = []
    for outcome in outcomes:
        traces = [Trace.load_npz(Path(r.out_dir) / "trace.npz") for r in outcome.results if r.out_dir]
        names = [r.name for r in traces[0].robots if has_covariance(r)] if len(traces) > 1 else []
        if not names:
            continue
        folder = out_root / f"{outcome.name}__consistency"
        folder.mkdir(parents=True, exist_ok=True)
        report = {}
        for name in names:
            ens = ensemble([trace.robot(name) for trace in traces])
            report[name] = ensemble_metrics(ens)
            if outcome.scenario.figures:
                from runner.figures.consistency import write_consistency_figures

                written += write_consistency_figures(ens, folder)
        path = folder / "consistency.json"
        path.write_text(
            json.dumps({"variant": outcome.name, "robots": report}, indent=2) + "\n", encoding="utf-8"
        )
        written.append(path)
    return written
