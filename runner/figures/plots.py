"""Paper-style figures of a Trace, each as a vector PDF beside a 300-dpi PNG, one column wide.

Per run (`write_figures`), every robot in its scenario colour with its own dash pattern and markers:
- error_x, error_y, error_theta: reference minus truth in the world frame against time (m, m, rad
  wrapped to [-pi, pi)), as the paper's Figs 7, 8, 11, 12;
- trajectory: the true path against the reference in the plane, equal scales, plus the believed path
  (dotted) of robots with an estimator, as Figs 9, 13;
- gain: the gain g (1/m², eq 15) used for each command against time, as Figs 10, 14, of the
  robots whose controller records one (`controller.g`: the adaptive controller's).
Time plots shade disturbance windows and, when the action is over within the first seconds, add an
inset of them. Legends sit below the axes.

Across runs (`write_comparison_figures`), the same kinds with `compare_` prefixed to the file names:
every variant's curves coloured by one factor (e.g. the controller) and dashed by another (e.g.
g_init), with markers that differ, so coincident curves (the Table 1 cases) stay visible. A figure
that leaves curves out (the gain of the baseline controllers) leaves their legend entries out too.
Every file is written to a temporary name and renamed when complete.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from runner.figures import NAMES, labels, summary
from runner.figures.fitting import legend_below
from runner.figures.marks import Window, add_inset, disturbance_windows, draw_windows, zoom_end
from runner.figures.review import write_review_figures
from runner.figures.style import FILLS, LEGEND_LIMIT, LINESTYLES, MARKERS, palette, save
from runner.results import ended_early
from runner.trace.derived import has_estimator, robot_colors, robot_specs, tracking_errors
from runner.trace.record import RobotTrace, Trace

#: The figures, in file order: kind -> (quantity named in titles, y label; the trajectory is x against y).
KINDS = dict(
    zip(
        NAMES,
        (
            ("x error", "x error (m)"),
            ("y error", "y error (m)"),
            ("heading error", "heading error (rad)"),
            ("trajectory", "y (m)"),
            ("gain", "g (1/m²)"),
        ),
        strict=True,
    )
)
MARKS_PER_CURVE = 6  # markers along each curve


@dataclass(frozen=True)
class Curve:
    """One robot's record as drawn: colour, dash pattern, marker shape and fill, and its stagger slot."""

    robot: RobotTrace
    spec: dict
    color: str | tuple
    linestyle: str
    marker: str
    fill: str
    slot: float  # 0..1: where along the curve its markers start, so coincident curves' markers interleave

    def handle(self) -> dict:
        """A legend handle's style: this curve's."""
        return dict(color=self.color, linestyle=self.linestyle, marker=self.marker, fillstyle=self.fill)


@dataclass(frozen=True)
class Plan:
    """What every figure of one set shares: curves, legend entries, title text and disturbances."""

    curves: list[Curve]
    legend: list[tuple[dict, str, frozenset[int]]]  # (Line2D style, text, the curves it names) per entry
    title: str  # "{quantity}" is replaced by each figure's quantity
    windows: list[Window]
    ended: tuple[float, str] | None = None  # (time s, "diverged") of a run that ended early

    def keeping(self, kept: list[int]) -> Plan:
        """This plan with only the curves at indices `kept`, and the legend entries that name one."""
        index = {old: new for new, old in enumerate(kept)}
        legend = [(style, text, frozenset(index[i] for i in named if i in index))
                  for style, text, named in self.legend if any(i in index for i in named)]  # fmt: skip
        return Plan([self.curves[i] for i in kept], legend, self.title, self.windows)

    def entries(self) -> list[tuple[dict, str]]:
        """The legend's (style, text) pairs."""
        return [(style, text) for style, text, _ in self.legend]


def write_figures(trace: Trace, out_dir: str | Path) -> list[Path]:
    """Write this run's figures (PDF and PNG) into `out_dir`; returns their paths in a fixed order."""
    n = len(trace.robots)
    looks = zip(trace.robots, robot_specs(trace), robot_colors(trace), strict=True)
    curves = [
        Curve(robot, spec, color, LINESTYLES[i % len(LINESTYLES)], MARKERS[i % len(MARKERS)], FILLS[0], i / n)
        for i, (robot, spec, color) in enumerate(looks)
    ]
    shown = 1 < n <= LEGEND_LIMIT
    legend = [(c.handle(), c.robot.name, frozenset({i})) for i, c in enumerate(curves)] if shown else []
    if n > LEGEND_LIMIT:  # a legend of every robot would outgrow the figure: say what the lines are
        legend = [({"color": "0.4"}, f"{n} robots, a line each", frozenset(range(n)))]
    title = f"{{quantity}}: {labels.base_name(trace.scenario)}"
    if trace.scenario.get("variant"):
        title += f"\n{labels.variant_label(trace.scenario)}"
    plan = Plan(curves, legend, title, _windows([trace], curves), ended_early(trace))
    return _write_all(plan, Path(out_dir), prefix="") + write_review_figures(trace, Path(out_dir))


def write_comparison_figures(labelled_traces: list[tuple[str, Trace]], out_dir: str | Path) -> list[Path]:
    """Write one figure per kind (PDF and PNG) with every trace's robots overlaid; returns the paths.

    Curves are named by their variants' factors (controller mode, matrix values, robot when a trace
    has several); where those do not tell the traces apart, by the labels given.
    """
    entries = [
        (label, trace, robot, spec)
        for label, trace in labelled_traces
        for robot, spec in zip(trace.robots, robot_specs(trace), strict=True)
    ]
    named = _varying(_names(entries))
    curves, legend, compared = _styled(entries, named)
    held = held_text([trace for _, trace in labelled_traces])
    title = (
        "{quantity} by " + " and ".join(filter(None, (", ".join(compared[:-1]), compared[-1]))) + f"\n{held}"
    )
    plan = Plan(curves, legend, title, _windows([trace for _, trace, _, _ in entries], curves))
    table = summary.rows(
        [(trace, robot, labels.join(f)) for (_, trace, robot, _), f in zip(entries, named, strict=True)]
    )
    return _write_all(plan, Path(out_dir), prefix="compare_") + summary.write_summaries(
        table, held, Path(out_dir)
    )


def held_text(traces: list[Trace]) -> str:
    """What every compared run shares, e.g. "same: circle R = 1 m, no link fault, seed 1"; the
    factors among path, link and seed that differ are named as differing ("paths differ")."""
    aspects = (("path", _path_text), ("link", _link_text), ("seed", lambda s: f"seed {s.get('seed')}"))
    same: list[str] = []
    differ: list[str] = []
    for name, describe in aspects:
        values = list(dict.fromkeys(describe(trace.scenario) for trace in traces))
        (same if len(values) == 1 else differ).append(values[0] if len(values) == 1 else f"{name}s differ")
    return ", ".join(filter(None, ("same: " + ", ".join(same) if same else "", ", ".join(differ))))


def _path_text(scenario: dict) -> str:
    paths = list(dict.fromkeys(_one_path(r.get("path") or {}) for r in scenario.get("robots", [])))
    return " / ".join(paths) or "no path"


def _one_path(path: dict) -> str:
    size = next(((k, path[k]) for k in ("radius", "amplitude", "size") if path.get(k) is not None), None)
    symbol = {"radius": "R", "amplitude": "A", "size": "size"}
    return str(path.get("type", "path")) + (f" {symbol[size[0]]} = {size[1]:g} m" if size else "")


def _link_text(scenario: dict) -> str:
    links = [d for d in scenario.get("disturbances") or [] if d.get("type") == "link"]
    if not links:
        return "no link fault"
    return "; ".join(
        f"link {1e3 * d.get('latency', 0.0):g} ms"
        + (f", {d['drop_prob']:.0%} drops" if d.get("drop_prob") else "")
        for d in links
    )


def _names(entries) -> list[dict[str, str]]:
    """Each curve's factors; the labels given (and robot names) where factors do not tell curves apart."""
    found = [labels.factors(t.scenario, r.name if len(t.robots) > 1 else None) for _, t, r, _ in entries]
    if len({tuple(f.items()) for f in found}) == len(found):
        return found
    robots = [{"robot": r.name} if len(t.robots) > 1 else {} for _, t, r, _ in entries]
    return [{"variant": e[0]} | robot for e, robot in zip(entries, robots, strict=True)]


def _varying(all_factors: list[dict[str, str]]) -> list[dict[str, str]]:
    """Each curve's factors without those that have one value across all curves (at least one kept)."""
    keys = list(dict.fromkeys(k for f in all_factors for k in f))
    varying = [k for k in keys if len({f.get(k) for f in all_factors}) > 1] or keys[:1]
    return [{k: f[k] for k in varying if k in f} for f in all_factors]


def _styled(entries, named: list[dict[str, str]]) -> tuple[list[Curve], list, list[str]]:
    """Curves coloured by the leading factors and dashed by the last factor all curves share (2-4
    values); with a single factor, every curve its own colour, dash and marker."""
    keys = list(dict.fromkeys(k for f in named for k in f))
    levels = {k: {f.get(k) for f in named} for k in keys}
    shared = [k for k in keys if None not in levels[k] and 2 <= len(levels[k]) <= len(LINESTYLES)]
    dash_key = shared[-1] if len(keys) > 1 and shared else None
    colour_names = [labels.join({k: v for k, v in f.items() if k != dash_key}) for f in named]
    colour_levels = list(dict.fromkeys(colour_names))
    dash_levels = list(dict.fromkeys(f[dash_key] for f in named)) if dash_key else []
    colours = palette(len(colour_levels))
    curves = []
    for i, ((_, _, robot, spec), f, colour) in enumerate(zip(entries, named, colour_names, strict=True)):
        ci = colour_levels.index(colour)
        di = dash_levels.index(f[dash_key]) if dash_key else i
        curves.append(Curve(robot, spec, colours[ci], LINESTYLES[di % len(LINESTYLES)],
                            MARKERS[ci % len(MARKERS)], FILLS[di % len(FILLS)] if dash_key else FILLS[0],
                            i / len(entries)))  # fmt: skip
    if dash_key is None:
        each = [(c.handle(), name, frozenset({i}))
                for i, (c, name) in enumerate(zip(curves, colour_names, strict=True))]  # fmt: skip
        return curves, each, keys
    legend: list[tuple[dict[str, Any], str, frozenset[int]]] = []
    for name in colour_levels:
        members = frozenset(i for i, n in enumerate(colour_names) if n == name)
        first = curves[min(members)]
        legend.append(({"color": first.color, "marker": first.marker}, name, members))
    for di, level in enumerate(dash_levels):
        style = {"color": "0.3", "linestyle": LINESTYLES[di], "marker": "o", "fillstyle": FILLS[di]}
        members = frozenset(i for i, f in enumerate(named) if f[dash_key] == level)
        legend.append((style, labels.join({dash_key: level}), members))
    return curves, legend, [k for k in keys if k != dash_key] + [dash_key]


def _windows(traces: list[Trace], curves: list[Curve]) -> list[Window]:
    times = [c.robot["t"] for c in curves if len(c.robot["t"])]
    if not times:
        return []
    t0, t_end = min(float(t[0]) for t in times), max(float(t[-1]) for t in times)
    return disturbance_windows([e for trace in traces for e in trace.events], t0, t_end)


def _write_all(plan: Plan, out_dir: Path, prefix: str) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for kind in KINDS:
        draw = _trajectory_figure if kind == "trajectory" else functools.partial(_time_figure, kind=kind)
        paths += save(out_dir / f"{prefix}{kind}", functools.partial(draw, plan=plan))
    return paths


def _series(robot: RobotTrace, kind: str) -> np.ndarray:
    """The values a time plot of `kind` shows, per tick."""
    if kind == "gain":
        return robot.get("controller.g")
    return tracking_errors(robot)[kind.removeprefix("error_")]


def _line(ax: Axes, curve: Curve, x: np.ndarray, y: np.ndarray, **style) -> None:
    if not np.any(np.isfinite(y)):
        return  # nothing to draw (a controller that records no gain g); matplotlib's markevery fails on it
    every = 1.0 / MARKS_PER_CURVE  # of the axes diagonal, along the line as drawn
    ax.plot(x, y, color=curve.color, linestyle=curve.linestyle, marker=curve.marker, fillstyle=curve.fill,
            markevery=(curve.slot * every, every), **style)  # fmt: skip


def _time_figure(figure: Figure, plan: Plan, kind: str) -> None:
    quantity, ylabel = KINDS[kind]
    ax = figure.add_subplot()
    series = [(c.robot["t"], _series(c.robot, kind)) for c in plan.curves]
    shown = plan
    if kind == "gain":  # only the robots whose controller records g
        recorded = [i for i, (_, y) in enumerate(series) if np.isfinite(y).any()]
        shown, series = plan.keeping(recorded), [series[i] for i in recorded]
        if not recorded and any(len(c.robot["t"]) for c in plan.curves):
            _note(ax, "no controller records a gain g")
    for curve, (t, y) in zip(shown.curves, series, strict=True):
        _line(ax, curve, t, y, zorder=2)
    if kind != "gain":
        ax.axhline(0.0, color="0.5", linewidth=0.6, zorder=1)
    ax.set(xlabel="time (s)", ylabel=ylabel, title=plan.title.format(quantity=quantity))
    ax.grid(True)
    ticks = [c.robot["t"] for c in plan.curves if len(c.robot["t"])]  # the curves left out's too
    if ticks and max(t[-1] for t in ticks) > min(t[0] for t in ticks):
        first, last = min(t[0] for t in ticks), max(t[-1] for t in ticks)
        if plan.ended is not None:  # the end of the run, a little inside the axes to be seen
            last = max(last, plan.ended[0] + 0.03 * (plan.ended[0] - first))
        ax.set_xlim(first, last)
    draw_windows(ax, plan.windows)
    if plan.ended is not None:
        _mark_end(ax, *plan.ended)
    t_zoom = zoom_end(series)
    inset = None if t_zoom is None else add_inset(ax, series, plan.windows)
    if inset is not None:
        for curve, (t, y) in zip(shown.curves, series, strict=True):
            early = t <= t_zoom
            _line(inset, curve, t[early], y[early])
        inset.set_xlim(min(t[0] for t in ticks), t_zoom)
        ax.indicate_inset_zoom(inset, edgecolor="0.4", alpha=0.8)
    legend_below(figure, shown.entries())
    _say_if_empty(ax, plan)


def _mark_end(ax: Axes, t: float, word: str) -> None:
    """A red vertical line at the time the run stopped, labelled with why along it (clear of the
    disturbance labels above the axes), on a light box over any curve there."""
    ax.axvline(t, color="#b22222", linewidth=1.2, zorder=5)
    box = {"boxstyle": "square,pad=0.1", "facecolor": "white", "edgecolor": "none", "alpha": 0.8}
    ax.annotate(word, (t, 0.03), xycoords=("data", "axes fraction"), xytext=(-3, 0),
                textcoords="offset points", ha="right", va="bottom", rotation=90, color="#b22222",
                zorder=6, bbox=box)  # fmt: skip


def _say_if_empty(ax: Axes, plan: Plan) -> None:
    """Write across the axes that nothing was recorded (a run that ended at t = 0)."""
    if not any(len(c.robot["t"]) for c in plan.curves):
        _note(ax, "no control tick recorded")


def _note(ax: Axes, text: str) -> None:
    """Write `text` across the middle of the axes (why they show no curve)."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center")


def _trajectory_figure(figure: Figure, plan: Plan) -> None:
    ax = figure.add_subplot()
    references: list[np.ndarray] = []
    for curve in plan.curves:
        reference = np.stack([curve.robot["x_ref"], curve.robot["y_ref"]])
        if not any(r.shape == reference.shape and np.allclose(r, reference) for r in references):
            references.append(reference)
    band = dash = None
    for reference in references:  # a light band under the paths and a fine dark dash over them
        (band,) = ax.plot(*reference, color="0.82", linewidth=3.5, solid_capstyle="round", zorder=1)
        (dash,) = ax.plot(*reference, color="0.1", linewidth=0.6, linestyle=(0, (3, 2)), zorder=4)
    believed = False
    for curve in plan.curves:
        robot = curve.robot
        _line(ax, curve, robot["x"], robot["y"], zorder=3)
        if has_estimator(curve.spec):
            believed = True
            ax.plot(robot["x_est"], robot["y_est"], color=curve.color, linestyle=":", linewidth=0.8, zorder=2)
        if len(robot["t"]):
            ax.plot(robot["x"][0], robot["y"][0], "o", color=curve.color, markersize=3, zorder=5)
    ax.set(xlabel="x (m)", ylabel="y (m)", title=plan.title.format(quantity="trajectory"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    entries: list = [((band, dash), "reference")] if band is not None else []
    entries += plan.entries() or [(c.handle(), "actual") for c in plan.curves[:1]]
    if believed:
        entries.append(({"color": "0.3", "linestyle": ":"}, "believed"))
    legend_below(figure, entries)
    _say_if_empty(ax, plan)
