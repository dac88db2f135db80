"""Figure in the style of the survey's Fig. "ES4": std heat maps, white where there is no fix,
orange contour at the cm-level boundary (std = 10 cm)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm

from ..metrics import CM_LEVEL_M


def plot_es4(table: pd.DataFrame, path) -> None:
    methods = list(dict.fromkeys(table.method))
    fig, axes = plt.subplots(len(methods), 1, figsize=(9, 3.2 * len(methods)), constrained_layout=True, squeeze=False)
    norm = LogNorm(1e-3, 1.0)
    cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    for ax, name in zip(axes[:, 0], methods):
        g = table[table.method == name]
        xs, ys = np.unique(g.x_m), np.unique(g.y_m)
        grid = (
            g.pivot_table(index="x_m", columns="y_m", values="std_m", dropna=False)
            .reindex(index=xs, columns=ys)
            .to_numpy()
        )
        im = ax.pcolormesh(ys, xs, np.ma.masked_invalid(grid), norm=norm, cmap=cmap, shading="nearest")
        if np.isfinite(grid).any():
            # the cm-level boundary; no fix counts as far above it
            ax.contour(ys, xs, np.nan_to_num(grid, nan=10.0), levels=[CM_LEVEL_M], colors="orange")
        ax.set(xlabel="longitudinal y [m]", ylabel="lateral x [m]", title=name.replace("_", " "))
        fig.colorbar(im, ax=ax, label="std of positioning error [m]")
    fig.suptitle(
        f"ES4 - operational range, clear, indirect sun ({table.preset.iloc[0]} preset, "
        f"{int(table.iterations.iloc[0])} iterations)\nwhite: no fix; orange line: std = 10 cm (the cm-level boundary)"
    )
    fig.savefig(path, dpi=100)
    plt.close(fig)
