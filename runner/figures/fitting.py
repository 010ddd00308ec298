"""Text that fits its figure, by measured width: legends below the axes in as many columns as fit,
then any title or legend entry that would still pass the figure's edge wrapped.

Long names (scenarios, robots, variants) have no spaces to break at, so a line also breaks after
the separators names use (`_`, `=`, `,`, `/`, `-`) and, within a run of letters too wide on its own,
anywhere.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.text import Text

#: Room kept free at the figure's edges, in (2 px at 300 dpi).
EDGE = 0.01
#: Where a line may break: after white space or a separator of names.
BREAK = re.compile(r"(?<=[\s_=,/-])")


def legend_below(figure: Figure, entries: Sequence[tuple[Any, str]]) -> Legend | None:
    """The legend of `entries` (a handle artist, or the style of a Line2D, and its text) below the axes,
    in the most columns whose width fits the figure (one, else: `fit_texts` wraps its texts)."""
    if not entries:
        return None
    handles = [Line2D([], [], **h) if isinstance(h, dict) else h for h, _ in entries]
    texts = [text for _, text in entries]
    renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]  # an Agg canvas has one
    room = figure.bbox.width - 2 * EDGE * figure.dpi
    for columns in range(len(entries), 0, -1):
        legend = figure.legend(handles, texts, loc="outside lower center", ncols=columns)
        if columns == 1 or legend.get_window_extent(renderer).width <= room:
            break
        legend.remove()
    return legend


def fit_texts(figure: Figure, rounds: int = 4) -> None:
    """Wrap every horizontal text of `figure` (titles, legend entries, notes; not tick labels) that
    reaches past its left or right edge, from its own text each time, and make the figure as much
    taller as the wrapping added (texts side by side counted once), laying it out again after each
    round (a wrapped title moves the axes, a narrower legend is centred again)."""
    margin = EDGE * figure.dpi
    width, height = figure.get_size_inches()
    first: dict[Text, tuple[str, float, float]] = {}  # a wrapped text's own text, bottom and height, px
    for _ in range(rounds):
        figure.draw_without_rendering()
        renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]  # an Agg canvas has one
        left, right = figure.bbox.x0 + margin, figure.bbox.x1 - margin
        wrapped = False
        for text, room in _overflowing(figure, renderer, left, right):
            box = text.get_window_extent(renderer)
            own = first.setdefault(text, (text.get_text(), box.y0, box.height))[0]
            wrapped |= _wrap(text, own, room, renderer)
        if not wrapped:
            return
        added: dict[int, float] = {}  # px, by the bottom of each row of texts before any wrapping
        for text, (_, bottom, before) in first.items():
            grown = text.get_window_extent(renderer).height - before
            added[round(bottom)] = max(added.get(round(bottom), 0.0), grown)
        figure.set_size_inches(width, height + sum(added.values()) / figure.dpi)


def _overflowing(figure: Figure, renderer, left: float, right: float) -> list[tuple[Text, float]]:
    """Each text that reaches past `left` or `right` (px) and the width it may take: a legend's
    texts what its handles leave of the figure's width, another text what its alignment leaves."""
    axes = figure.findobj(Axes)  # insets too
    placed = {t for ax in axes for axis in (ax.xaxis, ax.yaxis) for t in axis.findobj(Text)}  # ticks
    placed |= {t for ax in axes for t in ax.texts}  # at data points: their drawer places them
    placed |= {c.get_text() for ax in axes for table in ax.tables for c in table.get_celld().values()}
    placed |= {t for legend in figure.legends for t in legend.get_texts()}
    out = []
    for legend in figure.legends:
        box = legend.get_window_extent(renderer)
        if box.x0 < left - 0.5 or box.x1 > right + 0.5:
            widest = max(t.get_window_extent(renderer).width for t in legend.get_texts())
            out += [(text, right - left - (box.width - widest)) for text in legend.get_texts()]
    for text in figure.findobj(_horizontal_text):
        if not isinstance(text, Text) or text in placed:  # the match is of Texts: for the checker
            continue
        box = text.get_window_extent(renderer)
        if box.x0 >= left - 0.5 and box.x1 <= right + 0.5:
            continue
        centre = (box.x0 + box.x1) / 2
        anchor = text.get_horizontalalignment()
        out.append((text, {"left": right - box.x0, "right": box.x1 - left}.get(
            anchor, 2 * min(centre - left, right - centre))))  # fmt: skip
    return out


def shortened(figure: Figure, text: str, room: float, font: FontProperties) -> str:
    """`text` as it is if it is at most `room` px wide in `font`, else with its middle replaced by "…"
    so that it is (both ends kept: names differ at either)."""
    renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]  # an Agg canvas has one

    def width(line: str) -> float:
        return renderer.get_text_width_height_descent(line, font, ismath=False)[0]

    keep = len(text)
    while keep > 1 and width(text if keep == len(text) else _ellipsis(text, keep)) > room:
        keep -= 1
    return text if keep == len(text) else _ellipsis(text, keep)


def _ellipsis(text: str, keep: int) -> str:
    head = (keep + 1) // 2
    return text[:head] + "…" + text[len(text) - (keep - head) :]


def _horizontal_text(artist: Artist) -> bool:
    return (
        isinstance(artist, Text)
        and artist.get_visible()
        and bool(artist.get_text().strip())
        and artist.get_rotation() % 180 == 0
    )


def _wrap(text: Text, own: str, room: float, renderer) -> bool:
    """Set `text` to `own` with its lines broken so that each is at most `room` px wide; whether that
    changed what it showed."""

    def width(line: str) -> float:
        text.set_text(line)
        return text.get_window_extent(renderer).width

    before = text.get_text()
    lines = []
    for line in own.split("\n"):
        current = ""
        for piece in _pieces(line, room, width):
            if current and width(current + piece) > room:
                lines.append(current.rstrip())
                current = piece.lstrip()
            else:
                current += piece
        lines.append(current.rstrip())
    text.set_text("\n".join(lines))
    return text.get_text() != before


def _pieces(line: str, room: float, width) -> list[str]:
    """`line` cut after each separator, and a piece wider than `room` on its own cut into characters."""
    out = []
    for piece in BREAK.split(line):
        if width(piece) <= room:
            out.append(piece)
            continue
        current = ""
        for char in piece:
            if current and width(current + char) > room:
                out.append(current)
                current = ""
            current += char
        out.append(current)
    return [piece for piece in out if piece]
