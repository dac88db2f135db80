"""Availability of VLP across a fleet, from a run's ``relations`` and ``estimates`` tables
(docs/availability.md).

A run with ``--availability`` samples, at every SUMO step's last VLP instant, each vehicle's
relations (:mod:`vvlp_sumo.relations`: SUMO leader, follower, adjacent-lane neighbours, oncoming
vehicles) with why a pair has no link in view. Joined with the estimates of those instants,
each relation-instant and method gets:

``in_view``
    a link of the pair is in view (some face pair of the two has a row in estimates);
``fix``
    the method has a fix (reason OK) for some face pair of the two;
``cm_level``
    the survey's cm-level criterion (Section II-B: the error's mean plus one standard
    deviation below 10 cm) on the prediction: a fix whose predicted std ``sqrt_crlb_m`` plus
    predicted mobility-induced error ``mobility_error_m`` is below :data:`CM_LEVEL_M`;
``reason``
    0 with a cm-level fix, else why not: the pair's link reason when it is not in view
    (NOT_EQUIPPED, LIGHTS_OFF, OUT_OF_FOV, OCCLUDED, ...), else the method's reason, or
    NOT_CM_LEVEL for a fix that misses the criterion.

Shares are over relation-instants: for the leader (at most one per ego) the share of the
time an ego has a leader in range; for adjacent and oncoming vehicles the share of
(ego, neighbour) instants.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics import CM_LEVEL_M  # the survey's cm-level: mean + std of the error < 10 cm
from ..reasons import Reason

#: Bins of the availability-versus-gap table [m] (the receivers' default range is 50 m); the
#: first, (-10, 0], holds leaders overlapping their follower (SUMO's negative gaps on junctions
#: and in the sub-lane model; 10 m: the longest vehicles' length).
GAP_BINS_M = (-10, 0, 5, 10, 15, 20, 30, 40, 50)
#: Bins of the availability-versus-relative-bearing table [deg] (the target's centre seen from
#: the ego's, 0 = straight ahead, positive to the right).
BEARING_BINS_DEG = (-180, -135, -90, -60, -30, -10, 10, 30, 60, 90, 135, 180)

AVAILABILITY_COLUMNS = (
    "time_s",
    "ego",
    "target",
    "relation",
    "method",
    "gap_m",
    "dx_m",
    "dy_m",
    "distance_m",
    "in_view",
    "fix",
    "cm_level",
    "reason",
    "weather",
    "daylight",
    "road_class",
    "ego_x_m",
    "ego_y_m",
)
#: Side of the map cells [m] of :func:`per_cell` (ours: a city block; MoST's 10 km x 6.4 km are
#: ~6 400 cells, a few hundred of them with traffic).
CELL_M = 100.0


def _time_key(t_s: pd.Series) -> np.ndarray:
    """Instants as integer microseconds (the join key of the two tables' float times)."""
    return np.rint(np.asarray(t_s, float) * 1e6).astype(np.int64)


def availability_table(relations: pd.DataFrame, estimates: pd.DataFrame, methods: list[str]) -> pd.DataFrame:
    """One row per relation-instant and method (columns :data:`AVAILABILITY_COLUMNS`).

    ``estimates`` needs ``time_s, ego, target, method, reason, sqrt_crlb_m,
    mobility_error_m``; instants after its last one are left out (an interrupted run)."""
    if len(relations) == 0:
        return pd.DataFrame({c: [] for c in AVAILABILITY_COLUMNS})
    rel = relations.copy()
    rel["ego"], rel["target"] = rel["ego"].astype(str), rel["target"].astype(str)
    rel["key_t"] = _time_key(rel["time_s"])
    per_pair = _fixes_per_pair(estimates)
    if len(estimates):
        rel = rel[rel["key_t"] <= _time_key(estimates["time_s"]).max()]
    out = []
    for method in methods:
        fx = per_pair[per_pair["method"] == method].drop(columns="method")
        m = rel.merge(fx, on=["key_t", "ego", "target"], how="left")
        in_view = (m["link_reason"] == Reason.OK).to_numpy()
        missing = m["fix"].isna().to_numpy()
        if (in_view & missing).any():  # every pair in view has estimates rows: a bookkeeping bug
            raise AssertionError(f"{int((in_view & missing).sum())} relation-instants in view without estimates")
        fix = in_view & m["fix"].fillna(False).to_numpy(bool)
        cm = in_view & m["cm_level"].fillna(False).to_numpy(bool)
        method_reason = m["fix_reason"].fillna(Reason.OK).to_numpy()
        reason = np.where(in_view, np.where(cm, Reason.OK, method_reason), m["link_reason"].to_numpy())
        out.append(
            pd.DataFrame(
                {
                    "time_s": m["time_s"].to_numpy(),
                    "ego": m["ego"].to_numpy(),
                    "target": m["target"].to_numpy(),
                    "relation": m["relation"].astype(str).to_numpy(),
                    "method": method,
                    "gap_m": m["gap_m"].to_numpy(),
                    "dx_m": m["dx_m"].to_numpy(),
                    "dy_m": m["dy_m"].to_numpy(),
                    "distance_m": m["distance_m"].to_numpy(),
                    "in_view": in_view,
                    "fix": fix,
                    "cm_level": cm,
                    "reason": reason.astype(np.int8),
                    "weather": m["weather"].astype(str).to_numpy(),
                    "daylight": m["daylight"].astype(str).to_numpy(),
                    "road_class": m["road_class"].astype(str).to_numpy(),
                    "ego_x_m": m["ego_x_m"].to_numpy(),
                    "ego_y_m": m["ego_y_m"].to_numpy(),
                }
            )
        )
    table = pd.concat(out, ignore_index=True)
    for col in ("ego", "target", "relation", "method", "weather", "daylight", "road_class"):
        table[col] = table[col].astype("category")
    return table[list(AVAILABILITY_COLUMNS)]


def _fixes_per_pair(estimates: pd.DataFrame) -> pd.DataFrame:
    """Per (instant, ego, target, method) over the pair's face pairs: whether some has a fix,
    a cm-level one, and the smallest reason of those without a fix."""
    cols = ["key_t", "ego", "target", "method", "fix", "cm_level", "fix_reason"]
    if len(estimates) == 0:
        dtypes = (np.int64, object, object, object, bool, bool, np.int8)
        return pd.DataFrame({c: np.zeros(0, d) for c, d in zip(cols, dtypes)})
    est = pd.DataFrame(
        {
            "key_t": _time_key(estimates["time_s"]),
            "ego": estimates["ego"].astype(str).to_numpy(),
            "target": estimates["target"].astype(str).to_numpy(),
            "method": estimates["method"].astype(str).to_numpy(),
        }
    )
    ok = (estimates["reason"] == Reason.OK).to_numpy()
    predicted = (estimates["sqrt_crlb_m"] + estimates["mobility_error_m"]).to_numpy()
    with np.errstate(invalid="ignore"):
        est["fix"] = ok
        est["cm_level"] = ok & (predicted < CM_LEVEL_M)
    # a fix that misses the criterion: NOT_CM_LEVEL
    est["fix_reason"] = np.where(ok, Reason.NOT_CM_LEVEL, estimates["reason"].to_numpy()).astype(np.int8)
    g = est.groupby(["key_t", "ego", "target", "method"], sort=False)
    agg = g.agg(fix=("fix", "any"), cm_level=("cm_level", "any"), fix_reason=("fix_reason", "min")).reset_index()
    agg.loc[agg["fix"], "fix_reason"] = Reason.NOT_CM_LEVEL
    return agg[cols]


def shares(av: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Shares of relation-instants with a link in view, a fix and a cm-level fix, grouped by
    ``by`` (with the number of relation-instants ``n``)."""
    g = av.groupby(by, observed=True, sort=True)
    out = g.agg(n=("in_view", "size"), in_view=("in_view", "mean"), fix=("fix", "mean"), cm_level=("cm_level", "mean"))
    return out.reset_index()


def fleet_summary(av: pd.DataFrame, conditions: bool = False) -> pd.DataFrame:
    """Per relation and method over the whole fleet (:func:`shares`); with ``conditions`` also
    per weather and daylight (a run whose conditions change over time)."""
    return shares(av, ["relation", "method"] + (["weather", "daylight"] if conditions else []))


def per_ego(av: pd.DataFrame) -> pd.DataFrame:
    """Per ego vehicle, relation and method (:func:`shares`)."""
    return shares(av, ["ego", "relation", "method"])


def per_road_class(av: pd.DataFrame) -> pd.DataFrame:
    """Per relation, method and road class of the ego's edge (:mod:`vvlp_sumo.cosim.network`:
    junction, roundabout, tunnel, bridge, motorway ... residential) (:func:`shares`)."""
    return shares(av, ["relation", "method", "road_class"])


def per_cell(av: pd.DataFrame, cell_m: float = CELL_M) -> pd.DataFrame:
    """Per relation, method and square map cell of the ego's centre (``cell_x_m``, ``cell_y_m``:
    the cell's lower-left corner in the network frame, ``cell_m`` a side) (:func:`shares`)."""
    cells = av.assign(
        cell_x_m=np.floor(av["ego_x_m"].to_numpy(float) / cell_m) * cell_m,
        cell_y_m=np.floor(av["ego_y_m"].to_numpy(float) / cell_m) * cell_m,
    )
    return shares(cells, ["relation", "method", "cell_x_m", "cell_y_m"])


def versus(av: pd.DataFrame, column: str, edges) -> pd.DataFrame:
    """:func:`shares` per relation, method and bin (lo, hi] (``bin_lo``, ``bin_hi``) of ``column``
    (``gap_m`` with :data:`GAP_BINS_M`, ``bearing_deg`` with :data:`BEARING_BINS_DEG`: the
    target's centre seen from the ego's, 0 ahead, positive right), and per weather and daylight
    where the table has them; rows outside the bins (no gap: not a leader or follower) are left
    out."""
    values = np.degrees(np.arctan2(av["dx_m"], av["dy_m"])) if column == "bearing_deg" else av[column]
    edges = np.asarray(edges, float)
    i = np.searchsorted(edges, np.asarray(values, float), side="left") - 1
    i = np.where(np.asarray(values) == edges[0], 0, i)  # the first bin includes its lower edge
    inside = (i >= 0) & (i < edges.size - 1)
    binned = av[inside].assign(bin_lo=edges[i[inside]], bin_hi=edges[i[inside] + 1])
    conditions = [c for c in ("weather", "daylight") if c in av.columns]
    return shares(binned, ["relation", "method", *conditions, "bin_lo", "bin_hi"])


def outages(av: pd.DataFrame, sample_s: float) -> pd.DataFrame:
    """Outages of the cm-level fix: per (ego, target, relation, method), each maximal run of
    consecutive sampled instants (``sample_s`` apart) without a cm-level fix while the relation
    lasts. Columns: ego, target, relation, method, begin_s, duration_s (instants x
    ``sample_s``), reason (the first instant's), censored (the run touches the relation's
    first or last instant, so the outage may be longer)."""
    cols = ["ego", "target", "relation", "method", "begin_s", "duration_s", "reason", "censored"]
    if len(av) == 0:
        return pd.DataFrame({c: [] for c in cols})
    keys = ["ego", "target", "relation", "method"]
    d = av.sort_values(keys + ["time_s"]).reset_index(drop=True)
    t = d["time_s"].to_numpy()
    same = np.ones(len(d), bool)
    for k in keys:
        codes = d[k].cat.codes.to_numpy() if hasattr(d[k], "cat") else pd.factorize(d[k])[0]
        same[1:] &= codes[1:] == codes[:-1]
    same[0] = False
    contiguous = same.copy()
    contiguous[1:] &= np.abs(t[1:] - t[:-1] - sample_s) < 1e-6
    spell = np.cumsum(~contiguous)  # one id per uninterrupted stretch of a relation
    down = ~d["cm_level"].to_numpy(bool)
    start = down & ~(np.r_[False, down[:-1]] & contiguous)
    run_id = np.cumsum(start)
    sel = np.flatnonzero(down)
    if sel.size == 0:
        return pd.DataFrame({c: [] for c in cols})
    g = pd.DataFrame({"run": run_id[sel], "row": sel, "spell": spell[sel]}).groupby("run")
    first, last, n = g["row"].min().to_numpy(), g["row"].max().to_numpy(), g["row"].size().to_numpy()
    spell_first = pd.Series(np.arange(len(d))).groupby(spell).transform("min").to_numpy()
    spell_last = pd.Series(np.arange(len(d))).groupby(spell).transform("max").to_numpy()
    out = d.loc[first, keys].reset_index(drop=True)
    out["begin_s"] = t[first]
    out["duration_s"] = n * sample_s
    out["reason"] = d["reason"].to_numpy()[first]
    out["censored"] = (first == spell_first[first]) | (last == spell_last[last])
    return out[cols]


def _sampled_estimates(run_dir: Path, relations: pd.DataFrame) -> pd.DataFrame:
    """The estimates rows at the relations' sampled instants, read part by part (memory: one
    part plus the sampled rows, a tenth of the table at 100 Hz and 0.1 s steps)."""
    from ..recorder import concat_frames

    cols = ["time_s", "ego", "target", "method", "reason", "sqrt_crlb_m", "mobility_error_m"]
    sampled = np.unique(_time_key(relations["time_s"])) if len(relations) else np.zeros(0, np.int64)
    frames = []
    for part in sorted((run_dir / "estimates").glob("part-*.parquet")):
        frame = pd.read_parquet(part, columns=cols)
        frames.append(frame[np.isin(_time_key(frame["time_s"]), sampled)])
    frames = [f for f in frames if len(f)]
    return concat_frames(frames) if frames else pd.DataFrame({c: [] for c in cols})


def run_availability(run_dir) -> tuple[pd.DataFrame, float]:
    """The availability table of a run folder written with ``--availability``, and its sampling
    interval [s] (the SUMO step)."""
    from ..recorder import read_run

    data = read_run(run_dir)
    relations = data.table("relations")
    if len(relations) == 0 and not data.manifest.get("availability"):
        from ..errors import VvlpError

        raise VvlpError(f"{run_dir}: no relations table (run with --availability)")
    sample_s = float(data.manifest["step_length_s"])
    est = _sampled_estimates(data.path, relations)
    return availability_table(relations, est, list(data.manifest["methods"])), sample_s
