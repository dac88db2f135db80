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
    fig, (ax_s, ax_m, ax_w) = plt.subplots(1, 3, figsize=(17, 4.6), constrained_layout=True)
    hyb = table[table.method == "hybrid"]
    for (cond, weather, daylight), g in hyb.groupby(["condition", "weather", "daylight"], sort=False):
        kw = dict(ls=STYLE[weather], color=COLOUR[daylight], label=cond)
        ax_s.semilogy(g.t_s, g.std_m, **kw)
        ax_m.semilogy(g.t_s, g.mean_m, **kw)
    xlabel = "t [s] from the pair's first shared sample"
    ax_s.set(title="(a) hybrid: std of the positioning error", xlabel=xlabel, ylabel="[m]")
    ax_m.set(title="(b) hybrid: mean of the positioning error", xlabel=xlabel, ylabel="[m]")
    mark_cm_level((ax_s, ax_m))
    for ax in (ax_s, ax_m, ax_w):  # the whole recording: instants without a fix show as gaps
        ax.set_xlim(table.t_s.min(), table.t_s.max())
    _warning_panel(ax_w, table, xlabel)
    ax_m.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle(
        f"ES5 - recorded collision threat ({table.trajectory.iloc[0]}), "
        f"{table.preset.iloc[0]} preset, {int(table.iterations.iloc[0])} iterations"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _warning_panel(ax, table: pd.DataFrame, xlabel: str) -> None:
    """(c) the true TTC along the recording and the share of iterations whose hybrid fixes warn
    (TTC below the threshold) per condition (docs/warnings.md)."""
    hyb = table[table.method == "hybrid"]
    first = hyb[hyb.condition == hyb.condition.iloc[0]]
    ax.plot(first.t_s, first.ttc_true_s, color="black", lw=2, label="true TTC")
    ax.axhline(3.0, color="grey", ls="--", lw=1)
    ax.set(title="(c) TTC (truth) and hybrid's warning share", xlabel=xlabel, ylabel="TTC [s]", ylim=(0, 10))
    share = ax.twinx()
    for (cond, weather, daylight), g in hyb.groupby(["condition", "weather", "daylight"], sort=False):
        share.plot(g.t_s, g.warning_share, ls=STYLE[weather], color=COLOUR[daylight], lw=1)
    share.set(ylabel="share of iterations with TTC < 3 s", ylim=(0, 1.05))
