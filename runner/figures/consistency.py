"""Monte Carlo consistency figures of one robot over a variant's seeds, each a PDF and a 300-dpi PNG
one column wide (`runner.figures.style`).

- `<robot>_nees`: the ensemble-average NEES against time for the pose (3 dof), position (2) and
  heading (1), each with its two-sided 95 % chi-square bounds for N runs and the settling time;
- `<robot>_nis`: the ensemble-average NIS of the fixes (2 dof) and the gyro (1 dof) against time,
  with the bounds for the number of samples averaged at each tick.
See `runner.analysis.consistency` for the statistics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from runner.analysis.consistency import NEES_KINDS, NIS_SENSORS, Ensemble
from runner.figures.fitting import legend_below
from runner.figures.style import FIGURE_SIZE, save

#: Height of one panel (in) of these stacked figures, and what the title and legend take besides.
PANEL_HEIGHT, FRAME_HEIGHT = 1.25, 0.9


def write_consistency_figures(ens: Ensemble, out_dir: Path) -> list[Path]:
    """Write the NEES and NIS figures of `ens` into out_dir (PDF, PNG); returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    nees = [
        (f"{kind} NEES ({dof} dof)", ens.nees[kind], np.full_like(ens.t, ens.nees_bounds[kind][0]),
         np.full_like(ens.t, ens.nees_bounds[kind][1]), dof)
        for kind, (_, dof) in NEES_KINDS.items()
    ]  # fmt: skip
    nis = [
        (f"{sensor} NIS ({dof} dof)", ens.nis[sensor], *ens.nis_bounds[sensor], dof)
        for sensor, (_, dof, _) in NIS_SENSORS.items()
    ]
    paths = []
    for name, panels, what in ((f"{ens.robot}_nees", nees, "NEES"), (f"{ens.robot}_nis", nis, "NIS")):
        title = f"{ens.robot}: ensemble-average {what}, N = {ens.runs}"
        size = (FIGURE_SIZE[0], FRAME_HEIGHT + PANEL_HEIGHT * len(panels))
        paths += save(out_dir / name, lambda f, p=panels, t=title: _draw(f, ens, p, t), size=size)  # type: ignore[misc]  # a lambda's defaults
    return paths


def _draw(figure: Figure, ens: Ensemble, panels: list, title: str) -> None:
    axes = figure.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (label, values, lo, hi, dof) in zip(axes, panels, strict=True):
        shown = np.isfinite(values)
        ax.plot(ens.t[shown], values[shown], color="C0", label="ensemble average")
        # NIS bounds exist only at ticks with samples (they depend on how many runs had one there).
        ax.plot(ens.t[shown], lo[shown], color="C3", linestyle="--", linewidth=0.8, label="95 % bounds")
        ax.plot(ens.t[shown], hi[shown], color="C3", linestyle="--", linewidth=0.8)
        ax.axhline(dof, color="0.5", linewidth=0.8)
        ax.axvline(ens.settle_time, color="0.7", linestyle=":", linewidth=0.8, label="settling time")
        ax.set(ylabel=label)
        ax.grid(True)
    axes[0].set_title(title)
    axes[-1].set(xlabel="time (s)")
    legend_below(figure, list(zip(*axes[0].get_legend_handles_labels(), strict=True)))
