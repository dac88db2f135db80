"""A run's collision-warning report: the tables (:mod:`vvlp_sumo.safety.run_safety`), a text
summary and two figures: the TTC of the most threatening leader over time from the truth and
each method, and the missed and false warnings per method and threshold (docs/warnings.md)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..safety.episodes import Threshold
from ..safety.run_safety import TRUTH, WARNED_RELATIONS, run_warnings, write_warning_tables
from ..style import method_colours

#: the TTC figure's upper limit [s] (TTC above it is no threat in any threshold used)
TTC_AXIS_MAX_S = 10.0


def write_warnings_report(out_dir: str | Path, thresholds: list[Threshold], latency_s: float = 0.0):
    """(summary text, paths written) of a run folder's warnings."""
    out = Path(out_dir)
    safety, episodes, summary = run_warnings(out, thresholds, latency_s)
    paths = write_warning_tables(out, safety, episodes, summary)
    methods = [m for m in pd.unique(safety["source"]) if m != TRUTH]
    colours = method_colours(methods)
    paths.append(_ttc_figure(safety, thresholds, methods, colours, out / "warnings_ttc.png"))
    paths.append(_counts_figure(summary, methods, colours, out / "warnings_missed_false.png"))
    return _text(summary, safety, latency_s), paths


def _text(summary: pd.DataFrame, safety: pd.DataFrame, latency_s: float) -> str:
    truth = safety[safety["source"] == TRUTH]
    head = f"## Collision warnings (latency {latency_s:g} s; docs/warnings.md)"
    if truth.empty:
        return f"\n{head}\nno relation-instant ahead of an ego in this run (no leader, crossing, oncoming, adjacent)\n"
    per = truth["relation"].value_counts()
    instants = ", ".join(f"{per[r]} {r}" for r in WARNED_RELATIONS if r in per)
    lines = [
        "",
        head,
        f"relation-instants ahead: {instants}; lowest true TTC "
        + (f"{np.nanmin(truth['ttc']):.2f} s" if np.isfinite(truth["ttc"]).any() else "none (never closing in)"),
        "",
        "| threshold | method | relation | true episodes | missed | false | lead-time error median [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary.itertuples():
        lead = f"{r.lead_time_median_s:+.2f}" if np.isfinite(r.lead_time_median_s) else "-"
        counts = f"{r.true_episodes} | {r.missed} | {r.false_warnings}"
        lines.append(f"| {r.threshold} | {r.method} | {r.relation} | {counts} | {lead} |")
    return "\n".join(lines) + "\n"


def _ttc_figure(safety, thresholds, methods, colours, path: Path) -> Path:
    """TTC over time of the pair with the lowest true TTC."""
    truth = safety[safety["source"] == TRUTH]
    fig, ax = plt.subplots(figsize=(8, 4.2))
    if np.isfinite(truth["ttc"]).any():
        worst = truth.loc[truth["ttc"].idxmin()]
        pair = (safety["ego"] == worst["ego"]) & (safety["target"] == worst["target"])
        for m in methods:
            g = safety[pair & (safety["source"] == m)]
            ax.plot(g["time_s"], g["ttc"], ".", ms=3, color=colours[m], label=m)
        g = safety[pair & (safety["source"] == TRUTH)]
        ax.plot(g["time_s"], g["ttc"], "-", color="black", lw=2, label="truth (SUMO)")
        for thr in thresholds:
            if thr.measure == "ttc":
                ax.axhline(thr.value, color="grey", ls="--", lw=1)
                ax.text(g["time_s"].min(), thr.value, f" TTC {thr.value:g} s", va="bottom", fontsize=8, color="grey")
        who = f"{worst['ego']} to its {worst['relation']} {worst['target']}"
        title = f"TTC of {who} (lowest true TTC {worst['ttc']:.2f} s)"
        ax.legend(fontsize=7, ncol=3, loc="upper right")
    else:
        title = "TTC: no target ahead closes in on an ego in this run"
    ax.set(xlabel="time [s]", ylabel="TTC [s]", ylim=(0, TTC_AXIS_MAX_S), title=title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _counts_figure(summary: pd.DataFrame, methods, colours, path: Path) -> Path:
    """Missed (solid) and false (hatched) warnings per method, one panel per threshold."""
    names = list(pd.unique(summary["threshold"])) if len(summary) else []
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(3.2 * max(len(names), 1), 3.8), squeeze=False)
    for ax, name in zip(axes[0], names):
        s = summary[summary["threshold"] == name].groupby("method").sum(numeric_only=True).reindex(methods)
        x = np.arange(len(methods))
        ax.bar(x - 0.2, s["missed"], 0.4, color=[colours[m] for m in methods], label="missed")
        ax.bar(
            x + 0.2,
            s["false_warnings"],
            0.4,
            color="white",
            edgecolor=[colours[m] for m in methods],
            hatch="//",
            label="false",
        )
        ax.set_xticks(x, methods, rotation=60, ha="right", fontsize=7)
        ax.set_title(f"{name} ({int(s['true_episodes'].max())} true episodes)", fontsize=9)
        ax.set_ylim(0, max(1.0, ax.get_ylim()[1]))
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("warning episodes")
    if names:
        axes[0][0].legend(fontsize=7)
    else:
        axes[0][0].set_title("no relation-instant ahead: no warning episodes", fontsize=9)
    fig.suptitle("Missed and false warnings per method (all relations ahead)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
