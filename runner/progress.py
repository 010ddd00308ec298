"""Progress bars in a terminal (tqdm, on stderr); nothing at all when stderr is not a terminal (CI)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager


def interactive() -> bool:
    """Whether bars are wanted: stderr is a terminal."""
    return sys.stderr.isatty()


@contextmanager
def bar(total: float, description: str, unit: str) -> Iterator[Callable[..., None] | None]:
    """A bar from 0 to `total`; yields `set(done, total=None)` (a new total when the work turns out
    longer or shorter), or None (no bar) when not interactive."""
    if not interactive():
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=description, unit=unit, leave=False, dynamic_ncols=True) as shown:

        def set_done(done: float, total: float | None = None) -> None:
            if total is not None and total != shown.total:
                shown.total = total
            shown.update(done - shown.n)

        yield set_done
