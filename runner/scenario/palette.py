"""Colours that stay apart however many are needed: the given first ones, then each next one the
candidate farthest in OKLab from every colour chosen so far (greedy max-min, deterministic).

OKLab (Ottosson 2020) is a perceptual space: a Euclidean distance in it tracks how different two colours
look, which sRGB does not. The candidates are an sRGB grid kept to mid lightness, so that a colour
picked for the tenth robot onwards shows against the light floor of the video and the white of a
figure. The video (through the scenario's resolved `color`) and the figures draw from the same rule.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

#: Levels per sRGB channel of the candidate grid (16**3 = 4096 candidates).
GRID_LEVELS = 16
#: OKLab lightness the candidates are kept within: visible on white and on the light floor.
LIGHTNESS = (0.35, 0.80)

RGB = tuple[float, float, float]


def oklab(rgb) -> np.ndarray:
    """sRGB colours (N, 3) in 0..1 as OKLab (N, 3): lightness L in 0..1 and the opponent axes a, b."""
    c = np.asarray(rgb, dtype=float).reshape(-1, 3)
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    lms = linear @ np.array(
        [[0.4122214708, 0.5363325363, 0.0514459929],
         [0.2119034982, 0.6806995451, 0.1073969566],
         [0.0883024619, 0.2817188376, 0.6299787005]]
    ).T  # fmt: skip
    return np.cbrt(lms) @ np.array(
        [[0.2104542553, 0.7936177850, -0.0040720468],
         [1.9779984951, -2.4285922050, 0.4505937099],
         [0.0259040371, 0.7827717662, -0.8086757660]]
    ).T  # fmt: skip


@functools.cache
def _candidates() -> tuple[np.ndarray, np.ndarray]:
    """The candidate grid in sRGB (M, 3) and in OKLab (M, 3), mid lightness only."""
    levels = np.linspace(0.0, 1.0, GRID_LEVELS)
    rgb = np.stack(np.meshgrid(levels, levels, levels, indexing="ij"), axis=-1).reshape(-1, 3)
    lab = oklab(rgb)
    kept = (lab[:, 0] >= LIGHTNESS[0]) & (lab[:, 0] <= LIGHTNESS[1])
    return rgb[kept], lab[kept]


def distinct_colors(first: Sequence[RGB], count: int) -> list[RGB]:
    """`count` sRGB colours (0..1): `first` in order, then each next the candidate whose OKLab distance
    to the nearest colour already chosen is largest (ties: the first in grid order). Past the grid's
    size (about 3000 colours, more than any eye tells apart) the sequence repeats."""
    chosen: list[RGB] = [(float(r), float(g), float(b)) for r, g, b in first[:count]]
    rgb, lab = _candidates()
    nearest = np.full(len(lab), np.inf)
    for colour in chosen:
        nearest = np.minimum(nearest, np.linalg.norm(lab - oklab(colour), axis=1))
    for _ in range(min(count - len(chosen), len(lab))):
        pick = int(np.argmax(nearest))
        chosen.append((float(rgb[pick, 0]), float(rgb[pick, 1]), float(rgb[pick, 2])))
        nearest = np.minimum(nearest, np.linalg.norm(lab - lab[pick], axis=1))
        nearest[pick] = -np.inf  # taken
    return [chosen[i % len(chosen)] for i in range(count)] if chosen else []
