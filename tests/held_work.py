"""Batch work for tests of stops (`runner.batch.preload.WORK = "held_work:run_job"`): the runner's own
`run_job`, except that a run whose name starts with "held" does not hand its result back once done. It
says so with a file `<name>.held` beside the batch's --out folder and waits to be stopped: a run whose
result is still on its way to the batch when the stop comes, every time, on any machine.
"""

import time

from runner.batch.worker import run_job as runner_job


def run_job(job):
    result = runner_job(job)
    if job.scenario.name.startswith("held"):
        (job.out_root.parent / f"{job.scenario.name}.held").touch()
        while True:  # until the batch stops this worker
            time.sleep(1)
    return result
