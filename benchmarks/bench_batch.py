"""The local batch, jobs 1 vs jobs N: the shipped scenarios (no video, no figures) run as a user runs
them (`runner PATH --jobs N`, a fresh process each, start-up included), alternated, reported as
medians (the machine may be shared and noisy), with what bounds their ratio.

    python benchmarks/bench_batch.py [--repeats 3] [--path scenarios/] [--jobs 2]

Each run's span and CPU time are recorded where it runs (`batch_timing.py`: the runner's own
`run_job`, timed), and the batch process's CPU time by wait4. From jobs 1 that gives the serial
part: the CPU time of everything that is not a run (start-up, imports, loading, checks, reports),
its fraction s of the batch's CPU time, and Amdahl's bound on N workers, 1 / (s + (1 - s) / N); the
second bound also counts the runs' imbalance (longest first on N workers: one long run can end
last). CPU times hardly change with the machine's load; wall times do, so on a busy machine the
bounds are the figures to trust. jobs N can pass them a little, since it overlaps part of jobs 1's
serial work (the simulator loads in the workers' forkserver while the batch reads the scenarios).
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
#: `runner ARGS` with the timed work in place of the runner's (imported by the workers by this name).
HARNESS = "import sys; from runner.batch import preload; preload.WORK = 'batch_timing:run_job'; " \
          "from runner.cli import main; sys.exit(main())"  # fmt: skip

#: The table's columns (medians, s): a Batch's attribute and its heading.
COLUMNS = {"wall": "wall", "before": "before run 1", "after": "after last", "runs_cpu": "runs CPU",
           "cpu": "main CPU"}  # fmt: skip


@dataclass
class Batch:
    """One `runner PATH --jobs N`: its wall time and its process's CPU time (s), and each run's
    (start, end) relative to the command's start and its CPU time (s)."""

    wall: float
    cpu: float
    runs: list[tuple[float, float, float]]

    @property
    def before(self) -> float:
        """Wall time before the first run started, s."""
        return min(start for start, _, _ in self.runs)

    @property
    def after(self) -> float:
        """Wall time after the last run ended, s."""
        return self.wall - max(end for _, end, _ in self.runs)

    @property
    def runs_cpu(self) -> float:
        return sum(cpu for _, _, cpu in self.runs)


def batch(path: Path, jobs: int, out: Path) -> Batch:
    """Run `runner PATH --jobs JOBS --no-video --no-figures --out OUT` and time it."""
    spans = out.with_suffix(".spans")
    spans.unlink(missing_ok=True)
    path_ = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))  # for batch_timing
    env = {**os.environ, "BENCH_SPANS": str(spans), "PYTHONPATH": path_}
    command = [sys.executable, "-c", HARNESS, str(path), "--jobs", str(jobs), "--no-video", "--no-figures"]
    start = time.perf_counter()
    process = subprocess.Popen([*command, "--out", str(out)], stdout=subprocess.DEVNULL, env=env, cwd=REPO)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen need not
    if process.returncode != 0:
        raise SystemExit(f"{' '.join(command)} exited with {process.returncode}")
    lines = [json.loads(line) for line in spans.read_text(encoding="utf-8").splitlines()]
    return Batch(wall, usage.ru_utime + usage.ru_stime, [(s - start, e - start, c) for _, s, e, c in lines])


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
    args = parser.parse_args()
    load = os.getloadavg()[0]
    batches: dict[int, list[Batch]] = {1: [], args.jobs: []}
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        for _ in range(args.repeats):
            for jobs, done in batches.items():
                done.append(batch(args.path, jobs, Path(tmp) / f"jobs{jobs}"))
    runs = len(batches[1][0].runs)
    print(f"{args.path}: {runs} runs, {os.cpu_count()} cores, load {load:.1f} at the start and "
          f"{os.getloadavg()[0]:.1f} at the end; medians of {args.repeats}, s")  # fmt: skip
    print("  " + " " * 8 + " ".join(f"{head:>10}" for head in COLUMNS.values()))
    median = statistics.median
    for jobs, done in batches.items():
        columns = " ".join(f"{median(getattr(b, name) for b in done):10.2f}" for name in COLUMNS)
        print(f"  jobs {jobs:<3}{columns}  (walls: {', '.join(f'{b.wall:.1f}' for b in done)})")
    speedup = median(b.wall for b in batches[1]) / median(b.wall for b in batches[args.jobs])
    serial = median(b.cpu - b.runs_cpu for b in batches[1])
    total = median(b.cpu for b in batches[1])
    fraction = serial / total
    amdahl = 1 / (fraction + (1 - fraction) / args.jobs)
    costs = [median(each) for each in zip(*([c for _, _, c in b.runs] for b in batches[1]), strict=True)]
    balanced = total / (serial + longest_first(costs, args.jobs))
    print(f"  speed-up jobs {args.jobs} over jobs 1: {speedup:.2f}x (wall)")
    print(f"  jobs 1's serial part: {serial:.2f} s of {total:.2f} s CPU (s = {fraction:.1%}): "
          f"Amdahl's bound {amdahl:.2f}x, {balanced:.2f}x with the runs' imbalance")  # fmt: skip


if __name__ == "__main__":
    main()
