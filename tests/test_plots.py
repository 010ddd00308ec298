"""Figures: the files are written, are PNGs, have fixed names, and nothing half-written is left."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runner.figures.plots import write_comparison_figures, write_figures
from runner.trace.record import COLUMNS, RobotTrace, Trace

NAMES = ["error_x.png", "error_y.png", "error_theta.png", "trajectory.png", "gain.png"]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def made_up_trace(offset: float, robots: tuple[str, ...] = ("robot",), estimator: bool = False) -> Trace:
    """Robots converging onto the unit circle from `offset` m outside it, 3 s at 10 Hz."""
    t = np.arange(30) * 0.1
    records = []
    for i, name in enumerate(robots):
        data = np.zeros((len(t), len(COLUMNS)))
        radius = 1.0 + offset * np.exp(-t) + 0.1 * i
        values = {
            "t": t,
            "x_ref": np.cos(t),
            "y_ref": np.sin(t),
            "theta_ref": t + math.pi / 2,
            "x": radius * np.cos(t),
            "y": radius * np.sin(t),
            "theta": t + math.pi / 2 - 0.1,
            "x_est": radius * np.cos(t) + 0.01 * t,
            "y_est": radius * np.sin(t),
            "g": 2.0 + 28.0 * np.exp(-t),
        }
        for column, v in values.items():
            data[:, COLUMNS.index(column)] = v
        records.append(RobotTrace(name, data))
    specs = [
        {"name": n, "color": [0.2 * i, 0.5, 0.8], "estimator": {"type": "ekf" if estimator else "truth"}}
        for i, n in enumerate(robots)
    ]
    return Trace({"name": "made_up", "duration": 3.0, "robots": specs}, tuple(records))


def assert_pngs(paths, folder, names):
    assert [p.name for p in paths] == names
    for path in paths:
        assert path.parent == folder and path.read_bytes()[:8] == PNG_SIGNATURE
        assert path.stat().st_size > 5000  # more than an empty canvas
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)  # no temporary files left


def test_run_figures_are_written_as_pngs(tmp_path):
    paths = write_figures(made_up_trace(0.5, estimator=True), tmp_path / "figs")
    assert_pngs(paths, tmp_path / "figs", NAMES)


def test_several_robots_share_each_figure(tmp_path):
    paths = write_figures(made_up_trace(0.5, robots=("a", "b")), tmp_path)
    assert_pngs(paths, tmp_path, NAMES)


def test_comparison_figures_overlay_every_variant(tmp_path):
    variants = [
        ("g fixed", made_up_trace(0.5)),
        ("adaptive", made_up_trace(0.3)),
        ("pair", made_up_trace(0.2, ("a", "b"))),
    ]
    paths = write_comparison_figures(variants, tmp_path)
    assert_pngs(paths, tmp_path, [f"compare_{n}" for n in NAMES])


def test_figures_are_reproducible(tmp_path):
    trace = made_up_trace(0.5)
    first = [p.read_bytes() for p in write_figures(trace, tmp_path / "a")]
    second = [p.read_bytes() for p in write_figures(trace, tmp_path / "b")]
    assert first == second


def test_a_variant_that_differs_changes_the_figure(tmp_path):
    one = write_comparison_figures([("a", made_up_trace(0.5))], tmp_path / "one")
    two = write_comparison_figures([("a", made_up_trace(0.5)), ("b", made_up_trace(0.1))], tmp_path / "two")
    for a, b in zip(one, two, strict=True):
        assert a.read_bytes() != b.read_bytes()


@pytest.mark.parametrize(
    "writer", [write_figures, lambda trace, out: write_comparison_figures([("x", trace)], out)]
)
def test_figures_replace_older_files(tmp_path, writer):
    (tmp_path / "gain.png").write_bytes(b"old")
    (tmp_path / "compare_gain.png").write_bytes(b"old")
    for path in writer(made_up_trace(0.5), tmp_path):
        assert path.read_bytes()[:8] == PNG_SIGNATURE
