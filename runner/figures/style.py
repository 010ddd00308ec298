"""How a figure looks and is written: one-column size, fonts of at least 8 pt, PDF beside a 300-dpi PNG.

matplotlib's Agg canvas and a local rc context: headless, no pyplot state, nothing global changed.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib
import matplotlib.colors
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from runner.figures.fitting import fit_texts
from runner.results import write_atomically
from runner.scenario.palette import distinct_colors

FIGURE_SIZE = (3.4, 2.4)  # inches: one column of a two-column paper
DPI = 300  # of the PNG; the PDF is vector
MIN_FONT_PT = 8.0
FORMATS = ("pdf", "png")

RC = {
    "font.size": MIN_FONT_PT,
    "axes.titlesize": 9.0,
    "axes.labelsize": MIN_FONT_PT,
    "xtick.labelsize": MIN_FONT_PT,
    "ytick.labelsize": MIN_FONT_PT,
    "legend.fontsize": MIN_FONT_PT,
    "legend.handlelength": 2.0,
    "legend.labelspacing": 0.3,
    "legend.handletextpad": 0.5,
    "legend.columnspacing": 1.0,
    "legend.borderaxespad": 0.2,
    "legend.frameon": False,
    "lines.linewidth": 1.0,
    "lines.markersize": 3.0,
    "axes.linewidth": 0.6,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "pdf.fonttype": 42,  # TrueType in the PDF: text stays text in an editor
}

#: The most robots a figure's legend names one by one; beyond, one entry summarises them.
LEGEND_LIMIT = 12
#: Dash patterns, marker shapes and marker fills, cycled so that coincident curves stay distinguishable.
LINESTYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
FILLS = ("full", "none", "left", "top")
#: The first colours by index where the scenario gives none: matplotlib's default cycle, Tableau 10.
TABLEAU = tuple(matplotlib.colors.to_rgb(c) for c in matplotlib.colors.TABLEAU_COLORS.values())


def palette(count: int) -> list[tuple[float, float, float]]:
    """`count` colours told apart by index: Tableau 10, then the perceptual palette's next ones (the
    rule the video's robot colours follow, `runner.scenario.palette`)."""
    return distinct_colors(TABLEAU, count)


def save(stem: Path, draw: Callable[[Figure], None], size: tuple[float, float] = FIGURE_SIZE) -> list[Path]:
    """Draw one figure of `size` (in; one column by default) with `draw(figure)` and write `stem`.pdf
    and `stem`.png, each atomically. A title or legend entry that would pass the figure's edge is
    wrapped to fit, and the figure made as much taller as the wrapping added."""
    with matplotlib.rc_context(RC):  # type: ignore[arg-type]  # the stub wants its Literal key names
        figure = Figure(figsize=size, dpi=DPI, layout="constrained")
        FigureCanvasAgg(figure)
        draw(figure)
        fit_texts(figure)
        paths = []
        for fmt in FORMATS:
            path = stem.with_name(f"{stem.name}.{fmt}")
            metadata = {"Software": None} if fmt == "png" else {"CreationDate": None}
            write_atomically(path, lambda tmp, f=fmt, m=metadata: figure.savefig(tmp, format=f, metadata=m))  # type: ignore[misc]  # a lambda's defaults
            paths.append(path)
    return paths
