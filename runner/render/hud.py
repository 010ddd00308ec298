"""Screen-space panels: the HUD (top left), the legend (top right) and the strip chart (bottom right).

The HUD is monospaced, translucent and its size fixed for the whole video: a header with the time
and its columns, then per robot a swatch of its colour, its position error e and gain g (1/m^2) (a
summary beyond LIST_LIMIT robots, or one line when space is short), then one line per robot-level
disturbance acting (link faults with the commands dropped so far, motor faults, payloads, lag,
friction).

e is printed in a fixed-width field with its unit: in cm to 1 mm from 1 cm up, in mm to 0.1 mm
below, so a converged robot shows "4.2 mm", not "0.0 cm", and a large error no false precision.
"""

from __future__ import annotations

import cv2
import numpy as np

from runner.render.disturb import ARROWS, Action
from runner.render.draw import RGB, SHIFT, fixed
from runner.render.overlay import REFERENCE_DARK, REFERENCE_LIGHT, Painted
from runner.render.text import Text
from runner.render.timeline import Timeline, stack

PANEL = (255, 255, 255)
BORDER = (170, 170, 170)
INK = (25, 25, 25)
#: How much the panels hide of what is behind them (1: opaque).
OPACITY = 0.82
#: The most robots the HUD lists one by one; beyond, it summarises them (worst, median, count).
LIST_LIMIT = 12
#: HUD layouts, from the fullest: a row per robot (or a summary beyond LIST_LIMIT), or one line.
MODES = ("list", "line")


def _panel(frame: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> None:
    """A light translucent box with a thin grey border."""
    x1, y1 = min(x1, frame.shape[1]), min(y1, frame.shape[0])
    region = frame[y0:y1, x0:x1]
    region[:] = (region * (1.0 - OPACITY) + np.asarray(PANEL) * OPACITY + 0.5).astype(np.uint8)
    cv2.rectangle(frame, (x0, y0), (x1 - 1, y1 - 1), BORDER, 1)


class Hud:
    """The fixed-size HUD of one video, top left, in one of MODES.

    "list": a header with the time and the columns (e = position error, g = gain in 1/m²), then a row
    per robot with a swatch of its colour, or for more than LIST_LIMIT robots the worst one and the
    median with the count; "line": all of that in one line (the worst robot and the median). Both
    end with a line per robot-level disturbance while it acts.
    """

    def __init__(self, robots: list[Painted], actions: list[Action], mono: Text, mode: str = "list"):
        self.robots, self.mono, self.mode = robots, mono, mode
        self._timeline = Timeline([robot.record for robot in robots])
        self._errors = stack([robot.position_error for robot in robots])
        self.actions = [a for a in actions if a.kind not in ARROWS]
        self.summary = len(robots) > LIST_LIMIT
        names = [r.record.name for r in robots]
        self.name_width = max([len(n) for n in names] + ([len("worst ") + 8] if self.summary else []))
        self.first = max(2 + self.name_width, len(_clock(999.99)))
        self.header = f"{_clock(0.0):<{self.first}}  {'e':>9}  g (1/m²)"
        self.pad = mono.line // 4
        if mode == "line":
            widest = [self._line(999.99, 99.9999, 0.001, 999.9)]
        else:
            widest = [self.header, self._row(0, 99.9999, 999.9)]
        widest += [self._status(a, 9999, 9999) for a in self.actions]
        self.width = max(mono.width(s) for s in widest) + 2 * self.pad
        rows = 1 if mode == "line" else 1 + (2 if self.summary else len(robots))
        self.height = mono.line * (rows + _most_at_once(self.actions)) + 2 * self.pad

    def _row(self, i: int, error_m: float, g: float, name: str | None = None) -> str:
        name = self.robots[i].record.name if name is None else name
        return f"  {name[: self.first - 2]:<{self.first - 2}}  {_length(error_m)}  {g:8.1f}"

    def _line(self, t: float, worst: float, median: float, g: float) -> str:
        """The one-line HUD: one robot's e and g, or the worst and median e of several."""
        if len(self.robots) == 1:
            return f"{_clock(t)}  e {_length(worst)}  g {g:6.1f} 1/m²"
        return f"{_clock(t)}  e max {_length(worst)}, median {_length(median)}"

    def _status(self, action: Action, dropped: int, commands: int) -> str:
        line = f"{self.robots[action.robot].record.name}: {action.label}"
        return f"{line}, {dropped}/{commands} dropped" if action.kind == "link" else line

    def draw(self, frame: np.ndarray, t: float) -> None:
        now = (np.arange(len(self.robots)), self._timeline.last_ticks(t))
        errors, gains = self._errors[now], self._timeline.stacked("controller.g")[now]  # NaN without a gain g
        worst = int(np.nanargmax(errors)) if np.isfinite(errors).any() else 0
        lines: list[tuple[str, RGB | None]]
        if self.mode == "line":
            lines = [(self._line(t, errors[worst], float(np.nanmedian(errors)), gains[worst]), None)]
        elif self.summary:
            lines = [
                (self.header.replace(_clock(0.0), _clock(t), 1), None),
                (self._row(worst, errors[worst], gains[worst], f"worst {self.robots[worst].record.name}"),
                 self.robots[worst].color),
                (self._row(0, float(np.nanmedian(errors)), float(np.nanmedian(gains)),
                           f"median of {len(self.robots)}"), None),
            ]  # fmt: skip
        else:
            lines = [(self.header.replace(_clock(0.0), _clock(t), 1), None)]
            lines += [(self._row(i, errors[i], gains[i]), r.color) for i, r in enumerate(self.robots)]
        for action in self.actions:
            if action.acts(t):
                lines.append((self._status(action, *_dropped(self.robots[action.robot], action, t)), None))
        line, pad = self.mono.line, self.pad
        _panel(frame, 0, 0, self.width, pad * 2 + line * len(lines))
        for row, (text, swatch) in enumerate(lines):
            y = pad + row * line
            self.mono.draw(frame, text, (pad, y), INK)
            if swatch is not None:
                s = line * 0.55
                x0, y0 = pad + 2, y + (line - s) / 2
                cv2.rectangle(frame, (int(x0), int(y0)), (int(x0 + s), int(y0 + s)), swatch, cv2.FILLED)


def _clock(t: float) -> str:
    """The simulated time, as the HUD's first column shows it."""
    return f"{t:6.2f} s"


def _most_at_once(actions: list[Action]) -> int:
    """The most of `actions` acting at one instant."""
    return max([sum(a.acts(b.t0) for a in actions) for b in actions] + [0])


def _length(metres: float) -> str:
    """A distance (m) as 9 characters: "  12.3 cm" from 1 cm up (to 9999.9 cm), "   4.2 mm" below."""
    if not np.isfinite(metres):
        return f"{'-':>9}"
    if abs(metres) >= 0.00995:  # what would round to "10.0 mm" is shown as "1.0 cm"
        return f"{100.0 * metres:6.1f} cm"
    return f"{1000.0 * metres:6.1f} mm"


def _dropped(robot: Painted, action: Action, t: float) -> tuple[int, int]:
    """Commands the link dropped, and commands sent, from the action's start to time t."""
    times = robot.record["t"]
    window = (times >= action.t0) & (times <= t)
    return int(np.nansum(robot.record["cmd_dropped"][window])), int(window.sum())


class Legend:
    """A key to the line styles in `rows` rows, drawn once and blended in top right (or bottom right)."""

    def __init__(self, robots: list[Painted], text: Text, thickness: int, rows: int = 2):
        samples = [("reference (now)", ("reference", "point")), ("true trail", ("truth",))]
        if any(r.believed is not None for r in robots):
            samples.append(("believed (now)", ("believed", "chevron")))
        if any(r.covariance is not None for r in robots):
            samples.append(("95 % ellipse", ("ellipse",)))
        self.text, self.thickness = text, thickness
        pad, line = text.line // 4, text.line
        swatch = round(1.5 * line)
        columns = [samples[k : k + rows] for k in range(0, len(samples), rows)]
        widths = [swatch + 3 * pad + max(text.width(label) for label, _ in column) for column in columns]
        width = pad + sum(widths)
        self.image = np.full((pad * 2 + line * min(rows, len(samples)), width, 3), PANEL, np.uint8)
        cv2.rectangle(self.image, (0, 0), (width - 1, self.image.shape[0] - 1), BORDER, 1)
        x = pad
        for column, column_width in zip(columns, widths, strict=True):
            for row, (label, styles) in enumerate(column):
                y = pad + row * line
                line_style, *marker = styles  # a line, then the marker of "now" at its end
                self._sample(line_style, x + pad, y + line / 2, swatch * (0.75 if marker else 1.0))
                for style in marker:
                    self._sample(style, x + pad + swatch * 0.5, y + line / 2, swatch * 0.5)
                text.draw(self.image, label, (x + 2 * pad + swatch, y), INK)
            x += column_width

    def _sample(self, style: str, x: float, y: float, length: float) -> None:
        image, thick = self.image, self.thickness
        grey, dark = (110, 110, 110), (60, 60, 60)

        def line(colour, width, a=x, b=x + length):
            cv2.line(image, _pt(a, y), _pt(b, y), colour, width, cv2.LINE_AA, SHIFT)

        if style == "reference":
            line(REFERENCE_LIGHT, max(1, thick // 2) + 2)
            step = length / 4
            for k in range(0, 4, 2):
                line(REFERENCE_DARK, max(1, thick // 2), x + k * step, x + (k + 1.2) * step)
        elif style == "truth":
            line(grey, thick)
        elif style == "believed":
            step = length / 5
            for k in range(0, 5, 2):
                line(dark, thick, x + k * step, x + (k + 1) * step)
        elif style == "point":
            centre, r = _pt(x + length / 2, y), thick + 0.5
            for colour, radius in ((REFERENCE_DARK, r + 2.5), (REFERENCE_LIGHT, r + 1.5), (grey, r)):
                cv2.circle(image, centre, int(radius * (1 << SHIFT)), colour, cv2.FILLED, cv2.LINE_AA, SHIFT)
        elif style == "chevron":
            s = self.text.line * 0.35
            c = x + length / 2
            points = np.array([[c - s, y - s], [c + s * 0.6, y], [c - s, y + s]])
            cv2.polylines(image, [fixed(points)], False, dark, thick, cv2.LINE_AA, SHIFT)
        else:  # ellipse
            centre, axes = (
                _pt(x + length / 2, y),
                (int(length * 0.4) << SHIFT, int(self.text.line * 0.3) << SHIFT),
            )
            cv2.ellipse(image, centre, axes, 0, 0, 360, dark, 1, cv2.LINE_AA, SHIFT)

    def draw(self, frame: np.ndarray, top: bool) -> None:
        h, w = self.image.shape[:2]
        x0, y0 = frame.shape[1] - w, 0 if top else frame.shape[0] - h
        if x0 < 0 or h > frame.shape[0]:
            return
        region = frame[y0 : y0 + h, x0:]
        region[:] = (region * (1.0 - OPACITY) + self.image * OPACITY + 0.5).astype(np.uint8)


def _pt(x: float, y: float) -> tuple[int, int]:
    return int(round(x * (1 << SHIFT))), int(round(y * (1 << SHIFT)))


class StripChart:
    """Position error (cm, top) and g (1/m^2, bottom) of every robot against time, bottom right.

    Both panels are drawn once for the whole run; each frame shows them up to the current time.
    """

    def __init__(self, robots: list[Painted], duration: float, width: int, height: int, text: Text):
        self.width, self.height, self.duration = width, height, duration
        self._empty = np.full((height, width, 3), 250, np.uint8)
        cv2.rectangle(self._empty, (0, 0), (width - 1, height - 1), (170, 170, 170), 1)
        panel = height // 2
        series = [
            ("e (cm)", [100.0 * robot.position_error for robot in robots]),
            ("g (1/m²)", [robot.record.get("controller.g") for robot in robots]),
        ]
        curves = []
        for row, (name, values) in enumerate(series):
            top = row * panel
            peak = max([float(np.nanmax(v)) for v in values if np.isfinite(v).any()] + [1e-9])
            cv2.line(self._empty, (0, top + panel - 1), (width - 1, top + panel - 1), (190, 190, 190), 1)
            for robot, v in zip(robots, values, strict=True):
                x = robot.record["t"] / duration * (width - 1)
                y = top + (panel - 2) - np.clip(v / peak, 0.0, 1.0) * (panel - 4)
                ok = np.isfinite(y)
                curves.append((np.stack([x[ok], y[ok]], axis=1), robot.color))
            text.draw(self._empty, f"{name}, 0..{peak:.3g}", (3, top + 1), INK)
        self._full = self._empty.copy()
        for points, color in curves:
            cv2.polylines(self._full, [fixed(points)], False, color, 1, cv2.LINE_AA, SHIFT)

    def draw(self, frame: np.ndarray, t: float) -> None:
        """Paste the chart, revealed up to time t (s), into the bottom-right corner of `frame`."""
        h, w = frame.shape[:2]
        margin = max(2, h // 60)
        y0, x0 = h - self.height - margin, w - self.width - margin
        region = frame[y0 : y0 + self.height, x0 : x0 + self.width]
        cursor = int(round(min(max(t / self.duration, 0.0), 1.0) * (self.width - 1)))
        region[:] = self._empty
        region[:, : cursor + 1] = self._full[:, : cursor + 1]
        region[:, cursor] = (90, 90, 90)
