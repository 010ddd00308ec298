"""PyBullet, imported once and quietly: its C module prints a build banner on stderr at import,
which would garble the CLI's one-line error messages."""

from __future__ import annotations

import os


def _import_quietly():
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet

        return pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


pybullet = _import_quietly()
