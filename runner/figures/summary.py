"""What a comparison of variants shows besides the overlaid curves, which lie within a line's width of
each other in the Table 1 cases: differences against a reference variant, and the numbers.

- `compare_difference`: each variant's position error |e|(t) minus its reference variant's (m);
- `compare_iae_rms`: IAE and RMS of the position error per variant, as bars labelled with the
  percentage against the reference variant;
- `compare_table1` (.pdf, .png, .csv, .md): README's Table 1 columns per variant (rms error, IAE,
  settling time, g final, g settling time), from the metrics metrics.json holds (`compute_metrics`).

A variant's reference is the constant-gain variant whose factors it shares (constant g_init = 30 for
adaptive μ = 0.1, g_init = 30), else the first constant-gain variant, else the first variant.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.transforms import Bbox

from runner.analysis.metrics import compute_metrics
from runner.figures import labels
from runner.figures.fitting import legend_below, shortened
from runner.figures.style import FIGURE_SIZE, palette, save
from runner.results import write_atomically
from runner.trace.record import RobotTrace, Trace

#: The most of the figure's width the bar chart's names may take.
NAME_SHARE = 0.35
#: The height of a row of text (in): of a one-column legend, of a table.
LEGEND_ROW, TABLE_ROW = 0.16, 0.19
#: Table 1's columns: (heading, metric in metrics.json, scale to the printed unit, digits).
TABLE1 = (
    ("rms error (cm)", "rms_position_error", 100.0, 2),
    ("IAE (m s)", "iae_position_error", 1.0, 3),
    ("settling (s)", "settling_time", 1.0, 1),
    ("g final", "g_final", 1.0, 2),
    ("g settles (s)", "g_settling_time", 1.0, 1),
)


@dataclass(frozen=True)
class Row:
    """One variant's robot as compared: its name, factors, record and metrics.json entry."""

    name: str
    factors: dict[str, str]
    robot: RobotTrace
    metrics: dict


def rows(entries: list[tuple[Trace, RobotTrace, str]]) -> list[Row]:
    """A row per (trace, robot, name as the comparison's legend names it)."""
    metrics = {id(trace): compute_metrics(trace)["robots"] for trace, _, _ in entries}
    out = []
    for trace, robot, name in entries:
        factors = labels.factors(trace.scenario, robot.name if len(trace.robots) > 1 else None)
        out.append(Row(name, factors, robot, metrics[id(trace)][robot.name]))
    return out


def references(table: list[Row]) -> list[int]:
    """The index of each row's reference row (see the module docstring)."""
    constant = [i for i, row in enumerate(table) if row.factors.get("controller") == "constant"]

    def reference(row: Row) -> int:
        shared = [i for i in constant if _shares(row.factors, table[i].factors)]
        return (shared or constant or [0])[0]

    return [reference(row) for row in table]


def _shares(factors: dict, other: dict) -> bool:
    return all(factors.get(k) == v for k, v in other.items() if k != "controller")


def reference_text(table: list[Row], refs: list[int]) -> str:
    """How a title names the reference: the one row's name, or the rule when rows have different ones."""
    if len(set(refs)) == 1:
        return table[refs[0]].name
    return "constant g, same g_init" if "g_init" in table[0].factors else "each one's constant-g run"


def write_summaries(table: list[Row], held: str, out_dir: Path) -> list[Path]:
    """Write the difference and bar figures and Table 1 (figure, CSV, Markdown) of `table`; `held`
    names what all variants share (a title's second line). Returns the files written."""
    refs = references(table)
    paths = []
    if any(len(row.robot["t"]) for row in table):
        size = (FIGURE_SIZE[0], FIGURE_SIZE[1] + LEGEND_ROW * max(0, len(table) - 3))
        paths += save(out_dir / "compare_difference", lambda f: _difference(f, table, refs, held), size=size)
        paths += save(out_dir / "compare_iae_rms", lambda f: _bars(f, table, refs, held))
    size = (FIGURE_SIZE[0], 0.45 + TABLE_ROW * (len(table) + 2))
    paths += save(out_dir / "compare_table1", lambda f: _table_figure(f, table, held), size=size)
    for suffix, text in (("csv", table_csv(table)), ("md", table_markdown(table))):
        path = out_dir / f"compare_table1.{suffix}"
        write_atomically(path, lambda tmp, t=text: tmp.write_text(t, encoding="utf-8"))  # type: ignore[misc]  # a lambda's default
        paths.append(path)
    return paths


def position_error(robot: RobotTrace) -> np.ndarray:
    return np.hypot(robot["x_ref"] - robot["x"], robot["y_ref"] - robot["y"])


def _difference(figure: Figure, table: list[Row], refs: list[int], held: str) -> None:
    ax = figure.add_subplot()
    ax.axhline(0.0, color="0.5", linewidth=0.6, zorder=1)
    colours = palette(len(table))
    for i, (row, ref) in enumerate(zip(table, refs, strict=True)):
        if i == ref:
            continue
        t, other = row.robot["t"], table[ref].robot
        n = min(len(t), len(other["t"]))  # the same control ticks, up to the shorter run's end
        ax.plot(t[:n], 100.0 * (position_error(row.robot)[:n] - position_error(other)[:n]),
                color=colours[i], label=row.name)  # fmt: skip
    ax.set(xlabel="time (s)", ylabel="Δ|e| (cm)")
    ax.set_title(f"|e| against {reference_text(table, refs)}\n{held}", fontsize=8)
    ax.grid(True)
    if ax.get_lines()[1:]:
        legend_below(figure, list(zip(*ax.get_legend_handles_labels(), strict=True)))


def percent(value: float | None, reference: float | None) -> float | None:
    """100 (value - reference) / reference, or None when either is missing or the reference is 0."""
    if value is None or reference is None or reference == 0:
        return None
    return 100.0 * (value - reference) / reference


def _bars(figure: Figure, table: list[Row], refs: list[int], held: str) -> None:
    axes = figure.subplots(1, 2, sharey=True)
    y = np.arange(len(table))[::-1]
    for ax, (metric, heading, scale) in zip(
        axes,
        (("iae_position_error", "IAE (m s)", 1.0), ("rms_position_error", "RMS (cm)", 100.0)),
        strict=True,
    ):
        values = [row.metrics[metric] for row in table]
        shown = [np.nan if v is None else v * scale for v in values]
        ax.barh(y, shown, color=palette(len(table)), height=0.7)
        ax.set_xlabel(heading)
        top = np.nanmax(shown) if np.any(np.isfinite(shown)) else 1.0
        ax.set_xlim(0.0, 1.05 * top)
        for yi, value, (i, ref) in zip(y, shown, enumerate(refs), strict=True):
            change = percent(values[i], values[ref])
            text = "ref." if i == ref else ("n/a" if change is None else f"{change:+.2f} %")
            inside = np.isfinite(value) and value > 0.6 * top  # in the bar's end, else after it
            x = value if inside else (0.0 if np.isnan(value) else value)
            ax.text(x, yi, f" {text} ", va="center", ha="right" if inside else "left", fontsize=8,
                    color="white" if inside else "black")  # fmt: skip
        ax.grid(True, axis="x")
    font = FontProperties(size=matplotlib.rcParams["ytick.labelsize"])
    room = NAME_SHARE * figure.bbox.width  # a long name shortened in its middle: Table 1 has it whole
    axes[0].set_yticks(y, [shortened(figure, row.name, room, font) for row in table])
    figure.suptitle(f"against {reference_text(table, refs)}\n{held}", fontsize=8)


def table_values(row: Row) -> list[float | None]:
    """A row's Table 1 values in the printed units (None where metrics.json has null)."""
    return [None if row.metrics[m] is None else row.metrics[m] * scale for _, m, scale, _ in TABLE1]


def _cells(row: Row) -> list[str]:
    return [row.name] + [
        "-" if v is None else f"{v:.{digits}f}"
        for v, (*_, digits) in zip(table_values(row), TABLE1, strict=True)
    ]


def table_markdown(table: list[Row]) -> str:
    """Table 1 as README prints it: one Markdown row per variant."""
    lines = ["| case | " + " | ".join(h for h, *_ in TABLE1) + " |", "|---" * (len(TABLE1) + 1) + "|"]
    lines += ["| " + " | ".join(_cells(row)) + " |" for row in table]
    return "\n".join(lines) + "\n"


def table_csv(table: list[Row]) -> str:
    """Table 1 as CSV: the case, then each metric in SI units at full precision, as metrics.json has it."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["case"] + [m for _, m, *_ in TABLE1])
    for row in table:
        writer.writerow(
            [row.name] + ["" if row.metrics[m] is None else repr(row.metrics[m]) for _, m, *_ in TABLE1]
        )
    return out.getvalue()


#: Table 1's headings in the figure: two short lines each, so that the table fits a column.
FIGURE_HEADINGS = ("case", "rms\n(cm)", "IAE\n(m s)", "settling\n(s)", "g\nfinal", "g settles\n(s)")


def _table_figure(figure: Figure, table: list[Row], held: str) -> None:
    """Table 1 as a figure: columns as wide as their text, the figure wider than a column only when
    the text needs it."""
    cells = [_cells(row) for row in table]
    renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]  # the Agg canvas has one
    font = FontProperties(size=8)

    def width(text: str) -> float:  # in
        return max(
            renderer.get_text_width_height_descent(line, font, ismath=False)[0] for line in text.split("\n")
        )

    widths = [
        max(width(text) for text in column) / figure.dpi + 0.12
        for column in zip(FIGURE_HEADINGS, *cells, strict=True)
    ]
    figure.set_figwidth(max(FIGURE_SIZE[0], sum(widths) + 0.1))
    ax = figure.add_subplot()
    ax.axis("off")
    drawn = ax.table(cellText=cells, colLabels=FIGURE_HEADINGS, colWidths=[w / sum(widths) for w in widths],
                     bbox=Bbox.from_bounds(0.0, 0.0, 1.0, 1.0), cellLoc="right", colLoc="center")  # fmt: skip
    drawn.auto_set_font_size(False)
    drawn.set_fontsize(8)
    for (r, c), cell in drawn.get_celld().items():
        cell.set_linewidth(0.4)
        cell.set_height(2.0 if r == 0 else 1.0)  # relative: the bbox scales them; headings are two lines
        if c == 0:
            cell.PAD = 0.03  # of the cell's width: the wide case column's text starts near its edge
            cell.set_text_props(ha="left")
    figure.suptitle(f"Table 1\n{held}", fontsize=8)
