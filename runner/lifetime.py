"""Child processes that die with their parent: a parent-death signal on Linux, a watchdog elsewhere.

Called first thing in every worker process (batch workers, render workers), so that no process
outlives the command even when the parent is killed with SIGKILL and cannot clean up.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1
#: How often the watchdog looks at its parent, s.
WATCH_PERIOD = 0.5


def die_with_parent(parent_pid: int) -> None:
    """Make this process end when `parent_pid` (the process that started it) ends; ignore Ctrl-C.

    Ctrl-C reaches a whole process group: the parent decides what its workers do about it.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    threading.Thread(target=_watch, args=(parent_pid,), daemon=True, name="die-with-parent").start()


def _watch(parent_pid: int) -> None:
    """Kill this process once it has been re-parented (its parent died before or after prctl)."""
    while os.getppid() == parent_pid:
        time.sleep(WATCH_PERIOD)
    os.kill(os.getpid(), signal.SIGKILL)
