"""Figure in the style of the survey's Fig. "ES1": ranging std versus true range, log scale."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd


def plot_es1(table: pd.DataFrame, path, published: pd.DataFrame | None = None) -> None:
    """Std versus range per technique and condition. A std of exactly 0 (every iteration gave the
    same quantised range: auto-digital at short range) has no place on a log axis: it is drawn
    as a downward triangle on the axis floor, and the curve breaks there."""
    import numpy as np

    fig, ax = plt.subplots(figsize=(8.5, 4.5), constrained_layout=True)
    colours = {"autodigital": "tab:red", "dft": "tab:blue"}
    styles = {"night": ("-", "o"), "direct_sun": ((0, (5, 2)), "s")}
    positive = table.std_m[table.std_m > 0]
    floor = float(positive.min()) / 3 if len(positive) else 1e-6
    zero_label = "std 0 (all iterations equal)"
    for (tech, weather, daylight), g in table.groupby(["technique", "weather", "daylight"], sort=False):
        label = f"{'auto-digital' if tech == 'autodigital' else 'DFT-based'}, {weather}, {daylight.replace('_', ' ')}"
        ls, marker = styles[daylight]
        std = g.std_m.to_numpy(float)
        ax.semilogy(
            g.range_m, np.where(std > 0, std, np.nan), ls=ls, marker=marker, ms=3, color=colours[tech], label=label
        )
        zero = std == 0
        if zero.any():
            ax.semilogy(g.range_m[zero], np.full(zero.sum(), floor), "v", color=colours[tech], ms=6, label=zero_label)
            zero_label = None
    ax.set_ylim(bottom=floor / 1.5)
    if published is not None:
        for (tech, cond), g in published.groupby(["technique", "condition"], sort=False):
            ax.semilogy(
                g.range_m,
                g.published_std_m,
                "x" if "night" in cond else "+",
                color=colours[tech],
                ms=7,
                label=f"published: {tech}, {cond.replace('_', ' ')}",
            )
    ax.set(
        xlabel="true range [m]",
        ylabel="std of ranging error [m]",
        title=f"ES1 - range measurement techniques ({table.preset.iloc[0]} preset, "
        f"{int(table.iterations.iloc[0])} iterations)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, handlelength=3.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.savefig(path, dpi=120)
    plt.close(fig)
