"""Progress bars: none off a terminal, and a bar whose work turns out shorter ends full."""

from __future__ import annotations

import io

from runner import progress


def test_no_bar_off_a_terminal(monkeypatch):
    monkeypatch.setattr(progress, "interactive", lambda: False)
    with progress.bar(10, "run", "s") as update:
        assert update is None


def test_a_bar_takes_the_total_the_work_reports(monkeypatch):
    """A run that ended early has a shorter video (its end card included): its bar ends full, at the
    frames it has, not short of those of the full duration."""
    import tqdm

    bars = []

    class Recorded(tqdm.tqdm):
        def close(self):
            bars.append((self.n, self.total))
            super().close()

    monkeypatch.setattr(progress, "interactive", lambda: True)
    monkeypatch.setattr(progress.sys, "stderr", io.StringIO())
    monkeypatch.setattr(tqdm, "tqdm", Recorded)
    with progress.bar(750, "run video", "frame") as update:
        assert update is not None
        update(0, 135)
        update(135, 135)
    assert bars == [(135, 135)]
