"""Batch work for the test of a worker's memory (`runner.batch.preload.WORK = "fault_work:run_job"`):
the runner's own `run_job`, with the page faults each run took (its process's minor faults before and
after) appended to the file $FAULTS as `PID FAULTS` lines.
"""

import os
import resource

from runner.batch.worker import run_job as runner_job


def run_job(job):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    result = runner_job(job)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    with open(os.environ["FAULTS"], "a", encoding="utf-8") as lines:
        lines.write(f"{os.getpid()} {faults}\n")
    return result
