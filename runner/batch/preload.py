"""The workers' forkserver, started as early as the batch knows it will want workers: it loads the
simulator (and matplotlib, for figures) once for every worker, on another core, while the batch's
own process reads the scenarios; the batch's process never loads the simulator itself. Light on
purpose: imported before anything else of the batch, so that the server starts at once.
"""

from __future__ import annotations

import multiprocessing.context
import multiprocessing.forkserver

from runner.batch.signals import ignored_by_children

#: What a worker process does with each job ("module:function"): imported in the workers, and in the
#: batch's process only for jobs it runs itself (`--jobs 1`), since it loads the simulator.
WORK = "runner.batch.worker:run_job"
#: Imported by the workers for the figures of their runs.
FIGURES = "runner.figures.plots"
#: Imported by the workers for any run with an EKF: filterpy loads scipy.stats (0.7 s). Loaded once
#: here, not once per worker: on scenarios/ the runs' CPU time at --jobs 2 went from 15.4 s to
#: 12.8 s (--jobs 1: 13.0 s), and the batch from 1.55x to 1.66x (`benchmarks/bench_batch.py`).
ESTIMATION = "runner.estimation.ekf"


def start_workers(figures: bool = True) -> multiprocessing.context.BaseContext:
    """The forkserver context, its server started now (in the background: this returns at once) with
    the work's module, the EKF's and, with `figures`, matplotlib's preloaded. A server already running
    is kept, with what it preloaded."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([WORK.partition(":")[0], ESTIMATION, *([FIGURES] if figures else [])])
    with ignored_by_children():  # it loads for seconds on a busy machine: stop signals are ours
        multiprocessing.forkserver.ensure_running()
    return context
