"""Figure in the style of the survey's Fig. "ES2": trajectory, std and mean of the error."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from .error_axes import mark_cm_level


def plot_es2(table: pd.DataFrame, traj, path) -> None:
    fig, (ax_t, ax_s, ax_m) = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
    xyz = traj.tx_xyz_m
    ax_t.plot(xyz[:, 0, 0], xyz[:, 0, 1], label="TX L (target)")
    ax_t.plot(xyz[:, 1, 0], xyz[:, 1, 1], label="TX R (target)")
    ax_t.plot([0, traj.rx_separation_m], [0, 0], "ks", label="ego RXs")
    ax_t.set(xlabel="x [m]", ylabel="y [m]", title="(a) relative trajectory", aspect="equal")
    ax_t.legend(fontsize=7)
    for name, g in table.groupby("method", sort=False):
        g = g[g.std_m.notna()]  # running fixes every other estimate under survey2023
        style = "--" if name.endswith("_tracked") else "-"
        (line,) = ax_s.semilogy(g.t_window_start_s, g.std_m, style, label=name.replace("_", " "))
        ax_m.semilogy(g.t_window_start_s, g.mean_m, style, color=line.get_color())
    ax_s.semilogy(
        table.t_window_start_s[table.method == "hybrid"],
        table.sqrt_crlb_m[table.method == "hybrid"],
        "k:",
        lw=1,
        label="hybrid sqrt(CRLB)",
    )
    for ax, what in ((ax_s, "(b) std"), (ax_m, "(c) mean")):
        ax.set(xlabel="t [s]", ylabel="positioning error [m]", title=f"{what} of positioning error")
    mark_cm_level((ax_s, ax_m))
    ax_s.legend(fontsize=7)
    fig.suptitle(
        f"ES2 - lane change, clear, indirect sun ({table.preset.iloc[0]} preset, "
        f"{int(table.iterations.iloc[0])} iterations)"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
