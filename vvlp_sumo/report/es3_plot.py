"""Figure in the style of the survey's Fig. "ES3": test points, CRLB and sampled std per axis."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from ..constants import PAPER_EGO_RX_SEPARATION_M as EGO_RX_SEPARATION_M


def plot_es3(table: pd.DataFrame, path) -> None:
    fig, (ax_p, ax_x, ax_y) = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
    pts = table.drop_duplicates("point")
    ax_p.plot(pts.x_m, pts.y_m, "o-", ms=4)
    for _, r in pts.iterrows():
        ax_p.annotate(str(int(r.point)), (r.x_m, r.y_m), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax_p.plot([0, EGO_RX_SEPARATION_M], [0, 0], "ks")
    ax_p.set(xlabel="x [m]", ylabel="y [m]", title="(a) test locations (TX 1)", aspect="equal")
    for name, g in table.groupby("method", sort=False):
        for ax, axis in ((ax_x, "x"), (ax_y, "y")):
            (line,) = ax.semilogy(g.point, g[f"sqrt_crlb_{axis}_m"], "-", label=f"{name} sqrt(CRLB)")
            ax.semilogy(g.point, g[f"std_{axis}_m"], "o", color=line.get_color(), ms=3)
    for ax, axis in ((ax_x, "lateral x"), (ax_y, "longitudinal y")):
        ax.set(
            xlabel="test location index",
            ylabel="std [m]",
            title=f"({'b' if 'x' in axis else 'c'}) {axis}: CRLB (lines), simulated (dots)",
        )
        ax.grid(True, which="both", alpha=0.3)
    ax_x.legend(fontsize=6)
    fig.suptitle(f"ES3 - fog, night ({table.preset.iloc[0]} preset, {int(table.iterations.iloc[0])} iterations)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
