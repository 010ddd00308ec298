"""The local batch, jobs 1 vs jobs 2: the shipped scenarios (no video, no figures) run as a user runs
them (`runner PATH --jobs N`, a fresh process each), alternated, reported as medians and their ratio
(the machine is shared and noisy). Start-up (imports, the forkserver and its workers) is included.

    python benchmarks/bench_batch.py [--repeats 3] [--path scenarios/] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def batch_time(path: Path, jobs: int, out: Path) -> float:
    """Wall time of one `runner PATH --jobs JOBS --no-video --no-figures`, s."""
    command = [sys.executable, "-m", "runner", str(path), "--jobs", str(jobs), "--no-video", "--no-figures"]
    start = time.perf_counter()
    subprocess.run([*command, "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--path", type=Path, default=REPO / "scenarios")
    parser.add_argument("--jobs", type=int, default=2, help="the parallel batch's jobs (default 2)")
    args = parser.parse_args()
    times: dict[int, list[float]] = {1: [], args.jobs: []}
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        for _ in range(args.repeats):
            for jobs in times:
                times[jobs].append(batch_time(args.path, jobs, Path(tmp) / f"jobs{jobs}"))
    serial, parallel = (statistics.median(times[j]) for j in times)
    print(f"{args.path}: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} at the end")
    for jobs, values in times.items():
        each = ", ".join(f"{v:.1f}" for v in values)
        print(f"  jobs {jobs}: median {statistics.median(values):.1f} s  ({each})")
    print(f"  speed-up jobs {args.jobs} over jobs 1: {serial / parallel:.2f}x")


if __name__ == "__main__":
    main()
