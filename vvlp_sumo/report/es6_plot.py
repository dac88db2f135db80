"""Figure in the style of the survey's Fig. "ES6": std and mean error along the path per speed."""

from __future__ import annotations

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from .error_axes import mark_cm_level


def plot_es6(table: pd.DataFrame, path, medians: pd.DataFrame) -> None:
    """The figure of an ES6 table and its medians per speed (:func:`vvlp_sumo.paper.es6.speed_summary`)."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    hyb = table[table.method == "hybrid"]
    cmap = plt.get_cmap("viridis")
    speeds = sorted(hyb.speed_factor.unique())
    for i, (f, g) in enumerate(hyb.groupby("speed_factor")):
        c = cmap(i / max(1, len(speeds) - 1))
        axes[0].semilogy(g.path_index, g.std_m, color=c, label=f"{f:g}x")
        axes[1].semilogy(g.path_index, g.mean_max_error_m, color=c, label=f"{f:g}x")
    for name, g in medians.groupby("method", sort=False):
        style = "--" if name.endswith("_tracked") else "-"
        label = f"{name.replace('_', ' ')}: max error"
        axes[2].loglog(g.speed_factor, g.mean_max_error_m, style, marker="o", label=label)
    h = medians[medians.method == "hybrid"]
    axes[2].loglog(h.speed_factor, h.std_m, "k:", marker="s", label="hybrid: std")
    axes[0].set(title="(a) hybrid: std of the error", ylabel="[m]")
    axes[1].set(title="(b) hybrid: mean of the max error over the interval", ylabel="[m]")
    for ax in axes[:2]:
        ax.set_xlabel("path index (1 kHz sample at the window's start)")
    axes[2].set(title="(c) medians along the path vs speed", xlabel="speed factor", ylabel="[m]")
    axes[2].set_xticks(speeds, [f"{s:g}" for s in speeds])
    axes[2].xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    mark_cm_level(axes)
    for ax in axes:
        ax.legend(fontsize=7)
    fig.suptitle(
        f"ES6 - platooning at 0.25x-4x speed ({table.trajectory.iloc[0]}), {table.weather.iloc[0]}, "
        f"{table.daylight.iloc[0].replace('_', ' ')} ({table.preset.iloc[0]} preset, "
        f"{int(table.iterations.iloc[0])} iterations)"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
