"""Figures and summary of a fleet study (``vvlp-sumo study report DIR``; docs/studies.md).

Shares of several runs are pooled weighted by their relation-instants (``n``): the share of all
sampled relation-instants of those runs.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..errors import VvlpError
from ..reasons import Reason
from ..relation_names import RELATIONS

SHARES = ("in_view", "fix", "cm_level")
SHARE_LABELS = {"in_view": "link in view", "fix": "fix", "cm_level": "cm-level fix"}
CM_NOTE = "cm-level: predicted std + mobility-induced error < 10 cm (survey Sec. II-B)"


def pooled(table: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Shares pooled over runs (weighted by n) per ``by``."""
    t = table.copy()
    for s in SHARES:
        t[s] = t[s] * t["n"]
    g = t.groupby(by, observed=True, sort=True)[["n", *SHARES]].sum()
    for s in SHARES:
        g[s] = g[s] / g["n"]
    return g.reset_index()


def varied_axes(summary: pd.DataFrame) -> list[str]:
    """The columns of the study's axes that take more than one value among the complete runs
    (the run's own column where the axis is one, ``scenario``, ``penetration``, ..., else
    ``axis.<key>``, e.g. ``axis.timing.vlp_rate_hz``), the seed left out: the report keeps them
    apart and pools over seeds only."""
    out = []
    for col in (c for c in summary.columns if c.startswith("axis.")):
        name = col.removeprefix("axis.")
        if name in ("seed", "methods"):  # seeds are pooled; methods are a column already
            continue
        own = name if name in summary.columns else col
        if own not in out and summary[own].astype(str).nunique() > 1:
            out.append(own)
    return out


def _method(summary: pd.DataFrame, method: str | None) -> str:
    methods = list(dict.fromkeys(summary["method"].astype(str)))
    if method is None:
        return "hybrid" if "hybrid" in methods else methods[0]
    if method not in methods:
        raise VvlpError(f"--method {method}: the study has {', '.join(methods)}")
    return method


def _relations_in(table: pd.DataFrame) -> list[str]:
    have = set(table["relation"].astype(str))
    return [r for r in RELATIONS if r in have]


def write_study_report(out_dir: str | Path, method: str | None = None) -> tuple[str, list[Path]]:
    """summary.md and its figures in the study folder (availability vs penetration and gap,
    outages, the relative-position map, a map of cells per scenario); returns (summary text,
    paths)."""
    out = Path(out_dir)
    if not (out / "runs.csv").is_file() and (out / "study.toml").is_file():
        # a study killed before its first aggregation: aggregate the runs that finished
        from ..study.driver import aggregate
        from ..study.spec import load_study

        aggregate(out, load_study(out / "study.toml"))
    try:
        summary = pd.read_parquet(out / "availability.parquet")
        runs = pd.read_csv(out / "runs.csv")
    except FileNotFoundError:
        raise VvlpError(f"{out}: not a study folder (no study.toml / runs.csv; run 'vvlp-sumo study run')") from None
    n_ok = int((runs["status"] == "complete").sum())
    missing = runs["status"] == "missing"
    lines = [
        f"# vvlp-sumo study: {out}",
        "",
        f"{len(runs)} runs: {n_ok} complete"
        + (
            f", {int(missing.sum())} not finished (the study was stopped; 'vvlp-sumo study run' runs them)"
            if missing.any()
            else ""
        ),
    ]
    failed = runs[(runs["status"] != "complete") & ~missing]
    for _, r in failed.iterrows():
        lines.append(f"- run {r['run_id']} {r['status']}: {r['error']}")
    if len(summary) == 0:
        text = "\n".join(lines + ["", "no complete run: nothing to report"]) + "\n"
        (out / "summary.md").write_text(text)
        return text, [out / "summary.md"]
    method = _method(summary, method)
    axes = varied_axes(summary)
    veh_h = runs["vehicle_s"].fillna(0).sum() / 3600
    wall_h = runs["wall_s"].fillna(0).sum() / 3600
    # (the runs' own CPU, SUMO's included: the study's driver and worker starts come on top;
    # studies of earlier versions have no cpu_s)
    cpu_h = runs["cpu_s"].fillna(0).sum() / 3600 if "cpu_s" in runs else 0.0
    lines += [
        f"simulated {veh_h:.2f} vehicle-hours in {wall_h * 3600:.0f} s of run wall time"
        + (f" ({veh_h / wall_h:.0f} vehicle-hours per run-wall-hour)" if wall_h > 0 else "")
        + (f" and {cpu_h * 3600:.0f} CPU-s of the runs ({veh_h / cpu_h:.0f} per run-CPU-hour)" if cpu_h > 0 else ""),
        "",
        f"Shares of relation-instants (pooled over seeds and the runs of each setting; every axis the "
        f"study varied kept apart); {CM_NOTE}:",
        "",
        "```",
        pooled(summary, ["relation", "method", *_unique(["daylight", "weather", *axes])]).to_string(
            index=False, float_format="%.3f"
        ),
        "```",
    ]
    road = _read_optional(out / "availability_road.parquet")
    if len(road):
        lines += [
            "",
            f"{method} per road class of the ego's edge (availability_road.parquet; per map cell:",
            "availability_cells.parquet, availability_cells_<scenario>.png):",
            "",
            "```",
            pooled(road[road["method"].astype(str) == method], ["relation", "road_class", *axes]).to_string(
                index=False, float_format="%.3f"
            ),
            "```",
        ]
    lines += _warnings_lines(_read_optional(out / "warnings.parquet"), axes)
    control = _read_optional(out / "control_summary.parquet")
    control_paths = []
    if len(control):
        table = control_settings(control, axes)
        lines += _control_lines(table)
        if table["gamma_max"].notna().any():
            control_paths.append(_control_figure(table, out / "control_gamma_max.png"))
    paths = [
        *control_paths,
        *_cell_figures(out, _read_optional(out / "availability_cells.parquet"), method),
        _penetration_figure(summary, method, out / "availability_vs_penetration.png"),
        _gap_figure(pd.read_parquet(out / "availability_gap.parquet"), method, out / "availability_vs_gap.png"),
        _outage_figure(
            pd.read_parquet(out / "outages.parquet", columns=["method", "reason", "duration_s"]),
            method,
            out / "outage_cdf.png",
        ),
        _map_figure(pd.read_parquet(out / "availability_map.parquet"), method, out / "availability_map.png"),
    ]
    text = "\n".join(lines) + "\n"
    (out / "summary.md").write_text(text)
    return text, [out / "summary.md", *paths]


def _warnings_lines(warnings: pd.DataFrame, axes: list[str]) -> list[str]:
    """The collision warnings (``study.warnings``): per threshold, method, relation and every
    varied axis the true episodes, missed and false warnings summed over the runs, the lead-time error's
    median of the runs' medians (docs/warnings.md)."""
    if not len(warnings):
        return []
    relation = ["relation"] if "relation" in warnings else []  # (studies of older versions: leaders only)
    by = ["threshold", "method", *relation, *_unique(["daylight", "weather", *axes])]
    table = warnings.groupby(by, sort=False, observed=True).agg(
        true_episodes=("true_episodes", "sum"),
        missed=("missed", "sum"),
        false_warnings=("false_warnings", "sum"),
        lead_time_median_s=("lead_time_median_s", "median"),
    )
    return [
        "",
        "Collision warnings per relation (warnings.parquet; summed over the runs of each setting; docs/warnings.md):",
        "",
        "```",
        table.reset_index().to_string(index=False, float_format="%.2f"),
        "```",
    ]


#: the control loop's columns of a controlled study's tables (RunSpec.columns)
CONTROL_SETTING = ("control", "source", "source_latency_s", "outage")
#: how a per-car metric pools over a run's followers, then over the runs of a setting (e2: the
#: squared spacing-error RMS)
CONTROL_POOL = {
    "e2": "mean",
    "spacing_error_max_m": "max",
    "min_gap_m": "min",
    "min_ttc_s": "min",
    "collisions": "sum",
    "outage_share": "mean",
    "fallback_s": "sum",
}


def control_settings(control: pd.DataFrame, axes: list[str]) -> pd.DataFrame:
    """The platoon metrics of a controlled study (control_summary.parquet, one row per run and
    car) per setting: the loop (controller, source, latency, outage policy), the daylight and
    weather and every other varied axis, over the runs of the setting (seeds) and their
    followers: runs, runs string stable (every follower's gamma <= 1), the largest gamma, the
    spacing error's RMS over followers and runs and its largest value, the smallest true gap and
    TTC, collisions (pairs of vehicles, summed), the mean outage share and the time in fallback
    or braking summed."""
    f = control[control["position"] > 0].copy()
    by = _unique([*CONTROL_SETTING, "daylight", "weather", *axes])
    f["e2"] = f["spacing_error_rms_m"] ** 2
    pool = {c: (c, how) for c, how in CONTROL_POOL.items()}
    per_run = f.groupby([*by, "run_id"], sort=False, observed=True).agg(gamma_max=("gamma", "max"), **pool)
    per_run["stable"] = per_run["gamma_max"] <= 1.0
    table = per_run.groupby(by, sort=False, observed=True).agg(
        runs=("e2", "size"), stable_runs=("stable", "sum"), gamma_max=("gamma_max", "max"), **pool
    )
    table.insert(3, "spacing_error_rms_m", np.sqrt(table.pop("e2")))
    if table["gamma_max"].isna().all():  # (no sinusoid leader: no gamma, no stability count)
        table = table.drop(columns=["gamma_max", "stable_runs"])
    return table.reset_index()


def _control_lines(table: pd.DataFrame) -> list[str]:
    return [
        "",
        "VLP in the loop per setting (control_summary.parquet; followers of every run of the setting; "
        "stable: every gamma <= 1; docs/control.md):",
        "",
        "```",
        table.to_string(index=False, float_format="%.3f"),
        "```",
    ]


def _control_figure(table: pd.DataFrame, path: Path) -> Path:
    """The largest gamma per setting (red: amplifies, some follower's gamma above 1)."""
    labels = table.iloc[:, : table.columns.get_loc("runs")].astype(str)  # the setting's columns
    varied = labels.nunique() > 1
    fixed = ", ".join(f"{k} {v}" for k, v in labels.loc[:, ~varied].iloc[0].items()) if varied.any() else ""
    names = [" ".join(r) for r in labels.loc[:, varied if varied.any() else slice(None)].itertuples(index=False)]
    fig, ax = plt.subplots(figsize=(7, 0.9 + 0.32 * len(table)))
    gamma = table["gamma_max"].to_numpy(float)
    ax.barh(np.arange(len(table)), gamma, color=["tab:red" if g > 1 else "tab:blue" for g in gamma])
    ax.axvline(1.0, color="black", lw=1, ls="--")
    ax.set_yticks(np.arange(len(table)), names, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("largest gamma = A_i / A_(i-1) over the followers (> 1: the string amplifies)")
    ax.grid(axis="x", alpha=0.3)
    return _save(fig, "String stability per setting" + (f" ({fixed})" if fixed else ""), path)


def _unique(names: list[str]) -> list[str]:
    return list(dict.fromkeys(names))


def _read_optional(path: Path) -> pd.DataFrame:
    """A study table that an older study folder may lack (empty then)."""
    return pd.read_parquet(path) if path.is_file() else pd.DataFrame()


def _cell_figures(out: Path, cells: pd.DataFrame, method: str) -> list[Path]:
    """One map of the cells per scenario, over the lanes of its network (the .sumocfg its runs
    recorded; no lanes where it is gone), runs and relations pooled."""
    from ..cosim.network import lane_shapes
    from ..cosim.scenarios import config_inputs
    from ..study.availability import CELL_M
    from ..study.driver import read_meta
    from .cell_map import cells_figure

    if len(cells) == 0:
        return []
    sumocfg = {}  # scenario (stem) -> the .sumocfg its runs ran (the runs' own records)
    for run_id in cells["run_id"].unique():
        spec = (read_meta(out, run_id) or {}).get("spec", {})
        if spec.get("scenario"):
            sumocfg[Path(spec["scenario"]).stem] = spec["scenario"]
    paths = []
    for scenario, t in cells[cells["method"].astype(str) == method].groupby("scenario", observed=True):
        net = (config_inputs(sumocfg[scenario]).get("net-file") or [None])[0] if scenario in sumocfg else None
        lanes = lane_shapes(net) if net is not None and net.is_file() else []
        title = (
            f"{method} on {scenario}: availability per {CELL_M:g} m cell of the ego's position (runs, relations pooled)"
        )
        mine = pooled(t, ["cell_x_m", "cell_y_m"])
        paths.append(cells_figure(mine, lanes, CELL_M, title, out / f"availability_cells_{scenario}.png"))
    return paths


def _penetration_figure(summary: pd.DataFrame, method: str, path: Path) -> Path:
    t = summary[summary["method"].astype(str) == method]
    rels = _relations_in(t)
    fig, axes = plt.subplots(1, len(rels), figsize=(4.2 * len(rels), 3.6), squeeze=False, sharey=True)
    p = pooled(t, ["relation", "daylight", "weather", "penetration"])
    for ax, rel in zip(axes[0], rels):
        for (day, wx), g in p[p["relation"] == rel].groupby(["daylight", "weather"]):
            _solid_dashed(ax, g["penetration"], g, "in_view", f"{day}, {wx}")
        ax.set_title(f"{rel}")
        ax.set_xlabel("penetration (share of equipped vehicles)")
        ax.set_xlim(-0.02, 1.02)
    axes[0][0].set_ylabel("share of relation-instants")
    axes[0][-1].legend(fontsize=7, title="solid: cm-level fix; dashed: link in view", title_fontsize=7)
    return _save(fig, f"{method}: availability vs penetration ({CM_NOTE})", path)


def _solid_dashed(ax, x, g: pd.DataFrame, dashed: str, label: str) -> None:
    """The cm-level share (solid, labelled) and share ``dashed`` (same colour) over x."""
    line = ax.plot(x, g["cm_level"], "o-", label=label)[0]
    ax.plot(x, g[dashed], "--", color=line.get_color(), alpha=0.5, lw=1)
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)


def _save(fig, title: str, path: Path) -> Path:
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _gap_figure(gap: pd.DataFrame, method: str, path: Path) -> Path:
    t = gap[(gap["method"].astype(str) == method) & gap["relation"].astype(str).isin(["leader", "follower"])]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    p = pooled(t, ["relation", "daylight", "bin_lo", "bin_hi"])
    for ax, rel in zip(axes, ("leader", "follower")):
        for day, g in p[p["relation"] == rel].groupby("daylight"):
            _solid_dashed(ax, 0.5 * (g["bin_lo"] + g["bin_hi"]), g, "fix", str(day))
        ax.set_title(f"{rel} (SUMO's gap)")
        ax.set_xlabel("bumper-to-bumper gap [m]")
    axes[0].set_ylabel("share of relation-instants")
    axes[1].legend(fontsize=7, title="solid: cm-level fix; dashed: any fix", title_fontsize=7)
    return _save(fig, f"{method}: availability vs gap (all penetrations pooled)", path)


def _outage_figure(outages: pd.DataFrame, method: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4))
    t = outages[outages["method"].astype(str) == method] if len(outages) else outages
    if len(t) == 0:
        ax.text(0.5, 0.5, "no outages", ha="center", transform=ax.transAxes)
    for reason, g in t.groupby("reason") if len(t) else []:
        x, y = _cdf_steps(g["duration_s"].to_numpy())
        ax.step(x, y, where="post", label=f"{Reason(int(reason)).name} ({len(g)})")
    ax.set_xscale("log")
    ax.set_xlabel("outage duration [s] (runs of sampled instants without a cm-level fix)")
    ax.set_ylabel("CDF")
    ax.grid(alpha=0.3, which="both")
    if len(t):
        ax.legend(fontsize=7, title="reason at the outage's start (count)", title_fontsize=7)
    return _save(fig, f"{method}: cm-level outages, all relations and runs (censored ones included)", path)


def _cdf_steps(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The empirical CDF of ``values`` as the corners of a post-step line: the same line as one
    point per value (sorted, i / n), but one point per distinct value (outages last whole
    numbers of sampled instants: a few hundred distinct durations among a study's millions),
    after the first value's own point 1 / n."""
    u, counts = np.unique(values, return_counts=True)
    if u.size == 0:
        return u, u.astype(float)
    return np.r_[u[0], u], np.r_[1, np.cumsum(counts)] / values.size


def _map_figure(amap: pd.DataFrame, method: str, path: Path) -> Path:
    t = pooled(amap[amap["method"].astype(str) == method], ["dx_lo_m", "dy_lo_m"]) if len(amap) else amap
    if len(t) == 0:
        fig, ax = plt.subplots(figsize=(5, 6))
        ax.text(0.5, 0.5, "no relations", ha="center", transform=ax.transAxes)
        return _save(fig, f"{method}: availability over relative position", path)
    xs, ys = np.sort(t["dx_lo_m"].unique()), np.sort(t["dy_lo_m"].unique())
    grid = np.full((ys.size, xs.size), np.nan)
    grid[np.searchsorted(ys, t["dy_lo_m"]), np.searchsorted(xs, t["dx_lo_m"])] = t["cm_level"]
    fig, ax = plt.subplots(figsize=(5, 6))
    dx = float(np.diff(xs).min()) if xs.size > 1 else 2.0
    dy = float(np.diff(ys).min()) if ys.size > 1 else 5.0
    im = ax.imshow(
        grid,
        origin="lower",
        extent=(xs[0], xs[-1] + dx, ys[0], ys[-1] + dy),
        aspect="auto",
        vmin=0,
        vmax=1,
        cmap="viridis",
    )
    ax.plot([0], [0], "r^", ms=9, label="ego (heading up)")
    ax.set_xlabel("target centre, to the ego's right [m]")
    ax.set_ylabel("target centre, ahead of the ego [m]")
    ax.legend(fontsize=7, loc="lower right")
    fig.colorbar(im, ax=ax, label="share with a cm-level fix (blank: no relation there)")
    return _save(fig, f"{method}: availability over relative position (all runs pooled)", path)
