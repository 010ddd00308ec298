"""What a worker does with one job: run it, write its results folder, and say how it went.

The folder is left staged (`runner.results.write_results`): the batch's process swaps it in as it
hears the result (`runner.batch.jobs`), so that a stop that cuts a result off leaves no folder of it.

The only batch module that loads the simulator, the renderer and the metrics: the batch's own
process imports it only when it runs jobs itself (`--jobs 1`); with worker processes, their
forkserver imports it once (`runner.batch.pool.forkserver`), while this process loads the scenarios.
"""

from __future__ import annotations

import ctypes
import functools
import time
import traceback
from pathlib import Path

from runner.api import run
from runner.batch.jobs import Job, JobResult
from runner.errors import RobotModelError, RunnerError
from runner.progress import bar
from runner.render.ffmpeg import EncoderError

#: glibc's mallopt parameters, and what `keep_freed_memory` sets them to, bytes.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD = 32 << 20
_TRIM_THRESHOLD = 64 << 20


class ResultsNotWritten(RunnerError):
    """A run finished but its results folder could not be written."""


@functools.cache  # once per process
def keep_freed_memory() -> None:
    """Keep the memory a run frees for the next run in this process, instead of handing it back to the
    kernel and faulting it in again. glibc's malloc serves blocks over 128 KiB with mmap and trims the
    heap's top past 128 KiB; in a forked worker this went on run after run (on scenarios/ at --jobs 2,
    329k page faults and 0.9 s of kernel time in the runs, against 33k and 0.3 s in one process at
    --jobs 1). Blocks up to 32 MiB now come from the heap, and up to 64 MiB free at its top is kept:
    65-69k faults, 0.3 s. Elsewhere than glibc this does nothing."""
    mallopt = getattr(ctypes.CDLL(None), "mallopt", None)
    if mallopt is not None:
        mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD)
        mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD)


def run_job(job: Job) -> JobResult:
    """Run one job (in a worker process), write its folder staged, and report; never raises for the run
    itself. The result's `out_dir` is the staging folder (`runner.results.commit` swaps it in)."""
    keep_freed_memory()  # a worker runs job after job
    scenario = job.scenario
    start = time.perf_counter()
    try:
        with bar(scenario.duration if job.show_progress else 0, scenario.name, "s") as update:
            result = run(scenario, update if job.show_progress else None)
        out = None
        if job.out_root is not None:
            # Alone, a run's video may use the idle cores; in a parallel batch the runs share them.
            # (The video counts its own frames: fewer for a run that ended early, with its end card.)
            frames = round(scenario.duration * scenario.video.fps) if job.show_progress else 0
            with bar(frames, f"{scenario.name} video", "frame") as shown:
                try:
                    out = result.write(job.out_root, shown, None if job.show_progress else 1, staged=True)
                except (OSError, EncoderError) as exc:  # a full disk, a folder not writable
                    raise ResultsNotWritten(f"cannot write the results: {exc}") from exc
        kind, metrics, failure = "finished", result.metrics, result.trace.failure
    except RobotModelError as exc:
        kind, metrics, failure, out = "invalid", None, str(exc), None
    except ResultsNotWritten as exc:  # nothing half-written: the folder is staged and swapped in whole
        kind, metrics, failure, out = "crashed", None, str(exc), None
    except Exception as exc:  # a crash in one scenario must not take the batch down
        last = traceback.extract_tb(exc.__traceback__)[-1]
        where = f" ({Path(last.filename).name}:{last.lineno})"
        kind, metrics, failure, out = "crashed", None, f"crashed: {type(exc).__name__}: {exc}{where}", None
    return JobResult(
        scenario.name, job.group, scenario.seed, kind, metrics, failure, time.perf_counter() - start,
        None if out is None else str(out), job.attempt,
    )  # fmt: skip
