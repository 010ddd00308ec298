"""The gain sweep of studies/gain_sweep.py as one PNG: IAE against constant g, adaptive g marked."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from runner.results import write_atomically


def write_gain_sweep(table: dict, path: Path) -> Path:
    """table[path][latency] = {"constant": {g: IAE (m s)}, "adaptive": {"g_final", "iae"}}: one panel
    per path, one curve per latency, the adaptive run as a marker at (its final g, its IAE)."""
    figure = Figure(figsize=(9.6, 4.0), dpi=120, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(1, len(table), squeeze=False)[0]
    for ax, (name, by_latency) in zip(axes, table.items(), strict=True):
        for i, (latency, entry) in enumerate(by_latency.items()):
            gains = sorted(entry["constant"], key=float)
            color = f"C{i}"
            label = "perfect link" if float(latency) == 0 else f"commands {float(latency):g} s late"
            ax.plot([float(g) for g in gains], [entry["constant"][g] for g in gains], "o-", color=color,
                    markersize=3, label=f"constant g, {label}")  # fmt: skip
            adaptive = entry["adaptive"]
            ax.plot(adaptive["g_final"], adaptive["iae"], "*", color=color, markersize=12,
                    markeredgecolor="k", label=f"adaptive (mu 0.3, g_init 30), {label}")  # fmt: skip
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="g (1/m^2)",
            ylabel="IAE of the position error (m s)",
            title=name,
        )
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="x-small")
    write_atomically(path, lambda tmp: figure.savefig(tmp, format="png", metadata={"Software": None}))
    return path
