"""Child processes that end with the process they serve, even one killed without a chance to clean up.

Called first thing in every worker process (batch workers, render workers): a parent-death signal
on Linux for the direct parent, and a watchdog thread for the process served, which for batch
workers is not their parent (that is multiprocessing's forkserver, which lives as long as they do).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1
#: How often the watchdog looks at the process served, s.
WATCH_PERIOD = 0.25


def die_with(pid: int) -> None:
    """End this process (SIGKILL) when process `pid`, or this process's parent, ends; ignore Ctrl-C.

    Ctrl-C reaches a whole process group: the process served decides what its workers do about it.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    parent = os.getppid()
    threading.Thread(target=_watch, args=(pid, parent), daemon=True, name="die-with").start()


def _watch(pid: int, parent: int) -> None:
    while not process_gone(pid) and os.getppid() == parent:
        time.sleep(WATCH_PERIOD)
    os.kill(os.getpid(), signal.SIGKILL)


def process_gone(pid: int) -> bool:
    """Whether process `pid` has ended (a zombie has)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
            return stat.read().rpartition(")")[2].split()[0] in ("Z", "X")
    except OSError:
        return False
