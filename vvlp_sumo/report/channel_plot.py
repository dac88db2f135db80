"""Figure for ``vvlp-sumo channel --plot``: received power and SNR versus distance."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt
import pandas as pd


def plot_channel(table: pd.DataFrame, path: str, title: str = "Link budget") -> None:
    """Power (per weather) and SNR (per weather x daylight) versus distance, log-scaled power."""
    fig, (ax_p, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    styles = {"night": "-", "indirect_sun": "--", "direct_sun": ":"}
    for weather, g in table.groupby("weather", sort=False):
        first = g[g["daylight"] == g["daylight"].iloc[0]]
        (line,) = ax_p.semilogy(first["distance_m"], first["power_uw"], marker=".", label=weather)
        for daylight, gd in g.groupby("daylight", sort=False):
            ax_s.plot(
                gd["distance_m"],
                gd["snr_db"],
                styles.get(daylight, "-"),
                color=line.get_color(),
                label=f"{weather}, {daylight}",
            )
    ax_p.set(xlabel="distance [m]", ylabel="received power [uW]", title="Received optical power")
    ax_s.set(xlabel="distance [m]", ylabel="SNR in B_eff [dB]", title="Pass-band SNR")
    for ax in (ax_p, ax_s):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.savefig(path, dpi=120)
    plt.close(fig)
