"""Running many scenarios: jobs (one variant, one seed), where they run, and what the verdict needs.

Each job runs in its own process with its own PyBullet client and writes its own results folder,
so results do not depend on the number of jobs. A job that crashes or diverges is a failed job with
its reason; the others carry on. A job whose worker dies (killed, out of memory, its Ray node lost)
is run once more (`retried`): runs are deterministic, so the second attempt gives what the first
would have; dying twice, it is a "died" job. A stop request (SIGINT, SIGTERM) leaves the jobs not
finished undone and every folder already written intact. A job's folder is swapped in by this process
as it hears the job's result (`_committed`): every folder a stopped batch leaves is one it reported.
"""

from __future__ import annotations

import dataclasses
import multiprocessing.context
import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from runner.batch import preload
from runner.batch.plan import consistency_folder, folder_names
from runner.batch.pool import imported, run_pool
from runner.batch.signals import StopRequest
from runner.progress import bar
from runner.results import claim, commit, discard_staged, remove_stale_staging, write_atomically
from runner.scenario.models import Scenario

if TYPE_CHECKING:
    from runner.analysis.verdict import Variant


@dataclass(frozen=True)
class Job:
    """One simulation to do: a scenario variant at one seed, and where to write it (None: nowhere)."""

    scenario: Scenario
    group: str  # the variant's name: seeds of one variant share it
    out_root: Path | None
    show_progress: bool = False  # a bar over simulated time (only when jobs run in this process)
    attempt: int = 1  # 2: its first attempt's worker died


@dataclass
class JobResult:
    """What one job gave: how it ended, metrics (None unless finished), the failure, wall time (s),
    folder, and how many attempts it took (2: the first one's worker died)."""

    job_name: str
    group: str
    seed: int
    kind: str  # "finished", "crashed", "invalid" or "died" (see SeedRun)
    metrics: dict | None
    failure: str | None
    wall_time: float
    out_dir: str | None
    attempts: int = 1


#: How many times in all a job whose worker died is run.
ATTEMPTS = 2


def jobs_for(scenarios: list[Scenario], seeds: int | None, out_root: Path | None) -> list[Job]:
    """Every (variant, seed) job: `seeds` (or each scenario's own `seeds`) seeds from its seed on."""
    jobs = []
    for scenario in scenarios:
        for i, name in enumerate(folder_names(scenario, seeds)):
            seeded = scenario.model_copy(update={"seed": scenario.seed + i, "name": name})
            jobs.append(Job(seeded, scenario.name, out_root))
    return jobs


#: What a run's video costs per simulated second, in robots simulated (`estimated_cost`): circle.yaml
#: (25 s, one robot) took 1.1 s without its video and 14 s with it (640x480 at 30 fps, the default).
VIDEO_COST = 11.0


def estimated_cost(job: Job) -> float:
    """How long a job should take, relatively: simulated time by robots, and by its video's cost."""
    scenario = job.scenario
    return scenario.duration * (len(scenario.robots) + (VIDEO_COST if scenario.video.enabled else 0.0))


def prepare(jobs: list[Job], workers: int) -> None:
    """Load what `run_jobs` will run these jobs with: the simulator in this process for jobs run here,
    the workers' forkserver otherwise. Called before the batch's last look at its stop request, so
    that a stop during this loading ends the batch before any run (no import is broken off)."""
    if _here(jobs, workers):
        imported(preload.WORK)
    else:
        _start_workers(jobs)


def _start_workers(jobs: list[Job]) -> multiprocessing.context.BaseContext:
    """The workers' forkserver (`preload.start_workers`), with matplotlib if a job draws figures."""
    return preload.start_workers(any(job.scenario.figures for job in jobs))


def _here(jobs: list[Job], workers: int) -> bool:
    """Whether jobs run in this process: one worker, or one job (a process of its own gains nothing)."""
    return workers <= 1 or len(jobs) <= 1


def run_jobs(
    jobs: list[Job], workers: int, stop: StopRequest, on_done: Callable[[JobResult], None] | None = None
) -> list[JobResult]:
    """Run jobs on `workers` processes (1: in this process); the results in job order.

    Workers take the costliest jobs first (`estimated_cost`), so that the last to end is a short
    one and no worker waits long for another. After a stop request the jobs not finished have no
    result; finished ones were passed to `on_done`.
    """
    done: dict[int, JobResult] = {}

    def finish(index: int, result: JobResult) -> None:
        result = _committed(result)
        done[index] = result
        if on_done:
            on_done(result)

    if _here(jobs, workers):
        _run_here(jobs, stop, finish)
        return [done[i] for i in sorted(done)]
    order = sorted(range(len(jobs)), key=lambda i: estimated_cost(jobs[i]), reverse=True)  # stable
    with bar(len(jobs), "runs", "run") as update:

        def heard(position: int, result: JobResult) -> None:
            finish(order[position], result)
            if update:
                update(len(done))

        # a run that ended with the stop request counts if it finished; one the signal broke does not
        late = lambda result: result.kind == "finished"  # noqa: E731
        context = _start_workers(jobs)
        run_pool([jobs[i] for i in order], workers, preload.WORK, died=_died, on_done=heard, stop=stop,
                 late=late, retry=retried, context=context)  # fmt: skip
    return [done[i] for i in sorted(done)]


def _run_here(jobs: list[Job], stop: StopRequest, finish: Callable[[int, JobResult], None]) -> None:
    """Run jobs in turn in this process, with progress bars; a stop signal interrupts the one running."""
    work = imported(preload.WORK)  # (loaded by `prepare`, or now: not while a stop signal would raise)
    for index, job in enumerate(jobs):
        if stop.signum is not None:
            return
        stop.raising = True
        try:
            result = work(dataclasses.replace(job, show_progress=True))
        except KeyboardInterrupt as exc:  # Interrupted by a stop signal, or a plain KeyboardInterrupt
            stop.signum = stop.signum or getattr(exc, "signum", signal.SIGINT)
            if job.out_root is not None:  # not heard: its folder, staged or not yet, is not swapped in
                discard_staged(job.out_root / job.scenario.name)
            return
        finally:
            stop.raising = False
        if stop.signum is not None and result.kind != "finished":  # the signal broke it (as in the pool)
            return
        finish(index, result)


def _committed(result: JobResult) -> JobResult:
    """The result with its staged folder swapped in (`runner.results.commit`); a folder that cannot
    be (a user's folder made there since) makes it a crashed result, as in the worker."""
    if result.out_dir is None:
        return result
    try:
        return dataclasses.replace(result, out_dir=str(commit(Path(result.out_dir))))
    except OSError as exc:
        failure = f"cannot write the results: {exc.strerror or exc}"
        return dataclasses.replace(result, kind="crashed", metrics=None, failure=failure, out_dir=None)


def retried(job: Job) -> Job | None:
    """The job to run in place of one whose worker died: itself once more, or None after ATTEMPTS.
    Runs are deterministic, so a retry is safe; infrastructure failures are not the run's."""
    return dataclasses.replace(job, attempt=job.attempt + 1) if job.attempt < ATTEMPTS else None


def _died(job: Job, pid: int, reason: str) -> JobResult:
    """The result of a job whose worker process `pid` is gone, after removing what it left half-written."""
    if job.out_root is not None:
        remove_stale_staging(job.out_root)
    scenario = job.scenario
    return JobResult(scenario.name, job.group, scenario.seed, "died", None, reason, 0.0, None, job.attempt)


def variants(scenarios: list[Scenario], results: list[JobResult], seeds: int | None) -> list[Variant]:
    """What the verdict needs of each variant: its plan and the seeds of it that ran."""
    from runner.analysis.verdict import SeedRun, Variant  # (after the runs: not before the workers start)

    out = []
    for scenario in scenarios:
        mine = sorted((r for r in results if r.group == scenario.name), key=lambda r: r.seed)
        out.append(
            Variant(
                name=scenario.name,
                variant=scenario.variant,
                robots=tuple(r.name for r in scenario.robots),
                seeds=tuple(scenario.seed + i for i in range(seeds or scenario.seeds)),
                runs=tuple(
                    SeedRun(r.seed, r.kind, r.metrics, r.failure, r.wall_time, attempts=r.attempts)
                    for r in mine
                ),
                criteria=scenario.criteria,
                robot_criteria={r.name: r.criteria for r in scenario.robots},
                tolerances=scenario.tolerances,
            )
        )
    return out


def comparison_figures(
    scenarios: list[Scenario], results: list[JobResult], out_root: Path
) -> tuple[list[Path], list[str]]:
    """For each group of two or more variants, figures with all of them overlaid (their first seeds),
    in `out_root/compare-<group>/`; variants without a written run are left out. Returns the files
    written and one line per folder that could not be (a full disk): the other groups are still drawn."""
    from runner.trace.record import Trace

    groups: dict[str, list[tuple[str, Trace]]] = {}
    for scenario in scenarios:
        group = scenario.group
        folder = next((r.out_dir for r in results if r.group == scenario.name and r.out_dir), None)
        if group is None or folder is None or not scenario.figures:
            continue
        label = scenario.name.removeprefix(f"{group}__")
        groups.setdefault(group, []).append((label, Trace.load_npz(Path(folder) / "trace.npz")))
    written, problems = [], []
    for group, traces in groups.items():
        if len(traces) > 1:
            from runner.figures.plots import write_comparison_figures  # matplotlib: only to draw

            target = out_root / f"compare-{group}"
            try:
                written += write_comparison_figures(traces, claim(target, "comparison"))
            except OSError as exc:
                problems.append(f"cannot write the comparison figures in {target}/: {exc}")
    return written, problems


def consistency_reports(
    scenarios: list[Scenario], results: list[JobResult], out_root: Path
) -> tuple[list[Path], list[str]]:
    """Monte Carlo consistency (issue 13) of every variant run with two or more seeds, for each robot
    whose estimator has a covariance: `out_root/<variant>__consistency/consistency.json` with the
    ensemble metrics of `runner.analysis.consistency`, and its figures when the scenario wants them.
    Returns the files written and one line per folder that could not be (the others still are)."""
    written, problems = [], []
    for scenario in scenarios:
        mine = sorted((r for r in results if r.group == scenario.name and r.out_dir), key=lambda r: r.seed)
        folder = out_root / consistency_folder(scenario.name)
        try:
            written += _consistency_report(scenario, [Path(r.out_dir) for r in mine if r.out_dir], folder)
        except OSError as exc:
            problems.append(f"cannot write the Monte Carlo consistency in {folder}/: {exc}")
    return written, problems


def _consistency_report(scenario: Scenario, runs: list[Path], folder: Path) -> list[Path]:
    """The consistency report of one variant's results folders in `folder` (nothing: fewer than two
    seeds, or no robot with a covariance); the files written."""
    import json

    from runner.analysis.consistency import ensemble, ensemble_metrics, has_covariance
    from runner.trace.record import Trace

    traces = [Trace.load_npz(run / "trace.npz") for run in runs]
    names = [r.name for r in traces[0].robots if has_covariance(r)] if len(traces) > 1 else []
    if not names:
        return []
    claim(folder, "consistency")
    written, report = [], {}
    for name in names:
        ens = ensemble([trace.robot(name) for trace in traces])
        report[name] = ensemble_metrics(ens)
        if scenario.figures:
            from runner.figures.consistency import write_consistency_figures

            written += write_consistency_figures(ens, folder)
    path = folder / "consistency.json"
    text = json.dumps({"variant": scenario.name, "robots": report}, indent=2) + "\n"
    write_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return [*written, path]
