"""A study run's tables (docs/studies.md): availability shares per relation and method, versus
gap, relative bearing and relative position, per road class and per map cell, and the cm-level
outages.

:func:`run_tables` defines them on the long availability table (one row per relation-instant
and method, :func:`.availability.availability_table`). :func:`count_run_tables` counts the same
tables, row for row, without building it: only a method's fix, cm-level fix and reason differ
between its rows and another method's, so each table's groups are keyed once over the
relation-instants and counted per method with a weighted count (a 300 s MoST run has 8.5
million relation-instants and eight methods; the long table's 68 million rows, even a method at
a time, took most of a run's tables' time).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import availability as av

#: Bins of the availability map over the target's centre relative to the ego's [m] (x right,
#: y ahead): every relation at the receivers' default range of 50 m (a leader's centre lies up
#: to the range plus half the two lengths away: ~60 m behind a bus, 60.3 m measured on MoST),
#: in 5 m cells.
MAP_DX_BINS_M = tuple(range(-70, 71, 5))
MAP_DY_BINS_M = tuple(range(-70, 71, 5))
RUN_TABLES = ("summary", "gap", "bearing", "map", "road", "cells", "outages", "warnings", "control")
#: the run tables only some studies have (``study.warnings``; ``study.control``: the per-car
#: metrics of a controlled run, docs/control.md)
OPTIONAL_RUN_TABLES = ("warnings", "control")
#: each share table's group columns ("method" among them), beside :func:`.availability.versus`'
SHARE_GROUPS = {
    "summary": ["relation", "method", "weather", "daylight"],
    "map": ["relation", "method", "dx_lo_m", "dy_lo_m"],
    "road": ["relation", "method", "road_class"],
    "cells": ["relation", "method", "cell_x_m", "cell_y_m"],
}


def run_tables(av_table: pd.DataFrame, sample_s: float) -> dict[str, pd.DataFrame]:
    """The per-run tables of a study from the run's availability table (the definition;
    :func:`count_run_tables` gives the same from the relations and estimates)."""
    return {
        "summary": av.shares(av_table, SHARE_GROUPS["summary"]),
        "gap": av.versus(av_table, "gap_m", av.GAP_BINS_M),
        "bearing": av.versus(av_table, "bearing_deg", av.BEARING_BINS_DEG),
        "map": av.shares(_with_bins(av_table).dropna(subset=["dx_lo_m", "dy_lo_m"]), SHARE_GROUPS["map"]),
        "road": av.shares(av_table, SHARE_GROUPS["road"]),
        "cells": av.shares(av.with_cells(av_table), SHARE_GROUPS["cells"]),
        "outages": av.outages(av_table, sample_s),
    }


def count_run_tables(relations, estimates, methods: list[str], sample_s: float) -> dict[str, pd.DataFrame]:
    """:func:`run_tables` of the availability of ``relations`` and ``estimates`` (the estimates
    at the relations' instants, columns :data:`.availability.ESTIMATES_INPUTS`) for ``methods``,
    counted per relation-instant (:class:`.availability.RelationAvailability`)."""
    return count_tables(av.relation_availability(relations, estimates, methods), sample_s)


def count_tables(ra: av.RelationAvailability | None, sample_s: float) -> dict[str, pd.DataFrame]:
    """:func:`run_tables` of the availability ``ra`` (None: no relation-instants)."""
    if ra is None:  # the definition's empty tables
        return run_tables(pd.DataFrame({c: [] for c in av.AVAILABILITY_COLUMNS}), sample_s)
    frame = ra.frame
    every = np.arange(len(frame))
    columns = {c: frame[c].array for c in ("relation", "weather", "daylight", "road_class")}

    def versus(column: str, edges) -> pd.DataFrame:
        inside, lo, hi = av.bins_of(frame, column, edges)
        rows = np.flatnonzero(inside)
        binned = {c: v[rows] for c, v in columns.items()} | {"bin_lo": lo, "bin_hi": hi}
        return _method_shares(ra, binned, rows, av.versus_groups(frame))

    cell_x, cell_y = av.cells_of(frame)
    return {
        "summary": _method_shares(ra, columns, every, SHARE_GROUPS["summary"]),
        "gap": versus("gap_m", av.GAP_BINS_M),
        "bearing": versus("bearing_deg", av.BEARING_BINS_DEG),
        "map": _method_shares(ra, columns | _map_bins(frame), every, SHARE_GROUPS["map"]),
        "road": _method_shares(ra, columns, every, SHARE_GROUPS["road"]),
        "cells": _method_shares(ra, columns | {"cell_x_m": cell_x, "cell_y_m": cell_y}, every, SHARE_GROUPS["cells"]),
        "outages": _method_outages(ra, sample_s),
    }


def _with_bins(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with the lower edges of its relative position's map bins (NaN outside)."""
    return table.assign(**_map_bins(table))


def _map_bins(table) -> dict[str, np.ndarray]:
    """The lower edges of the map bins of each row's relative position (NaN outside)."""
    return {"dx_lo_m": _bin_lo(table["dx_m"], MAP_DX_BINS_M), "dy_lo_m": _bin_lo(table["dy_m"], MAP_DY_BINS_M)}


def _bin_lo(values, edges) -> np.ndarray:
    """Lower edge of each value's bin [lo, hi) over ``edges`` (NaN outside)."""
    edges = np.asarray(edges, float)
    i = np.searchsorted(edges, np.asarray(values, float), side="right") - 1
    return np.where((i >= 0) & (i < edges.size - 1), edges[np.clip(i, 0, edges.size - 1)], np.nan)


def _method_shares(ra: av.RelationAvailability, columns: dict, rows: np.ndarray, by: list[str]) -> pd.DataFrame:
    """:func:`.availability.shares` over ``by`` of the availability table, for the rows ``rows``
    of ``ra.frame`` with their group ``columns`` (the frame's, binned ones included, each one
    value per row of ``rows``): the groups of the other columns keyed once, each method's
    shares counted on them in one pass (:func:`.method_counts.flag_counts`); rows in the
    order of the whole key (the method's codes at its place in ``by``)."""
    from .method_counts import flag_counts

    pos = by.index("method")
    groups = av.GroupKey(columns, [c for c in by if c != "method"])
    g, rows = groups.positions(), groups.take(rows)
    order = [ra.methods.index(name) for name in ra.method_dtype.categories]  # the methods by code
    n_g, n_m = groups.groups.size, len(order)
    fix = flag_counts(g, rows, ra.fix, n_g)[order] / groups.n  # (method code, group)
    cm = flag_counts(g, rows, ra.cm_level, n_g)[order] / groups.n
    in_view = flag_counts(g, rows, ra.frame["in_view"].to_numpy(bool)[None, :], n_g)[0] / groups.n
    # the whole key: the groups' key split at the method's place, the method's code inserted
    below = int(np.prod(groups.sizes[pos:], dtype=np.int64))
    g, code = np.tile(groups.groups, n_m), np.repeat(np.arange(n_m), n_g)
    whole = ((g // below) * n_m + code) * below + g % below
    at = np.argsort(whole, kind="stable")
    g_at = np.tile(np.arange(n_g), n_m)[at]
    columns = groups.columns(groups.groups[g_at])
    out = {c: columns[c] for c in by[:pos]}
    out["method"] = pd.Categorical.from_codes(code[at], dtype=ra.method_dtype)
    out |= {c: columns[c] for c in by[pos + 1 :]}
    out["n"] = groups.n[g_at]
    out["in_view"] = in_view[g_at]
    out["fix"] = fix[code[at], g_at]
    out["cm_level"] = cm[code[at], g_at]
    return pd.DataFrame(out)


def _method_outages(ra: av.RelationAvailability, sample_s: float) -> pd.DataFrame:
    """:func:`.availability.outages` of the availability table: the spells of each relation
    found once, each method's runs without a cm-level fix within them; rows ordered by pair,
    relation, method and begin."""
    frame = ra.frame
    codes = [frame[k].cat.codes.to_numpy() for k in ("ego", "target", "relation")]
    spells = av.Spells(codes, frame["time_s"].to_numpy(), sample_s)
    parts = []
    for code, name in enumerate(ra.method_dtype.categories):
        m = ra.methods.index(name)
        rows, begin_s, n, censored = spells.outages(~ra.cm_level[m])
        parts.append((rows, np.full(rows.size, code), begin_s, n, ra.reason[m][rows], censored))
    rows, code, begin_s, n, reason, censored = (np.concatenate(p) for p in zip(*parts))
    if rows.size == 0:
        return pd.DataFrame({c: [] for c in av.OUTAGE_COLUMNS})
    at = np.lexsort([begin_s, code, *(c[rows] for c in codes[::-1])])
    out = frame.iloc[rows[at]][["ego", "target", "relation"]].reset_index(drop=True)
    out["method"] = pd.Categorical.from_codes(code[at], dtype=ra.method_dtype)
    out["begin_s"] = begin_s[at]
    out["duration_s"] = n[at] * sample_s
    out["reason"] = reason[at]
    out["censored"] = censored[at]
    return out[list(av.OUTAGE_COLUMNS)]
