"""Progress bars in a terminal (tqdm, on stderr); nothing at all when stderr is not a terminal (CI)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager


def interactive() -> bool:
    """Whether bars are wanted: stderr is a terminal."""
    return sys.stderr.isatty()


@contextmanager
def bar(total: float, description: str, unit: str) -> Iterator[Callable[[float], None] | None]:
    """A bar from 0 to `total`; yields `set(done)`, or None (no bar) when not interactive."""
    if not interactive():
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=description, unit=unit, leave=False, dynamic_ncols=True) as shown:

        def set_done(done: float) -> None:
            shown.update(done - shown.n)

        yield set_done
