"""A controlled run's report (docs/control.md): per car the metrics of
:mod:`vvlp_sumo.control.metrics` (control_summary.parquet), a text table and three figures:
the speed of every car over time, gamma per car (a sinusoid leader), the spacing error per car."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..control.controllers import parse_controller
from ..control.metrics import run_metrics


def write_control_report(out_dir: str | Path) -> tuple[str, list[Path]]:
    out = Path(out_dir)
    table, cars, facts = run_metrics(out)
    paths = [out / "control_summary.parquet"]
    cars.to_parquet(paths[0], index=False)
    if len(table):
        paths += [_speeds_figure(table, facts, out / "control_speeds.png"), _error_figure(table, facts, out)]
        if np.isfinite(cars["gamma"]).any():
            paths.append(_gamma_figure(cars, facts, out / "control_gamma.png"))
    collided = pd.read_parquet(out / "control_collisions.parquet")
    return _text(cars, facts, len(collided.drop_duplicates(["collider", "victim"]))), paths


def _title(facts: dict) -> str:
    latency = f"latency {facts['source_latency_s']:g} s"
    return f"{facts['control']} on {facts['source']} ({latency}, outage {facts['outage']})"


def _text(cars: pd.DataFrame, facts: dict, collisions: int) -> str:
    lines = [
        "",
        f"## VLP in the loop: {_title(facts)}",
        f"leader {facts['profile']}; following from {facts['begin_s']:g} s; "
        f"{collisions} collisions (SUMO; pairs of vehicles)",
        "",
        "| car | spacing error RMS / max [m] | gamma | min gap [m] | min TTC [s] | outage share | longest outage [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    f = lambda x, p=2: "-" if not np.isfinite(x) else f"{x:.{p}f}"
    for r in cars[cars["position"] > 0].itertuples():
        lines.append(
            f"| {r.vehicle} | {f(r.spacing_error_rms_m)} / {f(r.spacing_error_max_m)} | {f(r.gamma, 3)} | "
            f"{f(r.min_gap_m)} | {f(r.min_ttc_s)} | {f(r.outage_share, 3)} | {f(r.longest_outage_s)} |"
        )
    return "\n".join(lines) + "\n"


def _speeds_figure(table: pd.DataFrame, facts: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 4.2))
    cmap = plt.get_cmap("viridis")
    members = facts["members"]
    for i, v in enumerate(members):
        car = table[table["vehicle"] == v]
        ax.plot(car["time_s"], car["speed_m_s"] * 3.6, lw=1.0, color=cmap(i / max(len(members) - 1, 1)),
                label=f"{v} ({'leader' if i == 0 else i})")  # fmt: skip
    ax.axvline(facts["begin_s"], color="grey", ls=":", lw=1)
    ax.set(xlabel="time [s]", ylabel="speed [km/h]", title=f"Speeds: {_title(facts)}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _error_figure(table: pd.DataFrame, facts: dict, out: Path) -> Path:
    spacing = parse_controller(facts["control"]).spacing_m
    fig, ax = plt.subplots(figsize=(8, 4.2))
    cmap = plt.get_cmap("viridis")
    members = facts["members"]
    for i, v in enumerate(members[1:], start=1):
        car = table[(table["vehicle"] == v) & (table["time_s"] >= facts["begin_s"])]
        e = car["gap_true_m"] - spacing(car["speed_m_s"].to_numpy())
        ax.plot(car["time_s"], e, lw=1.0, color=cmap(i / max(len(members) - 1, 1)), label=f"{v} ({i})")
    ax.axhline(0, color="black", lw=0.8)
    ax.set(xlabel="time [s]", ylabel="spacing error [m]", title="True gap minus the controller's desired gap")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    path = out / "control_spacing_error.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _gamma_figure(cars: pd.DataFrame, facts: dict, path: Path) -> Path:
    f = cars[cars["position"] > 0]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.bar(f["position"], f["gamma"], color=["tab:red" if g > 1 else "tab:blue" for g in f["gamma"]])
    ax.axhline(1.0, color="black", lw=1, ls="--")
    ax.set(xlabel="follower (1: behind the leader)", ylabel="gamma = A_i / A_(i-1)",
           title="String stability at the leader's frequency (> 1: amplifies)")  # fmt: skip
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
