"""Text on frames: FreeType (through Pillow) with the DejaVu fonts matplotlib ships.

A label is rendered once into an RGBA patch, its outline (stroke) and fill laid out by the same
FreeType call, so they cannot drift apart; patches are cached and alpha-blended into RGB frames.
"""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

import numpy as np

from runner.errors import RunnerError

RGB = tuple[int, int, int]
#: Smallest cap height (px) of any text, so it stays legible with the video shown at half size.
MIN_CAP_HEIGHT = 10


def font_path(mono: bool = False) -> Path:
    """DejaVuSans(Mono).ttf from matplotlib's data folder, found without importing matplotlib."""
    spec = importlib.util.find_spec("matplotlib")
    if spec is None or not spec.submodule_search_locations:
        raise RunnerError("video text needs matplotlib's fonts: pip install matplotlib")
    name = "DejaVuSansMono.ttf" if mono else "DejaVuSans.ttf"
    return Path(next(iter(spec.submodule_search_locations))) / "mpl-data" / "fonts" / "ttf" / name


@functools.lru_cache(maxsize=8)
def _font(size: int, mono: bool):
    from PIL import ImageFont

    return ImageFont.truetype(str(font_path(mono)), size)


def font_size_for(cap_height: float, mono: bool = False) -> int:
    """The smallest font size (px) whose capital H is at least `cap_height` px tall."""
    size = max(6, int(cap_height))
    while True:
        left, top, right, bottom = _font(size, mono).getbbox("H")
        if bottom - top >= cap_height:
            return size
        size += 1


class Text:
    """Draws text of one font size: `draw(frame, text, (x, y))` with (x, y) the top-left corner, px."""

    def __init__(self, cap_height: float, mono: bool = False):
        self.size = font_size_for(max(MIN_CAP_HEIGHT, cap_height), mono)
        self.mono = mono
        self.stroke = max(1, round(self.size / 9))
        ascent, descent = _font(self.size, mono).getmetrics()
        self.line = ascent + descent + 2 * self.stroke

    def width(self, text: str) -> int:
        return self.patch(text, (0, 0, 0), None).shape[1]

    @functools.lru_cache(maxsize=1024)  # noqa: B019 - a handful of instances live as long as a render
    def patch(self, text: str, fill: RGB, stroke: RGB | None, background: RGB | None = None) -> np.ndarray:
        """`text` as an RGBA patch (line height, width, 4), uint8, outlined in `stroke` if given; on an
        opaque `background` an RGB patch (line height, width, 3) instead."""
        from PIL import Image, ImageDraw

        font = _font(self.size, self.mono)
        width = int(np.ceil(font.getlength(text))) + 2 * self.stroke + 1
        if background is None:
            image = Image.new("RGBA", (width, self.line), (0, 0, 0, 0))
        else:
            image = Image.new("RGB", (width, self.line), background)
        ImageDraw.Draw(image).text(
            (self.stroke, self.stroke),
            text,
            font=font,
            fill=fill,
            stroke_width=self.stroke if stroke is not None else 0,
            stroke_fill=stroke,
        )
        return np.asarray(image)

    def draw(self, frame: np.ndarray, text: str, origin, fill: RGB = (20, 20, 20), stroke: RGB | None = None,
             background: RGB | None = None) -> tuple[int, int]:  # fmt: skip
        """Draw `text` with its top-left at `origin` (px), blended, or on an opaque `background` box.
        Returns the patch's (width, height), px."""
        patch = self.patch(text, fill, stroke, background)
        blend(frame, patch, int(round(origin[0])), int(round(origin[1])))
        return patch.shape[1], patch.shape[0]


def blend(frame: np.ndarray, patch: np.ndarray, x: int, y: int) -> None:
    """Put a patch (h, w, 4) RGBA, alpha-blended, or (h, w, 3) RGB, copied, into an RGB frame with its
    top-left at column x, row y."""
    h, w = patch.shape[:2]
    x0, y0, x1, y1 = max(0, x), max(0, y), min(frame.shape[1], x + w), min(frame.shape[0], y + h)
    if x0 >= x1 or y0 >= y1:
        return
    part = patch[y0 - y : y1 - y, x0 - x : x1 - x]
    region = frame[y0:y1, x0:x1]
    if part.shape[2] == 3:
        region[:] = part
        return
    alpha = part[:, :, 3:4].astype(np.float32) / 255.0
    region[:] = (region * (1.0 - alpha) + part[:, :, :3] * alpha + 0.5).astype(np.uint8)
