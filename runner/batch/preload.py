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
# The EKF's filterpy (it loads scipy.stats: 0.65 s) is not preloaded: the forkserver would serve no
# worker until it had loaded, and most runs need none. A worker loads it for its first EKF run, while
# the others run: on scenarios/ (one EKF run in 38) the first run starts 0.5 s after the command, not
# 1.2 s; on a batch of EKF runs only, both workers load it side by side, in the same wall time
# (`benchmarks/bench_batch.py`).


def start_workers(figures: bool = True) -> multiprocessing.context.BaseContext:
    """The forkserver context, its server started now (in the background: this returns at once) with
    the work's module and, with `figures`, matplotlib's preloaded. A server already running
    is kept, with what it preloaded."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([WORK.partition(":")[0], *([FIGURES] if figures else [])])
    with ignored_by_children():  # it loads for seconds on a busy machine: stop signals are ours
        multiprocessing.forkserver.ensure_running()
    return context
