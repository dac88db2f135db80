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
from .measures import MEASURES, all_measures, box_measures

TRUTH = "truth"

#: the relations ahead of the ego whose targets its front receivers warn about: its leader, and
#: crossing, oncoming and adjacent-lane (merging) targets whose centre is ahead of the ego's
WARNED_RELATIONS = ("leader", "crossing", "oncoming", "adjacent")

#: the bins of the gap at a threat's onset [m] of the per-distance counts (a target within the
#: receivers' 50 m range)
GAP_BINS_M = (0.0, 10.0, 20.0, 30.0, 50.0)

#: the safety table's columns (docs/warnings.md)
SAFETY_COLUMNS = (
    "time_s",
    "ego",
    "target",
    "relation",
    "source",
    "gap_m",
    "closing_m_s",
    "ego_speed_m_s",
    *MEASURES,
    "weather",
    "daylight",
)
#: the relations columns of the motion of a target that is not the leader
_MOTION = ("dx_m", "dy_m", "heading_rad", "ego_length_m", "ego_width_m", "target_length_m", "target_width_m")


def safety_table(
    relations: pd.DataFrame, estimates: pd.DataFrame, methods: list[str], period_s: float, latency_s: float = 0.0
) -> pd.DataFrame:
    """Rows of SAFETY_COLUMNS: every relation-instant of WARNED_RELATIONS once from the truth
    (source ``truth``) and once per method (a leader's measures from SUMO's gap and speeds, as
    SSM's; the others' from the two footprints' relative motion, :func:`.measures.box_measures`)."""
    base = _relation_instants(relations)
    frames = [_with_measures(base, TRUTH)]
    est = _fix_errors(estimates, methods)
    shift = time_key(latency_s)
    keys = ["key", "ego", "target", "target_face"]
    for name in methods:
        e = est[est["method"] == name]
        now = base.merge(e[[*keys, "ex", "ey", "vx", "vy"]], how="left", on=keys)
        before = e.assign(key=e["key"] + time_key(period_s)).rename(columns={"ex": "ex0", "ey": "ey0"})
        both = now.merge(before[[*keys, "ex0", "ey0"]], how="left", on=keys)
        # the fix's position error moves the target; its velocity: the track's (a tracked
        # method) or the truth's plus the change of the error over one period (successive fixes)
        tracked = np.isfinite(both["vy"].to_numpy())
        mine = base.copy()
        mine["gap_m"] = base["gap_m"] + both["ey"].to_numpy()
        mine["dx_m"], mine["dy_m"] = base["dx_m"] + both["ex"].to_numpy(), base["dy_m"] + both["ey"].to_numpy()
        for axis, err in (("vx_m_s", "ex"), ("vy_m_s", "ey")):
            differenced = base[axis].to_numpy() + (both[err] - both[err + "0"]).to_numpy() / period_s
            mine[axis] = np.where(tracked, both[axis[:2]].to_numpy(), differenced)
        mine["closing_m_s"] = -mine["vy_m_s"]  # a leader in line: the along-axis closing speed
        if shift:  # the fixes of t - L serve the instant t
            late = mine.drop(columns="time_s").assign(key=mine["key"] + shift)
            mine = base[[*keys, "time_s"]].merge(late, how="left", on=keys)
        frames.append(_with_measures(mine, name))
    return pd.concat(frames, ignore_index=True)[list(SAFETY_COLUMNS)]


def _relation_instants(relations: pd.DataFrame) -> pd.DataFrame:
    """The warned relation-instants with the truth's motion: key, time_s, ego, target,
    relation, target_face (the target's face toward the ego: 1 rear, 0 front), gap_m and
    closing_m_s (leaders), the target's centre dx_m, dy_m and velocity vx_m_s, vy_m_s in the
    ego's frame, heading and sizes, weather and daylight. Runs of older versions lack the
    motion of the others: their leaders only."""
    rel = relations["relation"].astype(str).to_numpy()
    leader = (rel == "leader") & np.isfinite(relations["gap_m"].to_numpy())
    keep = leader.copy()
    if all(c in relations for c in _MOTION):
        keep |= np.isin(rel, WARNED_RELATIONS[1:]) & (relations["dy_m"].to_numpy() > 0)
    r = relations[keep]
    base = pd.DataFrame(
        {
            "time_s": r["time_s"].to_numpy(),
            "ego": r["ego"].astype(str).to_numpy(),
            "target": r["target"].astype(str).to_numpy(),
            "relation": rel[keep],
            "gap_m": np.where(leader[keep], r["gap_m"].to_numpy(), np.nan),
            "ego_speed_m_s": r["ego_speed_m_s"].to_numpy(),
        }
    )
    for c in _MOTION:
        base[c] = r[c].to_numpy() if c in r else np.nan
    h, v_target = base["heading_rad"].to_numpy(), r["target_speed_m_s"].to_numpy()
    base["vx_m_s"] = v_target * np.sin(h)
    base["vy_m_s"] = v_target * np.cos(h) - base["ego_speed_m_s"].to_numpy()
    # a leader is in line: SUMO's speeds along the lanes (SSM's closing speed)
    base.loc[leader[keep], "vy_m_s"] = (r["target_speed_m_s"] - r["ego_speed_m_s"]).to_numpy()[leader[keep]]
    base["closing_m_s"] = -base["vy_m_s"]
    ahead_of_target = -(base["dx_m"] * np.sin(h) + base["dy_m"] * np.cos(h)) > 0  # the ego, seen from the target
    base["target_face"] = np.where(leader[keep] | ~ahead_of_target.to_numpy(), 1, 0)
    for c in ("weather", "daylight"):
        base[c] = r[c].astype(str).to_numpy() if c in r else ""
    base["key"] = time_key(base["time_s"])
    return base


def _fix_errors(estimates: pd.DataFrame, methods: list[str]) -> pd.DataFrame:
    """key, ego, target, target_face (0 front, 1 rear), method, the fix's error ex, ey =
    est - true of the target's TX 1 in the ego's front receiver frame [m] (NaN without a fix)
    and a tracked method's track velocity vx, vy [m/s] (NaN for the others)."""
    columns = ("key", "ego", "target", "target_face", "method", "ex", "ey", "vx", "vy")
    if estimates.empty:
        return pd.DataFrame({c: [] for c in columns})
    e = estimates[(estimates["ego_face"].astype(str) == "front") & estimates["method"].astype(str).isin(methods)]
    ok = e["reason"].to_numpy() == Reason.OK
    track = lambda c: np.where(ok, e[c].to_numpy(), np.nan) if c in e else np.full(len(e), np.nan)
    return pd.DataFrame(
        {
            "key": time_key(e["time_s"]),
            "ego": e["ego"].astype(str).to_numpy(),
            "target": e["target"].astype(str).to_numpy(),
            "target_face": (e["target_face"].astype(str) == "rear").to_numpy().astype(np.int64),
            "method": e["method"].astype(str).to_numpy(),
            "ex": np.where(ok, (e["x_est_m"] - e["x_true_m"]).to_numpy(), np.nan) if "x_est_m" in e else 0.0,
            "ey": np.where(ok, (e["y_est_m"] - e["y_true_m"]).to_numpy(), np.nan),
            "vx": track("vx_est_m_s"),
            "vy": track("vy_est_m_s"),
        }
    )


def _with_measures(frame: pd.DataFrame, source: str) -> pd.DataFrame:
    """The frame's rows with source and measures: a leader's from its gap and closing speed, the
    others' from their motion."""
    out = frame[["time_s", "ego", "target", "relation", "gap_m", "closing_m_s", "ego_speed_m_s", "weather", "daylight"]]
    out = out.assign(source=source)
    leader = (frame["relation"] == "leader").to_numpy()
    values = {m: np.full(len(frame), np.nan) for m in MEASURES}
    for name, v in all_measures(out["gap_m"][leader], out["closing_m_s"][leader], out["ego_speed_m_s"][leader]).items():
        values[name][leader] = v
    other = ~leader
    if other.any():
        f = frame[other]
        box = box_measures(
            f[["dx_m", "dy_m"]].to_numpy(),
            f[["vx_m_s", "vy_m_s"]].to_numpy(),
            f["heading_rad"].to_numpy(),
            f[["ego_length_m", "ego_width_m"]].to_numpy(),
            f[["target_length_m", "target_width_m"]].to_numpy(),
        )
        for name in MEASURES:
            values[name][other] = box[name]
        out.loc[other, "gap_m"], out.loc[other, "closing_m_s"] = box["gap_m"], box["closing_m_s"]
    return out.assign(**values)


def warning_tables(
    safety: pd.DataFrame, thresholds: list[ep.Threshold], step_s: float, early_s: float = ep.EARLY_S
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(episodes, summary): every episode of every source and threshold (the true ones with
    ``detected`` and ``lead_time_s`` per method, the estimate-based ones with ``false``), and
    per threshold x method x relation (of the run's relation-instants; an episode's relation
    is the one at its onset) the counts of :func:`counts` (:func:`by_distance`,
    :func:`by_condition`: the same per onset gap and per condition)."""
    all_eps = []
    methods = [s for s in pd.unique(safety["source"]) if s != TRUTH]
    for thr in thresholds:
        eps = ep.episodes(safety, thr, step_s)
        true_eps = eps[eps["source"] == TRUTH]
        all_eps.append(true_eps.assign(threshold=thr.name, method=TRUTH, detected=np.nan, false=np.nan))
        for m in methods:
            truth, est = ep.compare(true_eps, eps[eps["source"] == m], early_s)
            all_eps.append(truth.assign(threshold=thr.name, method=m, false=np.nan))
            all_eps.append(est.assign(threshold=thr.name, method=m, detected=np.nan))
    episodes = pd.concat(all_eps, ignore_index=True) if all_eps else pd.DataFrame()
    relations = [r for r in WARNED_RELATIONS if (safety["relation"] == r).any()]
    every = pd.MultiIndex.from_product([[t.name for t in thresholds], methods, relations], names=SUMMARY_KEYS)
    summary = counts(episodes, list(SUMMARY_KEYS)).set_index(list(SUMMARY_KEYS)).reindex(every)
    summary[list(COUNTS)] = summary[list(COUNTS)].fillna(0).astype(int)
    return episodes, summary.reset_index()


#: the summary's keys and counts (docs/warnings.md)
SUMMARY_KEYS = ("threshold", "method", "relation")
COUNTS = ("true_episodes", "detected", "missed", "false_warnings")


def counts(episodes: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """Per ``keys`` (columns of the episodes) where some episode is: true_episodes, detected,
    missed, false_warnings and the lead-time error's median, min and max [s] of the detected."""
    e = episodes[episodes["method"] != TRUTH] if len(episodes) else pd.DataFrame(columns=[*keys, "source"])
    true_eps = e[e["source"] == TRUTH]
    false_eps = e[(e["source"] != TRUTH) & e.get("false", pd.Series(dtype=object)).eq(True)]
    g = true_eps.groupby(keys)
    out = g.agg(true_episodes=("source", "size"), detected=("detected", "sum"))
    lead = g["lead_time_s"].agg(["median", "min", "max"]) if len(true_eps) else pd.DataFrame()
    out = out.join(false_eps.groupby(keys).size().rename("false_warnings"), how="outer")
    found = ["true_episodes", "detected", "false_warnings"]
    out[found] = out[found].fillna(0).astype(int)
    out["missed"] = out["true_episodes"] - out["detected"]
    for stat in ("median", "min", "max"):
        out[f"lead_time_{stat}_s"] = lead[stat].reindex(out.index) if len(lead) else np.nan
    return out[[*COUNTS, "lead_time_median_s", "lead_time_min_s", "lead_time_max_s"]].reset_index()


def by_distance(episodes: pd.DataFrame, edges=GAP_BINS_M) -> pd.DataFrame:
    """:func:`counts` per threshold, method, relation and bin [lo, hi) of the gap at the onset
    (``gap_lo_m``, ``gap_hi_m``; the true gap for true episodes, the method's for its false
    warnings)."""
    e = episodes[episodes["method"] != TRUTH]
    edges = np.asarray(edges, float)
    i = np.searchsorted(edges, e["onset_gap_m"].to_numpy(float), side="right") - 1
    inside = (i >= 0) & (i < edges.size - 1)
    e = e[inside].assign(gap_lo_m=edges[i[inside]], gap_hi_m=edges[i[inside] + 1])
    return counts(e, [*SUMMARY_KEYS, "gap_lo_m", "gap_hi_m"])


def by_condition(episodes: pd.DataFrame) -> pd.DataFrame:
    """:func:`counts` per threshold, method, relation, daylight and weather at the onset (a run
    with a schedule of conditions)."""
    return counts(episodes, [*SUMMARY_KEYS, "daylight", "weather"])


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
    columns = ["time_s", "ego", "target", "ego_face", "target_face", "method", "reason"]
    columns += ["x_est_m", "y_est_m", "x_true_m", "y_true_m"]
    parts = sorted((out / "estimates").glob("part-*.parquet"))
    if parts and "vy_est_m_s" in pq.read_schema(parts[0]).names:  # (runs of older versions lack it)
        columns += ["vx_est_m_s", "vy_est_m_s"]
    estimates = data.table("estimates", columns)
    safety = safety_table(relations, estimates, list(man["methods"]), data.config.timing.period_s(), latency_s)
    episodes, summary = warning_tables(safety, thresholds, step_s)
    return safety, episodes, summary


def write_warning_tables(out_dir: str | Path, safety: pd.DataFrame, episodes: pd.DataFrame, summary: pd.DataFrame):
    """safety.parquet, warning_episodes.parquet, warnings.parquet, warnings_distance.parquet
    (:func:`by_distance`) and warnings_condition.parquet (:func:`by_condition`) in the run
    folder; returns their paths."""
    out = Path(out_dir)
    paths = []
    tables = (("safety", safety), ("warning_episodes", episodes), ("warnings", summary))
    derived = (("warnings_distance", by_distance(episodes)), ("warnings_condition", by_condition(episodes)))
    for name, frame in (*tables, *derived):
        path = out / f"{name}.parquet"
        frame.to_parquet(path, index=False)
        paths.append(path)
    return paths
