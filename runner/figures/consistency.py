"""Monte Carlo consistency figures of one robot over a variant's seeds (matplotlib, Agg, PNG).

- `<robot>_nees.png`: the ensemble-average NEES against time for the pose (3 dof), position (2) and
  heading (1), each with its two-sided 95 % chi-square bounds for N runs and the settling time;
- `<robot>_nis.png`: the ensemble-average NIS of the fixes (2 dof) and the gyro (1 dof) against time,
  with the bounds for the number of samples averaged at each tick.
See `runner.analysis.consistency` for the statistics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from runner.analysis.consistency import NEES_KINDS, NIS_SENSORS, Ensemble
from runner.results import write_atomically

DPI = 120


def write_consistency_figures(ens: Ensemble, out_dir: Path) -> list[Path]:
    """Write the NEES and NIS figures of `ens` into out_dir; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    nees_path, nis_path = out_dir / f"{ens.robot}_nees.png", out_dir / f"{ens.robot}_nis.png"
    panels = [
        (f"{kind} NEES ({dof} dof)", ens.nees[kind], np.full_like(ens.t, ens.nees_bounds[kind][0]),
         np.full_like(ens.t, ens.nees_bounds[kind][1]), dof)
        for kind, (_, dof) in NEES_KINDS.items()
    ]  # fmt: skip
    _save(nees_path, ens, panels, f"{ens.robot}: ensemble-average NEES, N = {ens.runs}")
    panels = [
        (f"{sensor} NIS ({dof} dof)", ens.nis[sensor], *ens.nis_bounds[sensor], dof)
        for sensor, (_, dof, _) in NIS_SENSORS.items()
    ]
    _save(nis_path, ens, panels, f"{ens.robot}: ensemble-average NIS, N = {ens.runs}")
    return [nees_path, nis_path]


def _save(path: Path, ens: Ensemble, panels: list, title: str) -> None:
    figure = Figure(figsize=(6.4, 2.2 * len(panels)), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (label, values, lo, hi, dof) in zip(axes, panels, strict=True):
        shown = np.isfinite(values)
        ax.plot(ens.t[shown], values[shown], color="C0", linewidth=1.0, label="ensemble average")
        # NIS bounds exist only at ticks with samples (they depend on how many runs had one there).
        ax.plot(ens.t[shown], lo[shown], color="C3", linestyle="--", linewidth=0.8, label="95 % bounds")
        ax.plot(ens.t[shown], hi[shown], color="C3", linestyle="--", linewidth=0.8)
        ax.axhline(dof, color="0.5", linewidth=0.8)
        ax.axvline(ens.settle_time, color="0.7", linestyle=":", linewidth=0.8, label="settling time")
        ax.set(ylabel=label)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set(xlabel="time (s)")
    write_atomically(path, lambda tmp: figure.savefig(tmp, format="png", metadata={"Software": None}))
