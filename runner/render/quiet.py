"""Silence what C libraries (PyBullet, EGL, Mesa) write to file descriptors 1 and 2.

Python's `sys.stdout` redirection does not reach C code, so `quiet()` points the descriptors
themselves at /dev/null, flushing C's stdio buffers before it restores them (else buffered lines
would surface later, at exit). `RUNNER_VERBOSE=1` in the environment (the CLI's `--verbose`; render
workers inherit it) lets everything through.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import sys

VERBOSE_ENV = "RUNNER_VERBOSE"


def verbose() -> bool:
    """Whether the environment asks for the C libraries' output."""
    return os.environ.get(VERBOSE_ENV, "") not in ("", "0")


@functools.lru_cache(maxsize=1)
def _libc():
    return ctypes.CDLL(None)


def _flush_c_stdio() -> None:
    with contextlib.suppress(OSError, AttributeError):
        _libc().fflush(None)


@contextlib.contextmanager
def quiet():
    """Meanwhile, what anything in this process writes to fds 1 and 2 goes to /dev/null (unless verbose)."""
    if verbose():
        yield
        return
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError, OSError):
            stream.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        _flush_c_stdio()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
