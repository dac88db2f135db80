"""A run's surrogate safety measures and collision warnings, from its tables.

The truth: each ``leader`` relation-instant of the relations table (SUMO's gap and speeds at
every SUMO step; docs/availability.md), measures as SUMO's SSM device (:mod:`.measures`).

Each method: the same instants, from the method's fix of the target's TX 1 in the ego's front
receiver frame (the estimates table's rows of the pair, ego face front, target face rear). The
fix's along-axis error e = y_est - y_true is the gap's error: gap = g + e (the ego is taken to
know where its receivers and the target's lights sit on the bumpers, so the warning's error is
the positioning error alone). The closing speed comes from two successive fixes one VLP period
T apart, as a user without a track would have to: dv - (e(t) - e(t - T)) / T (dv the true
closing speed, the truth's own part of the difference); a tracked method's is its track's
velocity (-vy_est_m_s, the estimates table). An instant without both fixes (reason OK) has no estimate-based
measures (no warning). A latency L: the measures at t are those of the fixes of t - L (L in
whole sampling steps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from ..errors import VvlpError
from ..reasons import Reason
from ..recorder import read_run
from ..schema import time_key
from . import episodes as ep
from .measures import MEASURES, all_measures

TRUTH = "truth"

#: the bins of the true gap at a threat's onset [m] of the per-distance counts (a leader within
#: the receivers' 50 m range)
GAP_BINS_M = (0.0, 10.0, 20.0, 30.0, 50.0)

#: the safety table's columns (docs/warnings.md)
SAFETY_COLUMNS = ("time_s", "ego", "target", "source", "gap_m", "closing_m_s", "ego_speed_m_s", *MEASURES)


def safety_table(
    relations: pd.DataFrame, estimates: pd.DataFrame, methods: list[str], period_s: float, latency_s: float = 0.0
) -> pd.DataFrame:
    """Rows of SAFETY_COLUMNS: every leader relation-instant once from the truth (source
    ``truth``) and once per method."""
    lead = relations[(relations["relation"].astype(str) == "leader") & np.isfinite(relations["gap_m"])]
    lead = pd.DataFrame(
        {
            "time_s": lead["time_s"].to_numpy(),
            "ego": lead["ego"].astype(str).to_numpy(),
            "target": lead["target"].astype(str).to_numpy(),
            "gap_m": lead["gap_m"].to_numpy(),
            "closing_m_s": (lead["ego_speed_m_s"] - lead["target_speed_m_s"]).to_numpy(),
            "ego_speed_m_s": lead["ego_speed_m_s"].to_numpy(),
        }
    )
    lead["key"] = time_key(lead["time_s"])
    frames = [_with_measures(lead, TRUTH)]
    est = _front_rear_errors(estimates, methods)
    shift = time_key(latency_s)
    for name in methods:
        e = est[est["method"] == name]
        now = lead.merge(
            e.rename(columns={"err": "now"})[["key", "ego", "target", "now", "vy"]],
            how="left",
            on=["key", "ego", "target"],
        )
        before = e.assign(key=e["key"] + time_key(period_s)).rename(columns={"err": "prev"})[
            ["key", "ego", "target", "prev"]
        ]
        both = now.merge(before, how="left", on=["key", "ego", "target"])
        mine = lead[["key", "ego", "target", "time_s"]].copy()
        mine["gap_m"] = both["gap_m"].to_numpy() + both["now"].to_numpy()
        differenced = both["closing_m_s"].to_numpy() - (both["now"] - both["prev"]).to_numpy() / period_s
        track = -both["vy"].to_numpy()  # a tracked method's own closing speed: its track's
        mine["closing_m_s"] = np.where(np.isfinite(track), track, differenced)
        mine["ego_speed_m_s"] = both["ego_speed_m_s"].to_numpy()
        if shift:  # the fixes of t - L serve the instant t
            mine = lead[["key", "ego", "target", "time_s"]].merge(
                mine.drop(columns="time_s").assign(key=mine["key"] + shift), how="left", on=["key", "ego", "target"]
            )
        frames.append(_with_measures(mine, name))
    return pd.concat(frames, ignore_index=True)[list(SAFETY_COLUMNS)]


def _front_rear_errors(estimates: pd.DataFrame, methods: list[str]) -> pd.DataFrame:
    """key, ego, target, method, err = y_est - y_true [m] (NaN without a fix) and a tracked
    method's along-axis track velocity vy [m/s] (NaN for the others) of the pairs seen front
    face to rear face."""
    if estimates.empty:
        return pd.DataFrame({"key": [], "ego": [], "target": [], "method": [], "err": [], "vy": []})
    e = estimates[(estimates["ego_face"].astype(str) == "front") & (estimates["target_face"].astype(str) == "rear")]
    e = e[e["method"].astype(str).isin(methods)]
    ok = e["reason"].to_numpy() == Reason.OK
    return pd.DataFrame(
        {
            "key": time_key(e["time_s"]),
            "ego": e["ego"].astype(str).to_numpy(),
            "target": e["target"].astype(str).to_numpy(),
            "method": e["method"].astype(str).to_numpy(),
            "err": np.where(ok, (e["y_est_m"] - e["y_true_m"]).to_numpy(), np.nan),
            "vy": np.where(ok, e["vy_est_m_s"].to_numpy(), np.nan) if "vy_est_m_s" in e else np.nan,
        }
    )


def _with_measures(frame: pd.DataFrame, source: str) -> pd.DataFrame:
    out = frame[["time_s", "ego", "target", "gap_m", "closing_m_s", "ego_speed_m_s"]].copy()
    out["source"] = source
    for name, values in all_measures(out["gap_m"], out["closing_m_s"], out["ego_speed_m_s"]).items():
        out[name] = values
    return out


def warning_tables(
    safety: pd.DataFrame, thresholds: list[ep.Threshold], step_s: float, early_s: float = ep.EARLY_S
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(episodes, summary): every episode of every source and threshold (the true ones with
    ``detected`` and ``lead_time_s`` per method, the estimate-based ones with ``false``), and
    per threshold x method the counts: true_episodes, detected, missed, false_warnings and the
    lead-time error's median, min and max [s] (:func:`by_distance`: the same per onset gap)."""
    all_eps, rows = [], []
    methods = [s for s in pd.unique(safety["source"]) if s != TRUTH]
    for thr in thresholds:
        eps = ep.episodes(safety, thr, step_s)
        true_eps = eps[eps["source"] == TRUTH]
        all_eps.append(true_eps.assign(threshold=thr.name, method=TRUTH, detected=np.nan, false=np.nan))
        for m in methods:
            truth, est = ep.compare(true_eps, eps[eps["source"] == m], early_s)
            all_eps.append(truth.assign(threshold=thr.name, method=m, false=np.nan))
            all_eps.append(est.assign(threshold=thr.name, method=m, detected=np.nan))
            lead = truth["lead_time_s"].dropna()
            rows.append(
                {
                    "threshold": thr.name,
                    "method": m,
                    "true_episodes": len(truth),
                    "detected": int(truth["detected"].sum()),
                    "missed": int((~truth["detected"].astype(bool)).sum()),
                    "false_warnings": int(est["false"].sum()),
                    "lead_time_median_s": float(lead.median()) if len(lead) else np.nan,
                    "lead_time_min_s": float(lead.min()) if len(lead) else np.nan,
                    "lead_time_max_s": float(lead.max()) if len(lead) else np.nan,
                }
            )
    episodes = pd.concat(all_eps, ignore_index=True) if all_eps else pd.DataFrame()
    return episodes, pd.DataFrame(rows)


def by_distance(episodes: pd.DataFrame, edges=GAP_BINS_M) -> pd.DataFrame:
    """Per threshold, method and bin [lo, hi) of the gap at the onset (``gap_lo_m``,
    ``gap_hi_m``; the true gap for true episodes, the method's for its false warnings):
    true_episodes, missed, false_warnings."""
    e = episodes[episodes["method"] != TRUTH]
    edges = np.asarray(edges, float)
    i = np.searchsorted(edges, e["onset_gap_m"].to_numpy(float), side="right") - 1
    inside = (i >= 0) & (i < edges.size - 1)
    e = e[inside].assign(gap_lo_m=edges[i[inside]], gap_hi_m=edges[i[inside] + 1])
    true_eps = e[e["source"] == TRUTH]
    false_eps = e[(e["source"] != TRUTH) & e["false"].eq(True)]  # (NaN on the true episodes' rows)
    keys = ["threshold", "method", "gap_lo_m", "gap_hi_m"]
    counts = true_eps.groupby(keys).agg(true_episodes=("detected", "size"), detected=("detected", "sum"))
    counts["missed"] = counts["true_episodes"] - counts["detected"]
    false = false_eps.groupby(keys).size().rename("false_warnings")
    out = counts.drop(columns="detected").join(false, how="outer").fillna(0).astype(int)
    return out.reset_index()


def run_warnings(
    out_dir: str | Path, thresholds: list[ep.Threshold], latency_s: float = 0.0
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(safety, episodes, summary) of a run folder; one-line errors for a run without a
    relations table or without fixes."""
    out = Path(out_dir)
    data = read_run(out)
    relations = data.table("relations")
    if relations.empty or "ego_speed_m_s" not in relations:
        raise VvlpError(
            f"{out}: no relations table with speeds, where the warnings' truth comes from (run with --warnings)"
        )
    if not (latency_s >= 0 and np.isfinite(latency_s)):
        raise VvlpError(f"--latency {latency_s:g}: expected a non-negative number of seconds")
    man = data.manifest
    if data.config.measure.fidelity == "bound":
        raise VvlpError(f"{out}: a bound-fidelity run has no fixes to warn from; run with --fidelity analytic")
    step_s = float(man["step_length_s"])
    latency_s = round(latency_s / step_s) * step_s  # whole sampling steps
    columns = ["time_s", "ego", "target", "ego_face", "target_face", "method", "y_est_m", "y_true_m", "reason"]
    parts = sorted((out / "estimates").glob("part-*.parquet"))
    if parts and "vy_est_m_s" in pq.read_schema(parts[0]).names:  # (runs of older versions lack it)
        columns.append("vy_est_m_s")
    estimates = data.table("estimates", columns)
    safety = safety_table(relations, estimates, list(man["methods"]), data.config.timing.period_s(), latency_s)
    episodes, summary = warning_tables(safety, thresholds, step_s)
    return safety, episodes, summary


def write_warning_tables(out_dir: str | Path, safety: pd.DataFrame, episodes: pd.DataFrame, summary: pd.DataFrame):
    """safety.parquet, warning_episodes.parquet, warnings.parquet and warnings_distance.parquet
    (:func:`by_distance`) in the run folder; returns their paths."""
    out = Path(out_dir)
    paths = []
    tables = (("safety", safety), ("warning_episodes", episodes), ("warnings", summary))
    for name, frame in (*tables, ("warnings_distance", by_distance(episodes))):
        path = out / f"{name}.parquet"
        frame.to_parquet(path, index=False)
        paths.append(path)
    return paths
