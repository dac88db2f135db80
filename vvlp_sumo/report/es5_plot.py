"""Figure in the style of the survey's Fig. "ES5": the recorded pair, and the hybrid's std and
mean error per weather x daylight condition."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from .error_axes import mark_cm_level

STYLE = {"clear": "-", "rain": "--", "fog": ":"}
COLOUR = {"night": "tab:blue", "indirect_sun": "tab:orange", "direct_sun": "tab:red"}


def plot_es5(table: pd.DataFrame, path) -> None:
    fig, (ax_s, ax_m) = plt.subplots(1, 2, figsize=(12, 4.6), constrained_layout=True)
    hyb = table[table.method == "hybrid"]
    for (cond, weather, daylight), g in hyb.groupby(["condition", "weather", "daylight"], sort=False):
        kw = dict(ls=STYLE[weather], color=COLOUR[daylight], label=cond)
        ax_s.semilogy(g.t_s, g.std_m, **kw)
        ax_m.semilogy(g.t_s, g.mean_m, **kw)
    xlabel = "t [s] from the pair's first shared sample"
    ax_s.set(title="(a) hybrid: std of the positioning error", xlabel=xlabel, ylabel="[m]")
    ax_m.set(title="(b) hybrid: mean of the positioning error", xlabel=xlabel, ylabel="[m]")
    mark_cm_level((ax_s, ax_m))
    for ax in (ax_s, ax_m):  # the whole recording: instants without a fix show as gaps
        ax.set_xlim(table.t_s.min(), table.t_s.max())
    ax_m.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle(
        f"ES5 - recorded collision threat ({table.trajectory.iloc[0]}), "
        f"{table.preset.iloc[0]} preset, {int(table.iterations.iloc[0])} iterations"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
