"""The batch on Ray: each job (a variant at one seed) is one Ray task, on this machine or a cluster.

The same contract as the local pool (`runner.batch.jobs.run_jobs`): jobs in, results in job order,
`on_done` hears each as it comes, a stop request leaves the rest undone. A task runs its job in a
temporary folder on its worker and sends back the JobResult with the folder's files as bytes; this
process (the driver) writes every results folder, staged and swapped in as a local run does
(`runner.results.write_folder`), so workers need no shared file system: the robots' URDF files
travel with the task, with the meshes and textures they name relative to themselves (package:// and
absolute names do not: keep those at one path on every machine). It writes a folder only as it
reports the run, as the local batch swaps one in (`runner.batch.jobs`): a stop leaves no folder
that was not reported. A job that crashes or diverges comes back as a failed JobResult as it would
locally; a task whose worker dies (killed, out of memory, its node lost) is run once more, as
locally (`runner.batch.jobs.retried`), and dying again is a "died" result naming Ray's error.

Ray is an optional extra (`pip install '.[ray]'`) and is imported only here, only when called.
"""

from __future__ import annotations

import dataclasses
import signal
import socket
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from runner.batch.jobs import Job, JobResult, retried
from runner.batch.signals import SIGNALS, StopRequest
from runner.batch.worker import run_job
from runner.progress import bar
from runner.results import folder_files, write_folder
from runner.scenario.urdf_check import spec_model

#: How often the driver looks for a stop request while it waits for tasks, s.
POLL = 0.25
#: How long a cluster's HOST:PORT may take to accept a connection before it counts as not there, s.
CONNECT_TIMEOUT = 5.0
INSTALL_HINT = "the Ray backend needs Ray: pip install 'diffdrive-runner[ray]' (or pip install '.[ray]')"


class RayUnavailable(RuntimeError):
    """No Ray to run on: not installed, or the cluster asked for cannot be joined."""


class RayMissing(RayUnavailable):
    """Ray is not installed."""


def require_ray():
    """The `ray` module, or RayMissing with the one line that says how to install it."""
    try:
        import ray
    except ImportError as exc:
        raise RayMissing(INSTALL_HINT) from exc
    return ray


def run_on_worker(job: Job, urdfs: dict[str, dict[str, bytes]]) -> tuple[JobResult, dict[str, bytes] | None]:
    """A Ray task's body: run `job` in a temporary folder; its result and the folder's files (None: none).

    `urdfs` are the robots' URDF trees by the driver's URDF path (`_urdfs`): the worker writes each
    into the folder with the same relative paths (so the results folder's `robots/` is the same) and
    runs the URDF there.
    """
    with tempfile.TemporaryDirectory(prefix="runner-ray-") as tmp:
        here = {}
        for k, (source, tree) in enumerate(sorted(urdfs.items())):
            for relative, content in tree.items():
                path = Path(tmp, "urdf", str(k), relative)
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(content)
            here[source] = str(Path(tmp, "urdf", str(k), next(iter(tree))))
        robots = [robot.model_copy(update={"urdf": here[robot.name]}) for robot in job.scenario.robots]
        scenario = job.scenario.model_copy(update={"robots": robots})
        out_root = None if job.out_root is None else Path(tmp, "out")
        result = run_job(dataclasses.replace(job, scenario=scenario, out_root=out_root, show_progress=False))
        files = folder_files(Path(result.out_dir)) if result.out_dir else None
    return dataclasses.replace(result, out_dir=None), files


def _urdfs(job: Job) -> dict[str, dict[str, bytes]]:
    """The job's robot models as files (`RobotModel.files`: the URDF first, then its assets), read
    here (the driver): workers need not have them."""
    return {robot.name: spec_model(robot, job.scenario.packages).files() for robot in job.scenario.robots}


def unreachable(address: str | None) -> str | None:
    """Why a cluster's "HOST:PORT" (or "ray://HOST:PORT") does not accept a TCP connection within
    CONNECT_TIMEOUT, or None (also for "auto" and anything else Ray parses itself). Ray's own join
    retries for minutes at an address where nothing listens; this answers in seconds."""
    host, colon, port = (address or "").removeprefix("ray://").rpartition(":")
    if not colon or not host or not port.isdigit():
        return None
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT):
            return None
    except OSError as exc:
        return f"nothing accepts a connection at {host}:{port} ({exc.strerror or exc})"


def run_ray(
    jobs: list[Job],
    workers: int,
    stop: StopRequest,
    on_done: Callable[[JobResult], None] | None = None,
    address: str | None = None,
) -> list[JobResult]:
    """Run jobs as Ray tasks; the results in job order (after a stop request, the finished ones).

    Without `address`, and unless Ray is already initialised in this process, a local Ray of
    `workers` CPUs is started for the batch and shut down after it; `address` ("auto", or a
    cluster's "HOST:PORT" or "ray://HOST:PORT") joins an existing Ray instead.
    """
    ray = require_ray()
    started = not ray.is_initialized()
    if started:
        local = {"num_cpus": workers} if address is None else {}
        ours = {sig: signal.getsignal(sig) for sig in SIGNALS}
        problem = unreachable(address)
        if problem:
            raise RayUnavailable(f"cannot join Ray at {address}: {problem}")
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False, **local)
        except ConnectionError as exc:  # `--address auto` with no Ray running, say
            raise RayUnavailable(f"cannot join Ray at {address}: {exc}") from exc
        for sig, handler in ours.items():  # Ray sets its own (SIGTERM: exit 1, no reports)
            signal.signal(sig, handler)
    task = ray.remote(num_cpus=1, max_retries=0)(run_on_worker)
    done: dict[int, JobResult] = {}
    pending = {}
    jobs = list(jobs)  # a retried job takes the place of the one lost
    try:
        pending = {task.remote(job, _urdfs(job)): index for index, job in enumerate(jobs)}
        with bar(len(jobs), "runs", "run") as update:
            while pending and stop.signum is None:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=POLL)
                for ref in ready:
                    index = pending.pop(ref)
                    again = _finish(ray, ref, jobs[index], index, done, on_done, retry=stop.signum is None)
                    if again is not None:
                        jobs[index] = again
                        pending[task.remote(again, _urdfs(again))] = index
                    if update:
                        update(len(done))
    finally:
        if pending:  # stopped: a run already back counts if it finished; the others are cancelled
            ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0)
            for ref in ready:
                index = pending.pop(ref)
                _finish(ray, ref, jobs[index], index, done, on_done, only_finished=True)
            for ref in pending:
                ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
    return [done[i] for i in sorted(done)]


def _finish(
    ray, ref, job: Job, index: int, done: dict, on_done, only_finished: bool = False, retry: bool = False
) -> Job | None:
    """Take a task's outcome: write its folder here, record its result and tell `on_done`. With
    `retry`, a task whose worker died is not recorded: the job to run again is returned instead."""
    try:
        result, files = ray.get(ref)
    except ray.exceptions.RayTaskError as exc:  # run_job itself failed (it catches the run's errors)
        result, files = _failed(job, "crashed", f"crashed: {exc.cause!r}" if exc.cause else str(exc)), None
    except ray.exceptions.RayError as exc:  # the worker, its node or the object is gone
        result, files = _failed(job, "died", f"its Ray worker died: {type(exc).__name__}"), None
        again = retried(job) if retry else None
        if again is not None:
            return again
    if only_finished and result.kind != "finished":
        return None
    if files is not None and job.out_root is not None:
        out = write_folder(job.out_root / job.scenario.name, files, argv=sys.argv)
        result = dataclasses.replace(result, out_dir=str(out))
    done[index] = result
    if on_done:
        on_done(result)
    return None


def _failed(job: Job, kind: str, reason: str) -> JobResult:
    scenario = job.scenario
    return JobResult(scenario.name, job.group, scenario.seed, kind, None, reason, 0.0, None, job.attempt)
