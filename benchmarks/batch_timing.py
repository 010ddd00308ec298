"""The work of the benchmark's batches (`bench_batch.py`): the runner's own `run_job`, with each run's
name, span (perf_counter: CLOCK_MONOTONIC, one clock for every process), its process's CPU time so
far and the run's own appended to the file $BENCH_SPANS as `["run", name, start, end, cpu so far,
cpu]`, one JSON line per run (one write: lines do not mix).

Imported where runs run: in the forkserver with the simulator (as `runner.batch.worker` is), or in
the batch's own process with --jobs 1.
"""

from __future__ import annotations

import json
import os
import time

from runner.batch.worker import run_job as runner_job


def run_job(job):
    """`runner.batch.worker.run_job(job)`, timed."""
    start, cpu = time.perf_counter(), time.process_time()
    result = runner_job(job)
    end, used = time.perf_counter(), time.process_time() - cpu
    line = json.dumps(["run", job.scenario.name, start, end, cpu, used]) + "\n"
    with open(os.environ["BENCH_SPANS"], "a", encoding="utf-8") as spans:
        spans.write(line)
    return result
