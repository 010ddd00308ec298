"""Paper-style figures of a Trace, as PNG files (matplotlib, Agg canvas: headless, no pyplot state).

Per run (`write_figures`), every robot overlaid in its colour:
- error_x.png, error_y.png, error_theta.png: reference minus truth in the world frame against time
  (m, m, rad wrapped to [-pi, pi)), as the paper's Figs 7, 8, 11, 12;
- trajectory.png: the true path (solid) against the reference (dashed) in the plane, equal scales,
  plus the believed path (dotted) of robots with an estimator, as Figs 9, 13;
- gain.png: the gain g used for each command against time, as Figs 10, 14.

Across runs (`write_comparison_figures`), the same kinds with `compare_` prefixed to the file names,
every variant overlaid and labelled, so the cases of the paper's Table 1 read at a glance.
Every file is written to a temporary name and renamed when complete.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from runner.results import write_atomically
from runner.trace.derived import has_estimator, robot_colors, robot_specs, tracking_errors
from runner.trace.record import RobotTrace, Trace

#: The figures, in file order: kind -> y label of the time plots (the trajectory is x against y).
KINDS = {
    "error_x": "x error (m)",
    "error_y": "y error (m)",
    "error_theta": "heading error (rad)",
    "trajectory": "y (m)",
    "gain": "g",
}
FIGURE_SIZE = (6.4, 4.0)  # inches
DPI = 120

# One curve of a figure: its label, colour, the robot's record and its scenario dict.
Curve = tuple[str, tuple, RobotTrace, dict]


def write_figures(trace: Trace, out_dir: str | Path) -> list[Path]:
    """Write this run's figures into `out_dir`; returns their paths in a fixed order."""
    multi = len(trace.robots) > 1
    curves = [
        (robot.name if multi else "actual", color, robot, spec)
        for robot, color, spec in zip(trace.robots, robot_colors(trace), robot_specs(trace), strict=True)
    ]
    return _write_all(curves, Path(out_dir), prefix="", title=trace.scenario.get("name", ""))


def write_comparison_figures(labelled_traces: list[tuple[str, Trace]], out_dir: str | Path) -> list[Path]:
    """Write one figure per kind with every (label, trace) overlaid into `out_dir`; returns the paths.

    Variants take the default colour cycle in order; a trace with several robots gives one curve per
    robot, labelled `label/robot`.
    """
    curves = []
    for label, trace in labelled_traces:
        for robot, spec in zip(trace.robots, robot_specs(trace), strict=True):
            name = f"{label}/{robot.name}" if len(trace.robots) > 1 else label
            curves.append((name, f"C{len(curves) % 10}", robot, spec))
    return _write_all(curves, Path(out_dir), prefix="compare_", title="comparison")


def _write_all(curves: list[Curve], out_dir: Path, prefix: str, title: str) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for kind, ylabel in KINDS.items():
        if kind == "trajectory":
            draw = functools.partial(_trajectory_plot, curves=curves, title=title)
        else:
            draw = functools.partial(_time_plot, curves=curves, kind=kind, ylabel=ylabel, title=title)
        paths.append(out_dir / f"{prefix}{kind}.png")
        _save(paths[-1], draw)
    return paths


def _series(robot: RobotTrace, kind: str) -> np.ndarray:
    """The values a time plot of `kind` shows, per tick."""
    if kind == "gain":
        return robot["g"]
    return tracking_errors(robot)[kind.removeprefix("error_")]


def _time_plot(ax: Axes, curves: list[Curve], kind: str, ylabel: str, title: str) -> None:
    for label, color, robot, _ in curves:
        ax.plot(robot["t"], _series(robot, kind), color=color, label=label, linewidth=1.2)
    if kind != "gain":
        ax.axhline(0.0, color="0.6", linewidth=0.8)
    ax.set(xlabel="time (s)", ylabel=ylabel, title=f"{title}: {ylabel}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def _trajectory_plot(ax: Axes, curves: list[Curve], title: str) -> None:
    references = []
    for label, color, robot, spec in curves:
        reference = np.stack([robot["x_ref"], robot["y_ref"]])
        if not any(r.shape == reference.shape and np.allclose(r, reference) for r in references):
            references.append(reference)
            ax.plot(
                *reference,
                color="0.35",
                linestyle="--",
                linewidth=1.0,
                label=None if references[1:] else "reference",
            )
        ax.plot(robot["x"], robot["y"], color=color, linewidth=1.4, label=label)
        if has_estimator(spec):
            ax.plot(
                robot["x_est"],
                robot["y_est"],
                color=color,
                linestyle=":",
                linewidth=1.0,
                label=f"{label} (believed)",
            )
        ax.plot(robot["x"][0], robot["y"][0], "o", color=color, markersize=4)
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"{title}: trajectory")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def _save(path: Path, draw: Callable[[Axes], None]) -> None:
    """Draw one figure with `draw(axes)` and write it as PNG to `path`, atomically."""
    figure = Figure(figsize=FIGURE_SIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    draw(figure.add_subplot())
    write_atomically(path, lambda tmp: figure.savefig(tmp, format="png", metadata={"Software": None}))
