"""Availability per map cell drawn over the network's lanes (docs/availability.md): where in a
city VLP has a cm-level fix of the vehicles around an ego.

Two panels over the same map: how many relation-instants each cell holds (the traffic VLP was
asked to serve there) and the share of them with a cm-level fix; the lanes in grey beneath.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D


def cells_figure(cells: pd.DataFrame, lanes: list[np.ndarray], cell_m: float, title: str, path: Path) -> Path:
    """Write the figure of ``cells`` (columns cell_x_m, cell_y_m, n, cm_level: one method's
    shares, pooled over relations) over the lane shapes ``lanes`` ((k, 2) [m] each) to ``path``."""
    if len(cells) == 0:
        fig, axes = plt.subplots(1, 2, figsize=(13, 5.6))
        for ax in axes:
            ax.text(0.5, 0.5, "no relations", ha="center", transform=ax.transAxes)
    else:
        x0, y0 = cells["cell_x_m"].min(), cells["cell_y_m"].min()
        nx = int(round((cells["cell_x_m"].max() - x0) / cell_m)) + 1
        ny = int(round((cells["cell_y_m"].max() - y0) / cell_m)) + 1
        # a map much wider than high (a highway) stacks its panels, else side by side
        wide = nx > 1.5 * ny
        aspect = (ny + 2) / (nx + 2)
        size = (12, 2 * min(max(10 * aspect, 1.6), 6) + 1.2) if wide else (13, min(max(5.5 * aspect, 3), 7) + 1.0)
        fig, axes = plt.subplots(2 if wide else 1, 1 if wide else 2, figsize=size, sharex=True, sharey=True)
        ix = np.rint((cells["cell_x_m"].to_numpy() - x0) / cell_m).astype(int)
        iy = np.rint((cells["cell_y_m"].to_numpy() - y0) / cell_m).astype(int)
        extent = (x0, x0 + nx * cell_m, y0, y0 + ny * cell_m)
        panels = (
            ("n", "relation-instants in the cell", "magma_r", matplotlib.colors.LogNorm(vmin=1)),
            ("cm_level", "share with a cm-level fix", "viridis", matplotlib.colors.Normalize(0, 1)),
        )
        for ax, (col, label, cmap, norm) in zip(axes, panels):
            grid = np.full((ny, nx), np.nan)
            grid[iy, ix] = cells[col].to_numpy(float)
            im = ax.imshow(grid, origin="lower", extent=extent, cmap=cmap, norm=norm, alpha=0.8, zorder=2)
            fig.colorbar(im, ax=ax, label=label, shrink=0.85)
            ax.set_ylabel("y [m] (network frame)")
        axes[-1].set_xlabel("x [m] (network frame)")
        if not wide:
            axes[0].set_xlabel("x [m] (network frame)")
        for ax in axes:
            ax.set_aspect("equal")
            ax.set_xlim(extent[0] - cell_m, extent[1] + cell_m)
            ax.set_ylim(extent[2] - cell_m, extent[3] + cell_m)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    if len(cells):
        # the lanes after the layout (inside the axes' limits they do not move it): a city's
        # thousands of lines drawn once, not once more for the layout
        xy = _lanes_path(lanes, extent, cell_m)
        for ax in axes:
            ax.add_line(Line2D(xy[:, 0], xy[:, 1], color="0.55", linewidth=0.4, zorder=1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _lanes_path(lanes: list[np.ndarray], extent, margin_m: float) -> np.ndarray:
    """The lanes within ``margin_m`` of ``extent`` as one polyline ((k, 2) [m]), a NaN row after
    each lane (a break the renderer does not draw): one path for the renderer instead of one per
    lane, and the lanes' bounding boxes from one pass over their points."""
    lanes = [s for s in lanes if len(s) >= 2]
    if not lanes:
        return np.empty((0, 2))
    starts = np.cumsum([0] + [len(s) for s in lanes[:-1]])
    points = np.concatenate(lanes)
    lo, hi = np.minimum.reduceat(points, starts), np.maximum.reduceat(points, starts)
    x0, x1, y0, y1 = extent[0] - margin_m, extent[1] + margin_m, extent[2] - margin_m, extent[3] + margin_m
    near = (hi[:, 0] >= x0) & (lo[:, 0] <= x1) & (hi[:, 1] >= y0) & (lo[:, 1] <= y1)
    gap = np.full((1, 2), np.nan)
    return np.concatenate([part for s, keep in zip(lanes, near) if keep for part in (s, gap)] or [np.empty((0, 2))])
