"""A small pool of worker processes that survives a dead worker and stops on request.

Each worker is a process with its own pipe; it takes one task at a time. A worker that dies (an
out-of-memory kill, a segfault) costs only its task, which is run again when `retry` says so and
otherwise becomes `died(task, reason)`; a fresh worker takes its place. A stop request terminates
the running workers and leaves the queued tasks undone (a worker that dies while the batch stops is
not retried). Workers ignore Ctrl-C (the parent decides) and die with the parent.
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing
import os
import signal
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from runner.batch.signals import StopRequest
from runner.lifetime import die_with

#: How long a terminated worker may take to go before it is killed, s.
TERMINATE_GRACE = 5.0


@dataclass
class _Worker:
    process: Any  # multiprocessing's Process
    conn: Connection
    task: int | None = None  # index of the task it is running


def imported(name: str) -> Callable[[Any], Any]:
    """The function named "module:function", its module imported if need be."""
    module, _, function = name.partition(":")
    return getattr(importlib.import_module(module), function)


def _serve(conn: Connection, work_name: str, batch_pid: int) -> None:
    """A worker's life: run each task received until None, or until the batch's process ends.

    `work_name` ("module:function") is imported only once the worker is bound to the batch's life.
    """
    die_with(batch_pid)
    work = imported(work_name)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the forkserver ignores it (`signals.ignored_by_children`)
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        conn.send(work(task))


def run_pool(
    tasks: list,
    workers: int,
    work: str,
    *,
    died: Callable[[Any, int, str], Any],
    on_done: Callable[[int, Any], None],
    stop: StopRequest,
    late: Callable[[Any], bool] = lambda result: True,
    retry: Callable[[Any], Any] = lambda task: None,
    context=None,
) -> dict[int, Any]:
    """Run `work(task)` for each task on `workers` processes; returns {task index: result}. `work` is
    "module:function", imported in the workers only (the module may load what this process need not).

    `died(task, pid, reason)` cleans up after a task whose worker died or was terminated and returns
    the result that stands for it, unless `retry(task)` gives a task to run in its place next (None:
    none); `on_done(index, result)` hears each result as it comes. After a stop
    request the tasks not finished are missing from the result; a result that was already on its way
    counts if `late(result)`.
    """
    context = context or multiprocessing.get_context("forkserver")
    tasks = list(tasks)  # a retried task takes the place of the one lost
    queue = list(range(len(tasks)))[::-1]
    done: dict[int, Any] = {}
    pool: list[_Worker] = []

    def start() -> _Worker:
        parent_end, child_end = context.Pipe()
        process = context.Process(
            target=_serve,
            args=(child_end, work, os.getpid()),
            daemon=True,
        )
        process.start()
        child_end.close()
        return _Worker(process, parent_end)

    def finish(index: int, result) -> None:
        done[index] = result
        on_done(index, result)

    try:
        while (queue or any(w.task is not None for w in pool)) and stop.signum is None:
            while len(pool) < workers and len(queue) > sum(w.task is None for w in pool):
                pool.append(start())
            for worker in pool:
                if worker.task is None and queue:
                    _assign(worker, queue.pop(), tasks)
            busy = [w for w in pool if w.task is not None]
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy] + [stop.wakeup_fd])
            if stop.signum is not None:
                break
            if stop.wakeup_fd in ready:
                os.read(stop.wakeup_fd, 512)  # a signal that is not a stop request
            for worker in busy:
                if worker.conn in ready or worker.process.sentinel in ready:
                    result = _receive(worker)
                    index, worker.task = worker.task, None
                    assert index is not None  # a busy worker has a task
                    if result is None:
                        pool.remove(worker)
                        lost = died(tasks[index], worker.process.pid, _death(worker.process))
                        again = retry(tasks[index]) if stop.signum is None else None
                        if again is not None:
                            tasks[index] = again
                            queue.append(index)  # next: the queue is taken from its end
                        elif stop.signum is None:  # a death while the batch stops is a stopped task
                            finish(index, lost)
                    else:
                        finish(index, result[0])
    finally:
        for worker in [w for w in pool if w.task is not None and w.conn.poll()]:
            result = _receive(worker)
            if result is not None and late(result[0]):
                index, worker.task = worker.task, None
                assert index is not None  # (selected for its task)
                finish(index, result[0])
        _end(pool, tasks, died)
    return done


def _assign(worker: _Worker, index: int, tasks: list) -> None:
    worker.task = index
    with contextlib.suppress(OSError):  # it died: its sentinel says so and the task is reported as died
        worker.conn.send(tasks[index])


def _receive(worker: _Worker) -> tuple | None:
    """(result,) from a worker, or None when it died without one."""
    try:
        if worker.conn.poll():
            return (worker.conn.recv(),)
    except (EOFError, OSError):
        pass
    return None


def _death(process) -> str:
    process.join(TERMINATE_GRACE)
    code = process.exitcode
    if code is not None and code < 0:
        name = signal.Signals(-code).name
        hint = " (out of memory?)" if -code == signal.SIGKILL else ""
        return f"its worker process was killed by {name}{hint}"
    return f"its worker process exited with code {code}"


def _end(pool: list[_Worker], tasks: list, died: Callable) -> None:
    """Stop every worker: idle ones are told to go, busy ones terminated (their tasks are undone)."""
    for worker in pool:
        if worker.task is None:
            try:
                worker.conn.send(None)
            except OSError:
                worker.process.terminate()
        else:
            worker.process.terminate()
    for worker in pool:
        worker.process.join(TERMINATE_GRACE)
        if worker.process.is_alive():
            worker.process.kill()
            worker.process.join()
        if worker.task is not None:
            died(tasks[worker.task], worker.process.pid, "stopped")
        worker.conn.close()
