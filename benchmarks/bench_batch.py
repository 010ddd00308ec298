"""The local batch, jobs 1 vs jobs N: the shipped scenarios (no video, no figures) run as a user runs
them (`runner PATH --jobs N`, a fresh process each, start-up included), alternated, reported as
medians (the machine may be shared and noisy), with what bounds their ratio.

    python benchmarks/bench_batch.py [--repeats 3] [--path scenarios/] [--jobs 2] [--seeds N]

Each run's span and CPU time are recorded where it runs (`batch_timing.py`: the runner's own
`run_job`, timed), the CPU time of loading the simulator in the batch's process (jobs 1), and the
batch process's CPU time by wait4. From jobs 1 that gives the serial part S: the CPU time of all
that is not a run (start-up, imports, loading, checks, reports), its fraction s of the batch's CPU
time T, and Amdahl's bound on N workers, 1 / (s + (1 - s) / N). The second bound also counts the
runs' imbalance: T / (S + M), M the time the runs take on N workers taking the longest first. The
third also counts what jobs N overlaps: it loads the simulator in the workers' forkserver while its
own process reads the scenarios, so of the CPU time B before the first run, the simulator's L and
the rest B - L go side by side, and S shrinks by min(L, B - L). The fourth takes the runs' CPU
times from jobs N's batch instead: runs side by side share the caches and the memory bus with each
other (and, on a busy machine, with everyone's processes), and may take more CPU time each. CPU
times change with the machine's load far less than wall times do: on a busy machine the first three
bounds are the figures to trust.

What the machine itself allows is measured too, in the same run: the scenario files split into N
groups of about equal CPU time (jobs 1's runs, longest first) and run as N independent
`runner GROUP --jobs 1` processes at once, each with its own start-up and reports: no batch on N
workers can do better, short of sharing less.
"""

from __future__ import annotations

import argparse
import heapq
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
#: `runner ARGS` with the timed work in place of the runner's (the workers import it by this name),
#: and the CPU time of loading it in the batch's own process (jobs 1) recorded too.
HARNESS = """
import json, os, sys, time
from runner.batch import pool, preload
preload.WORK = "batch_timing:run_job"
loaded = pool.imported
def imported(name):
    cpu = time.process_time()
    work = loaded(name)
    with open(os.environ["BENCH_SPANS"], "a", encoding="utf-8") as spans:
        spans.write(json.dumps(["import", time.process_time() - cpu]) + "\\n")
    return work
pool.imported = imported
from runner.cli import main
sys.exit(main())
"""
#: The table's columns (medians, s): a Batch's attribute and its heading.
COLUMNS = {"wall": "wall", "before": "before run 1", "after": "after last", "runs_cpu": "runs CPU",
           "cpu": "main CPU"}  # fmt: skip


@dataclass
class Run:
    """One run as `batch_timing` saw it: its scenario's name, its start and end (s from the command's
    start), its process's CPU time when it started and its own CPU time (s)."""

    name: str
    start: float
    end: float
    cpu_before: float
    cpu: float


@dataclass
class Batch:
    """One `runner PATH --jobs N`: its wall time, its process's CPU time and that of loading the
    simulator in it (s; 0 with workers), and its runs in the order they started."""

    wall: float
    cpu: float
    loading: float
    runs: list[Run]

    @property
    def before(self) -> float:
        """Wall time before the first run started, s."""
        return self.runs[0].start

    @property
    def after(self) -> float:
        """Wall time after the last run ended, s."""
        return self.wall - max(run.end for run in self.runs)

    @property
    def runs_cpu(self) -> float:
        return sum(run.cpu for run in self.runs)

    @property
    def serial(self) -> float:
        """CPU time outside the runs, s (with jobs 1: all of it in this process)."""
        return self.cpu - self.runs_cpu

    def bounds(self, parallel: Batch, workers: int) -> tuple[float, float, float, float]:
        """What this jobs 1 batch's CPU times allow on `workers`: Amdahl's bound, with the runs'
        imbalance, with the simulator loaded beside the scenarios (see the module's docstring), and
        with the runs' CPU times as the batch `parallel` (on `workers`) measured them."""
        fraction = self.serial / self.cpu
        runs = longest_first([run.cpu for run in self.runs], workers)
        before = self.runs[0].cpu_before
        overlapped = self.serial - min(self.loading, before - self.loading)
        shared = longest_first([run.cpu for run in parallel.runs], workers)
        return 1 / (fraction + (1 - fraction) / workers), self.cpu / (self.serial + runs), \
            self.cpu / (overlapped + runs), self.cpu / (overlapped + shared)  # fmt: skip


def batch(path: Path, jobs: int, out: Path, seeds: int | None = None) -> Batch:
    """Run `runner PATH --jobs JOBS --no-video --no-figures [--seeds SEEDS] --out OUT` and time it."""
    return batches([[path]], jobs, out, seeds)[0]


def batches(groups: list[list[Path]], jobs: int, out: Path, seeds: int | None = None) -> list[Batch]:
    """Run `runner GROUP --jobs JOBS ...` for every group at once (see `batch`), each its own process
    with its own `--out`, and time them (from the same start)."""
    path_ = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))  # for batch_timing
    flags = [
        "--jobs",
        str(jobs),
        "--no-video",
        "--no-figures",
        *([] if seeds is None else ["--seeds", str(seeds)]),
    ]
    start, started = time.perf_counter(), []
    for number, group in enumerate(groups):
        spans = out.with_name(f"{out.name}-{number}.spans")
        spans.unlink(missing_ok=True)
        env = {**os.environ, "BENCH_SPANS": str(spans), "PYTHONPATH": path_}
        command = [sys.executable, "-c", HARNESS, *map(str, group), *flags, "--out", f"{out}-{number}"]
        started.append((subprocess.Popen(command, stdout=subprocess.DEVNULL, env=env, cwd=REPO), spans))
    timed = []
    for process, spans in started:
        _, status, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - start
        process.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen need not
        if process.returncode != 0:
            raise SystemExit(f"runner {' '.join(process.args[3:])} exited with {process.returncode}")
        lines = [json.loads(line) for line in spans.read_text(encoding="utf-8").splitlines()]
        loading = sum(line[1] for line in lines if line[0] == "import")
        runs = [Run(name, s - start, e - start, before, cpu) for kind, name, s, e, before, cpu in
                (line for line in lines if line[0] == "run")]  # fmt: skip
        runs.sort(key=lambda run: run.start)
        timed.append(Batch(wall, usage.ru_utime + usage.ru_stime, loading, runs))
    return timed


def split(path: Path, runs: list[Run], groups: int) -> list[list[Path]]:
    """The scenario files under `path` in `groups` groups of about equal CPU time by `runs` (longest
    file first onto the group with the least so far)."""
    from runner.cli import scenario_files
    from runner.scenario.load import load_scenarios

    cost: dict[str, float] = {}
    for run in runs:
        cost[run.name] = cost.get(run.name, 0.0) + run.cpu
    files = {
        file: sum(cost.get(s.name, 0.0) for s in load_scenarios(file)) for file in scenario_files([str(path)])
    }
    loads: list[tuple[float, int, list[Path]]] = [(0.0, number, []) for number in range(groups)]
    for file in sorted(files, key=files.__getitem__, reverse=True):
        total, number, group = heapq.heappop(loads)
        heapq.heappush(loads, (total + files[file], number, [*group, file]))
    return [group for _, _, group in sorted(loads, key=lambda load: load[1]) if group]


def longest_first(costs: list[float], workers: int) -> float:
    """When the last of `costs` ends on `workers`, each taking the longest left as it frees up."""
    loads = [0.0] * workers
    for cost in sorted(costs, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + cost)
    return max(loads)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--path", type=Path, default=REPO / "scenarios")
    parser.add_argument("--jobs", type=int, default=2, help="the parallel batch's jobs (default 2)")
    parser.add_argument("--seeds", type=int, help="run each variant at this many seeds (runner's --seeds)")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    timed: dict[int, list[Batch]] = {1: [], args.jobs: []}
    apart: list[list[Batch]] = []  # the files split into independent batches, run at once
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        for _ in range(args.repeats):
            for jobs, done in timed.items():
                done.append(batch(args.path, jobs, Path(tmp) / f"jobs{jobs}", args.seeds))
                if jobs == 1 and not apart:
                    groups = split(args.path, done[0].runs, args.jobs)
                if jobs == 1:
                    apart.append(batches(groups, 1, Path(tmp) / "apart", args.seeds))
    median = statistics.median
    print(f"{args.path}: {len(timed[1][0].runs)} runs, {os.cpu_count()} cores, load {load:.1f} at the "
          f"start and {os.getloadavg()[0]:.1f} at the end; medians of {args.repeats}, s")  # fmt: skip
    print("  " + " " * 8 + " ".join(f"{head:>12}" for head in COLUMNS.values()))
    for jobs, done in timed.items():
        columns = " ".join(f"{median(getattr(b, name) for b in done):12.2f}" for name in COLUMNS)
        print(f"  jobs {jobs:<3}{columns}  (walls: {', '.join(f'{b.wall:.1f}' for b in done)})")
    serial = timed[1]
    speedup = median(b.wall for b in serial) / median(b.wall for b in timed[args.jobs])
    paired = median(one.wall / many.wall for one, many in zip(serial, timed[args.jobs], strict=True))
    print(f"  speed-up jobs {args.jobs} over jobs 1: {speedup:.2f}x (medians' ratio), {paired:.2f}x (median "
          f"of the {args.repeats} ratios of a jobs 1 batch to the jobs {args.jobs} next)")  # fmt: skip
    part, total = median(b.serial for b in serial), median(b.cpu for b in serial)
    before, loading = median(b.runs[0].cpu_before for b in serial), median(b.loading for b in serial)
    print(f"  jobs 1's serial part: {part:.2f} s of {total:.2f} s CPU (s = {part / total:.1%}), "
          f"{before:.2f} s before the first run ({loading:.2f} s loading the simulator)")  # fmt: skip
    walls = [max(b.wall for b in each) for each in apart]
    ceiling = median(b.wall for b in serial) / median(walls)
    apart_paired = median(one.wall / wall for one, wall in zip(serial, walls, strict=True))
    runs_cpu = median(sum(b.runs_cpu for b in each) for each in apart)
    print(f"  {len(groups)} independent jobs 1 batches of the files split by CPU time, at once: "
          f"{median(walls):.2f} s, {ceiling:.2f}x ({apart_paired:.2f}x paired; runs CPU {runs_cpu:.2f} s; "
          f"walls: {', '.join(f'{wall:.1f}' for wall in walls)})")  # fmt: skip
    bounds = [b.bounds(p, args.jobs) for b, p in zip(serial, timed[args.jobs], strict=True)]
    amdahl, balanced, overlapped, shared = (median(each) for each in zip(*bounds, strict=True))
    print(f"  bounds for jobs {args.jobs}: Amdahl's {amdahl:.2f}x; with the runs' imbalance {balanced:.2f}x; "
          f"with the simulator loaded beside the scenarios {overlapped:.2f}x; with the runs' CPU times "
          f"of jobs {args.jobs} {shared:.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
