"""Figure in the style of the survey's Fig. "ES1": ranging std versus true range, log scale."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def plot_es1(table: pd.DataFrame, path, published: pd.DataFrame | None = None) -> None:
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    colours = {"autodigital": "tab:red", "dft": "tab:blue"}
    styles = {"night": "-", "direct_sun": "--"}
    for (tech, weather, daylight), g in table.groupby(["technique", "weather", "daylight"], sort=False):
        label = f"{'auto-digital' if tech == 'autodigital' else 'DFT-based'}, {weather}, {daylight.replace('_', ' ')}"
        ax.semilogy(g.range_m, g.std_m, styles[daylight], marker="o", ms=3, color=colours[tech], label=label)
    if published is not None:
        for (tech, cond), g in published.groupby(["technique", "condition"], sort=False):
            ax.semilogy(
                g.range_m, g.published_std_m, "x", color=colours[tech], ms=7, label=f"published: {tech}, {cond}"
            )
    ax.set(
        xlabel="true range [m]",
        ylabel="std of ranging error [m]",
        title=f"ES1 - range measurement techniques ({table.preset.iloc[0]} preset, "
        f"{int(table.iterations.iloc[0])} iterations)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.savefig(path, dpi=120)
    plt.close(fig)
