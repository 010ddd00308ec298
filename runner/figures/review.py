"""The figures a reviewer asks for beside the paper's, per run, each a PDF and a 300-dpi PNG one column wide.

- `error_norm`: the position error magnitude |e| = |p_ref - p| (m) against time, disturbances marked;
- `error_path`: reference minus truth in the reference's heading frame (theta_ref): along-track
  (+: the robot lags behind), cross-track (+: the reference is to the robot's left), heading (rad);
- `commands`: v and w commanded, and the wheel speeds sent and given to the motors, against the
  wheel-speed limit (and the top speed r * limit for v) from the robot's model;
- `estimation_error` (robots whose estimator has a covariance): estimate minus truth in x, y and
  heading with the band of 2 standard deviations from P;
- `nees_nis` (the same robots): the run's NEES of the pose and the NIS of the fixes and the gyro,
  with their two-sided 95 % chi-square bounds;
- `disturbance_zoom` (a run with disturbances): |e| around each disturbance window, one panel each;
- `trajectory_time`: reference and truth in the plane with a tick every N s on both, joined, so
  that where the robot lags shows; distinct start and end markers.
A figure with nothing to show (no covariance, no disturbance) is not written.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from runner.analysis.consistency import NIS_SENSORS, has_covariance, nees_per_tick
from runner.core.geometry import wrap_angle
from runner.errors import RunnerError
from runner.estimation.ekf_models import average_chi2_bounds
from runner.figures.fitting import legend_below
from runner.figures.marks import disturbance_windows, draw_windows
from runner.figures.style import FIGURE_SIZE, LEGEND_LIMIT, LINESTYLES, save
from runner.trace.derived import robot_colors, robot_specs
from runner.trace.record import RobotTrace, Trace

#: Height of a figure of stacked panels (in), one column wide.
PANEL_HEIGHT = 1.25
#: At most this many disturbance windows are zoomed on (the first ones).
MAX_ZOOMS = 6
#: A zoom shows this long before a disturbance and at least this long after it (s): its recovery.
ZOOM_BEFORE, ZOOM_AFTER = 1.0, 3.0
#: Same-time ticks on the trajectory: about this many over the run.
TIME_TICKS = 12


def write_review_figures(trace: Trace, out_dir: Path) -> list[Path]:
    """Write this run's reviewer figures (see the module docstring) into `out_dir`; their paths."""
    robots = [
        (robot, color, LINESTYLES[i % len(LINESTYLES)], spec)
        for i, (robot, color, spec) in enumerate(
            zip(trace.robots, robot_colors(trace), robot_specs(trace), strict=True)
        )
        if len(robot["t"])
    ]
    if not robots:
        return []
    t_end = max(float(r["t"][-1]) for r, *_ in robots)
    t0 = min(float(r["t"][0]) for r, *_ in robots)
    windows = disturbance_windows(list(trace.events), t0, t_end)[:MAX_ZOOMS]
    covariant = [entry for entry in robots if has_covariance(entry[0])]
    figures = [
        ("error_norm", 1, lambda f: _error_norm(f, robots, windows)),
        ("error_path", 3, lambda f: _error_path(f, robots)),
        ("commands", 3, lambda f: _commands(f, robots)),
    ]
    if covariant:
        figures += [
            ("estimation_error", 3, lambda f: _estimation_error(f, covariant)),
            ("nees_nis", 3, lambda f: _nees_nis(f, covariant)),
        ]
    if windows:
        figures.append(("disturbance_zoom", len(windows), lambda f: _zooms(f, robots, windows)))
    figures.append(("trajectory_time", 0, lambda f: _trajectory_time(f, robots)))
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, panels, draw in figures:
        size = FIGURE_SIZE if panels <= 1 else (FIGURE_SIZE[0], 0.7 + PANEL_HEIGHT * panels)
        paths += save(out_dir / name, draw, size=size)
    return paths


def position_error(robot: RobotTrace) -> np.ndarray:
    """|p_ref - p| per tick (m)."""
    return np.hypot(robot["x_ref"] - robot["x"], robot["y_ref"] - robot["y"])


def path_frame_errors(robot: RobotTrace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(along-track, cross-track, heading): p_ref - p in the reference's heading frame (m, m) and
    wrap(theta_ref - theta) (rad), per tick."""
    dx, dy, heading = robot["x_ref"] - robot["x"], robot["y_ref"] - robot["y"], robot["theta_ref"]
    along = np.cos(heading) * dx + np.sin(heading) * dy
    cross = -np.sin(heading) * dx + np.cos(heading) * dy
    return along, cross, wrap_angle(heading - robot["theta"])


def wheel_limit(spec: dict) -> tuple[float, float] | None:
    """(wheel-speed limit in rad/s, wheel radius in m) of a robot's model, or None when its URDF
    cannot be read here (a trace loaded away from its files)."""
    from runner.scenario.urdf_check import spec_model

    try:
        model = spec_model(spec, {})
    except (RunnerError, OSError, ValueError, KeyError, TypeError):
        return None
    return float(model.motors.max_speed), float(model.radius)


def _panels(figure: Figure, n: int) -> list:
    return list(figure.subplots(n, 1, sharex=True, squeeze=False)[:, 0])


def _finish(figure: Figure, axes: list, title: str, entries: Sequence[tuple[Any, str]]) -> None:
    for ax in axes:
        ax.grid(True)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    legend_below(figure, entries)


def _robot_entries(robots) -> list[tuple[dict, str]]:
    """A legend entry per robot of several; one saying what the lines are for more than LEGEND_LIMIT."""
    if len(robots) < 2:
        return []
    if len(robots) > LEGEND_LIMIT:
        return [({"color": "0.4"}, f"{len(robots)} robots, a line each")]
    return [({"color": color, "linestyle": dash}, robot.name) for robot, color, dash, _ in robots]


def _error_norm(figure: Figure, robots, windows) -> None:
    (ax,) = _panels(figure, 1)
    for robot, color, dash, _ in robots:
        ax.plot(robot["t"], position_error(robot), color=color, linestyle=dash)
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("|e| (m)")
    _finish(figure, [ax], "position error magnitude", _robot_entries(robots))
    draw_windows(ax, windows)


def _error_path(figure: Figure, robots) -> None:
    axes = _panels(figure, 3)
    for robot, color, dash, _ in robots:
        for ax, values in zip(axes, path_frame_errors(robot), strict=True):
            ax.plot(robot["t"], values, color=color, linestyle=dash)
    for ax, label in zip(
        axes, ("along-track (m)\n+: behind", "cross-track (m)\n+: ref. left", "heading (rad)"), strict=True
    ):
        ax.axhline(0.0, color="0.5", linewidth=0.6, zorder=1)
        ax.set_ylabel(label)
    _finish(figure, axes, "error in the reference's frame", _robot_entries(robots))


def _commands(figure: Figure, robots) -> None:
    axes = _panels(figure, 3)
    entries = []
    for robot, color, dash, spec in robots:
        axes[0].plot(robot["t"], robot["v_cmd"], color=color, linestyle=dash)
        axes[1].plot(robot["t"], robot["w_cmd"], color=color, linestyle=dash)
        for column, width in (("wl_cmd", 1.0), ("wr_cmd", 1.0), ("wl_motor", 0.6), ("wr_motor", 0.6)):
            style = "-" if column.startswith("wl") else "--"
            axes[2].plot(robot["t"], robot[column], color=color, linestyle=style, linewidth=width)
        limit = wheel_limit(spec)
        if limit is not None:
            wheel, radius = limit
            for ax, bound in ((axes[0], wheel * radius), (axes[2], wheel)):
                for sign in (-1, 1):
                    ax.axhline(sign * bound, color=color, linewidth=0.8, linestyle=(0, (1, 1)), zorder=1)
    entries = [
        ({"color": "0.2", "linestyle": "-"}, "left wheel"),
        ({"color": "0.2", "linestyle": "--"}, "right wheel"),
        ({"color": "0.2", "linewidth": 0.6}, "thin: at the motors"),
        ({"color": "0.2", "linestyle": (0, (1, 1))}, "limit"),
    ]
    entries += _robot_entries(robots)
    for ax, label in zip(axes, ("v (m/s)", "w (rad/s)", "wheels (rad/s)"), strict=True):
        ax.set_ylabel(label)
    _finish(figure, axes, "commands against the wheel-speed limit", entries)


def _estimation_error(figure: Figure, robots) -> None:
    axes = _panels(figure, 3)
    for robot, color, dash, _ in robots:
        t = robot["t"]
        errors = (
            robot["x_est"] - robot["x"],
            robot["y_est"] - robot["y"],
            wrap_angle(robot["theta_est"] - robot["theta"]),
        )
        for ax, error, variance in zip(axes, errors, ("P_xx", "P_yy", "P_tt"), strict=True):
            sigma2 = 2.0 * np.sqrt(np.clip(robot[variance], 0.0, None))
            ax.fill_between(t, -sigma2, sigma2, color=color, alpha=0.2, linewidth=0)
            ax.plot(t, error, color=color, linestyle=dash)
    for ax, label in zip(axes, ("x (m)", "y (m)", "heading (rad)"), strict=True):
        ax.set_ylabel(label)
    entries = [
        ({"color": "0.3"}, "estimate - truth"),
        ({"color": "0.3", "alpha": 0.3, "linewidth": 5}, "± 2σ from P"),
    ]
    _finish(figure, axes, "estimation error and its 2σ band", entries + _robot_entries(robots))


def _nees_nis(figure: Figure, robots) -> None:
    axes = _panels(figure, 3)
    for robot, color, _, _ in robots:
        t = robot["t"]
        lo, hi = average_chi2_bounds(1, 3)
        _bounded(axes[0], t, nees_per_tick(robot), np.full_like(t, lo), np.full_like(t, hi), color)
        for ax, (column, dof, counts) in zip(axes[1:], NIS_SENSORS.values(), strict=True):
            count = sum(np.nan_to_num(robot.get(c)) for c in counts)
            lo, hi = average_chi2_bounds(count, dof)
            _bounded(ax, t, robot.get(column), lo, hi, color)
    for ax, label in zip(axes, ("pose NEES\n(3 dof)", "fix NIS\n(2 dof)", "gyro NIS\n(1 dof)"), strict=True):
        ax.set_ylabel(label)
        if any(len(line.get_xdata()) for line in ax.get_lines()):
            ax.set_yscale("log")
        else:
            ax.text(0.5, 0.5, "not recorded", transform=ax.transAxes, ha="center", va="center")
    entries = [
        ({"color": "0.3"}, "this run"),
        ({"color": "C3", "linestyle": "--", "linewidth": 0.8}, "95 % χ² bounds"),
    ]
    robot_entries = [(style | {"linestyle": "-"}, text) for style, text in _robot_entries(robots)]  # solid
    _finish(figure, axes, "consistency of the estimator (one run)", entries + robot_entries)


def _bounded(ax, t, values, lo, hi, color) -> None:
    """Per-tick values (solid and thin: a dashed line of thousands of ticks costs seconds) within bounds."""
    shown = np.isfinite(values) & (values > 0)
    ax.plot(t[shown], values[shown], color=color, linewidth=0.6)
    bounded = np.isfinite(lo) & np.isfinite(hi)
    ax.plot(t[bounded], lo[bounded], color="C3", linestyle="--", linewidth=0.8)
    ax.plot(t[bounded], hi[bounded], color="C3", linestyle="--", linewidth=0.8)


def _zooms(figure: Figure, robots, windows) -> None:
    axes = list(figure.subplots(len(windows), 1, squeeze=False)[:, 0])
    for ax, window in zip(axes, windows, strict=True):
        lo, hi = window.start - ZOOM_BEFORE, window.end + max(ZOOM_AFTER, window.end - window.start)
        for robot, color, dash, _ in robots:
            t = robot["t"]
            near = (t >= lo) & (t <= hi)
            ax.plot(t[near], position_error(robot)[near], color=color, linestyle=dash)
        if window.end > window.start:
            ax.axvspan(window.start, window.end, color="0.55", alpha=0.15, linewidth=0, zorder=0)
        else:
            ax.axvline(window.start, color="0.35", linewidth=0.8, linestyle=(0, (2, 1.5)), zorder=0.5)
        ax.set_xlim(lo, hi)
        ax.set_ylim(bottom=0.0)
        ax.set_ylabel("|e| (m)")
        ax.set_title(f"{window.label} at {window.start:g} s", fontsize=8)
        ax.grid(True)
    axes[-1].set_xlabel("time (s)")
    figure.suptitle("position error around each disturbance", fontsize=9)
    legend_below(figure, _robot_entries(robots))


def tick_step(duration: float) -> float:
    """A round step (1, 2 or 5 x 10^k s) giving about TIME_TICKS ticks over `duration` s."""
    raw = max(duration, 1e-9) / TIME_TICKS
    decade = 10.0 ** math.floor(math.log10(raw))
    return next(m * decade for m in (1.0, 2.0, 5.0, 10.0) if m * decade >= raw)


def time_ticks(t: np.ndarray, step: float) -> np.ndarray:
    """Indices of the ticks nearest to 0, step, 2 step, ... within the recorded span."""
    marks = np.arange(math.ceil(t[0] / step - 1e-9), math.floor(t[-1] / step + 1e-9) + 1) * step
    return np.unique(np.clip(np.searchsorted(t, marks - 1e-9), 0, len(t) - 1))


def _trajectory_time(figure: Figure, robots) -> None:
    ax = figure.add_subplot()
    t_end = max(float(r["t"][-1] - r["t"][0]) for r, *_ in robots)
    step = tick_step(t_end)
    for robot, color, dash, _ in robots:
        ticks = time_ticks(robot["t"], step)
        ax.plot(robot["x_ref"], robot["y_ref"], color="0.55", linewidth=0.8, linestyle=(0, (3, 2)), zorder=1)
        ax.plot(robot["x"], robot["y"], color=color, linestyle=dash, zorder=2)
        for k in ticks:
            ax.plot(
                [robot["x_ref"][k], robot["x"][k]],
                [robot["y_ref"][k], robot["y"][k]],
                color="0.35",
                linewidth=0.5,
                zorder=3,
            )
        ax.plot(robot["x_ref"][ticks], robot["y_ref"][ticks], "o", color="0.55", markersize=2.5, zorder=4)
        ax.plot(robot["x"][ticks], robot["y"][ticks], "o", color=color, markersize=2.5, zorder=4)
        ax.plot(
            robot["x"][0],
            robot["y"][0],
            "^",
            color=color,
            markersize=6,
            markeredgecolor="k",
            markeredgewidth=0.5,
            zorder=5,
        )
        ax.plot(
            robot["x"][-1],
            robot["y"][-1],
            "s",
            color=color,
            markersize=5,
            markeredgecolor="k",
            markeredgewidth=0.5,
            zorder=5,
        )
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"trajectory, a tick every {step:g} s")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    entries = [
        ({"color": "0.55", "linestyle": (0, (3, 2)), "marker": "o"}, "reference"),
        ({"color": "0.35", "linewidth": 0.5}, "same time"),
        ({"color": "0.3", "marker": "^", "linestyle": "None", "markeredgecolor": "k"}, "start"),
        ({"color": "0.3", "marker": "s", "linestyle": "None", "markeredgecolor": "k"}, "end"),
    ]
    entries += _robot_entries(robots) or [({"color": robots[0][1], "marker": "o"}, "truth")]
    legend_below(figure, entries)
