"""Summary, episodes and figures of a SUMO run (``vvlp-sumo run`` writes them; ``vvlp-sumo report
DIR`` regenerates them from the run's parquet parts). Schema: docs/schema.md."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..metrics import CM_LEVEL_M  # noqa: E402
from ..reasons import Reason  # noqa: E402
from ..recorder import read_run  # noqa: E402

PAIR_KEYS = ["ego", "target", "ego_face", "target_face", "method"]


def method_summary(est: pd.DataFrame) -> pd.DataFrame:
    """Per method: pair-instants in view, availability, error quantiles, cm-level share."""
    ok = est.reason == Reason.OK
    g = est.assign(ok=ok, err=est.error_m.where(ok), max_err=est.max_error_m.where(ok)).groupby(
        "method", sort=False, observed=True
    )
    return pd.DataFrame(
        {
            "pair_instants": g.size(),
            "availability": g.ok.mean(),
            "median_error_m": g.err.median(),
            "p95_error_m": g.err.quantile(0.95),
            "median_max_error_m": g.max_err.median(),
            "cm_level_share": g.max_err.apply(
                lambda s: float((s.dropna() < CM_LEVEL_M).mean()) if s.notna().any() else np.nan
            ),
        }
    )


def episodes(est: pd.DataFrame, period_s: float) -> pd.DataFrame:
    """Continuous fix periods per (pair, method): begin/end, count, min/max error, and why each
    ended (the next row's reason, or LEFT_VIEW when the pair was no longer in view)."""
    if est.empty:
        return pd.DataFrame()
    d = est.sort_values(PAIR_KEYS + ["time_s"]).reset_index(drop=True)
    key = d.groupby(PAIR_KEYS, sort=False, observed=True).ngroup()
    ok = d.reason == Reason.OK
    new_key = key != key.shift()
    gap = (d.time_s - d.time_s.shift()) > 1.5 * period_s
    start = ok & (new_key | gap | ~ok.shift(fill_value=False))
    run_id = start.cumsum().where(ok)
    nxt_same = (key.shift(-1) == key) & ((d.time_s.shift(-1) - d.time_s) <= 1.5 * period_s)
    names = np.array(
        [Reason(i).name if i in Reason._value2member_map_ else str(i) for i in range(max(Reason) + 1)], dtype=object
    )
    nxt_reason = d.reason.shift(-1).fillna(0).astype(int).to_numpy()
    end_reason = np.where(nxt_same, names[np.clip(nxt_reason, 0, len(names) - 1)], "LEFT_VIEW")
    d = d.assign(run=run_id, end_reason=end_reason)
    g = d[ok].groupby("run")
    return pd.DataFrame(
        {
            **{k: g[k].first() for k in PAIR_KEYS},
            "begin_s": g.time_s.min(),
            "end_s": g.time_s.max(),
            "n_fixes": g.size(),
            "min_error_m": g.error_m.min(),
            "max_error_m": g.max_error_m.max(),
            "end_reason": g.end_reason.last(),
        }
    ).reset_index(drop=True)


def _finish(fig, ax, path: Path, paths: list[Path]) -> None:
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths.append(path)


def _figures(est: pd.DataFrame, out: Path) -> list[Path]:
    paths = []
    ok = est[est.reason == Reason.OK]
    if ok.empty:
        return paths
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for name, g in ok.groupby("method", sort=False, observed=True):
        e = g.max_error_m.dropna().to_numpy()
        if e.size:  # the CDF at 2001 quantiles (indistinguishable from all points, and fast)
            q = np.linspace(0.0, 1.0, min(e.size, 2001))
            ax.semilogx(np.quantile(e, q), q, label=name.replace("_", " "))
    ax.axvline(CM_LEVEL_M, color="orange", lw=1)
    ax.set(xlabel="paper's error: max over the following period [m]", ylabel="CDF", title="Error CDF per method")
    _finish(fig, ax, out / "error_cdf.png", paths)

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    bins = np.arange(0, np.ceil(ok.distance_m.max()) + 1, 1.0)
    for name, g in ok.groupby("method", sort=False, observed=True):
        med = g.groupby(pd.cut(g.distance_m, bins), observed=True).error_m.median()
        ax.semilogy([iv.mid for iv in med.index], med.to_numpy(), marker=".", label=name.replace("_", " "))
    ax.set(
        xlabel="distance to TX 1 [m]", ylabel="median error at the estimate instant [m]", title="Error versus distance"
    )
    _finish(fig, ax, out / "error_vs_distance.png", paths)

    counts = ok.groupby(["ego", "target", "ego_face", "target_face"], observed=True).size().sort_values(ascending=False)
    fig, axes = plt.subplots(
        min(3, len(counts)), 1, figsize=(8, 2.6 * min(3, len(counts))), constrained_layout=True, squeeze=False
    )
    for ax, pair in zip(axes[:, 0], counts.index[:3]):
        sel = est[
            (est.ego == pair[0]) & (est.target == pair[1]) & (est.ego_face == pair[2]) & (est.target_face == pair[3])
        ]
        for name, g in sel.groupby("method", sort=False, observed=True):  # every method of the run
            ax.semilogy(g.time_s, g.max_error_m, lw=0.8, label=name.replace("_", " "))
        ax.axhline(CM_LEVEL_M, color="orange", lw=1)
        ax.set(xlabel="t [s]", ylabel="error [m]", title=f"{pair[0]} ({pair[2]}) sees {pair[1]} ({pair[3]})")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    paths.append(out / "error_vs_time.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def write_report(out_dir: str | Path) -> tuple[str, list[Path]]:
    """Regenerate summary.md, episodes parquet and figures from a run folder."""
    run = read_run(out_dir)
    out, manifest = run.path, run.manifest
    est = run.table("estimates")
    period = 1.0 / run.config.timing.vlp_rate_hz
    paths = []
    if not est.empty:
        episodes(est, period).to_parquet(out / "episodes.parquet", index=False)
        paths.append(out / "episodes.parquet")
    summary = method_summary(est) if not est.empty else pd.DataFrame()
    cfg = run.config
    begin, end = manifest.get("begin_s", float("nan")), manifest.get("sim_time_s", float("nan"))
    wall = sum(manifest.get("wall_s", {}).values()) or float("nan")
    lines = [
        f"# vvlp-sumo run: {manifest.get('sumocfg', '?')}",
        "",
        f"status: {manifest.get('status')}; VLP from {begin:.1f} s to {end:.1f} s of SUMO time; "
        f"preset {cfg.preset}, {cfg.weather.condition} weather, "
        f"{cfg.daylight.condition.replace('_', ' ')}; seed {manifest.get('seed')}",
        "",
        f"mean face pairs in view per VLP instant {manifest.get('mean_pairs_per_instant', float('nan')):.1f}; "
        f"wall time {wall:.1f} s ({(end - begin) / wall:.2g} simulated s per wall s"
        f"{', last session' if manifest.get('resumed_unix_s') else ''})",
        "",
    ]
    if summary.empty:
        lines.append("No pair of equipped vehicles was in view.")
    else:
        lines += [
            "Per method (availability: share of pair-instants in view with a fix; errors of the fixes;",
            f"cm-level share: fixes whose max error over the following period is < {CM_LEVEL_M * 100:.0f} cm):",
            "",
            "```",
            summary.to_string(float_format="{:.3g}".format),
            "```",
        ]
    text = "\n".join(lines) + "\n"
    (out / "summary.md").write_text(text)
    paths.append(out / "summary.md")
    paths += _figures(est, out)
    return text, paths
