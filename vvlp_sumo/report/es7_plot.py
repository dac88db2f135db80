"""Figure in the style of the survey's Fig. "ES7": the hybrid's std along the path per TX pattern
and per TX height offset, and the direct range's bias against z^2 / (2 y)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from .error_axes import mark_cm_level


def plot_es7(table: pd.DataFrame, path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    hyb = table[table.method == "hybrid"]
    flat = hyb[hyb.height_m == 0.0]
    for pattern, g in flat.groupby("pattern", sort=False):
        axes[0].semilogy(g.path_index, g.std_m, label=pattern)
    lam = hyb[hyb.pattern == "Lambertian 20 deg"]
    cmap = plt.get_cmap("viridis")
    heights = sorted(lam.height_m.unique())
    for i, (z, g) in enumerate(lam.groupby("height_m")):
        axes[1].semilogy(g.path_index, g.std_m, color=cmap(i / max(1, len(heights) - 1)), label=f"z = {z:.2f} m")
    rng = table[(table.method == "direct_range") & (table.pattern == "Lambertian 20 deg")]
    for i, (z, g) in enumerate(rng.groupby("height_m")):
        axes[2].semilogy(g.path_index, g.mean_m, color=cmap(i / max(1, len(heights) - 1)), label=f"z = {z:.2f} m")
    axes[0].set(title="(a) hybrid std per TX pattern (z = 0)", ylabel="[m]")
    axes[1].set(title="(b) hybrid std per TX height (20 deg Lambertian)", ylabel="[m]")
    axes[2].set(title="(c) direct range: mean error (bias ~ lag + z^2 / 2y)", ylabel="[m]")
    mark_cm_level(axes)
    for ax in axes:
        ax.set_xlabel("path index (1 kHz sample at the window's start)")
        ax.legend(fontsize=7)
    fig.suptitle(
        f"ES7 - TX patterns and heights ({table.trajectory.iloc[0]}, 1x), {table.weather.iloc[0]}, "
        f"{table.daylight.iloc[0].replace('_', ' ')} "
        f"({table.preset.iloc[0]} preset, {int(table.iterations.iloc[0])} iterations)"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
