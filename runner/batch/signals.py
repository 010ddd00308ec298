"""Clean stops: SIGINT and SIGTERM become a stop request the batch acts on, not a sudden death.

While a batch runs, the first SIGINT or SIGTERM is recorded (and wakes the pool through a pipe);
in-process runs get an `Interrupted` exception instead, so the simulation stops where it is and
every `finally` cleans up. The exit code is 128 + the signal number (130, 143).
"""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """The batch was asked to stop by a signal."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopRequest:
    """The first stop signal received (None: none yet), and a file descriptor readable once there is one."""

    def __init__(self, wakeup_fd: int):
        self.signum: int | None = None
        self.wakeup_fd = wakeup_fd
        self.raising = False  # raise Interrupted from the handler (for work done in this process)

    def _handle(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum
        if self.raising:
            self.raising = False  # once: the clean-up that follows must not be interrupted
            raise Interrupted(signum)


@contextmanager
def stop_request() -> Iterator[StopRequest]:
    """Handle SIGINT and SIGTERM as a stop request inside the block; the old handlers come back after."""
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    request = StopRequest(read_fd)
    old = {sig: signal.signal(sig, request._handle) for sig in SIGNALS}
    old_wakeup = signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    try:
        yield request
    finally:
        signal.set_wakeup_fd(old_wakeup)
        for sig, handler in old.items():
            signal.signal(sig, handler)
        os.close(read_fd)
        os.close(write_fd)
