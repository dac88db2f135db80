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

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics import CM_LEVEL_M  # the survey's cm-level: mean + std of the error < 10 cm
from ..reasons import Reason
from ..recorder import categorical_codes, concat_blocks, concat_frames
from ..schema import Block, fixed_dtype, time_key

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
#: The estimates columns the availability is made of (:func:`availability_table`)
ESTIMATES_INPUTS = ("time_s", "ego", "target", "method", "reason", "sqrt_crlb_m", "mobility_error_m")
#: Side of the map cells [m] of :func:`per_cell` (ours: a city block; MoST's 10 km x 6.4 km are
#: ~6 400 cells, a few hundred of them with traffic).
CELL_M = 100.0


def availability_table(relations: pd.DataFrame, estimates: pd.DataFrame, methods: list[str]) -> pd.DataFrame:
    """One row per relation-instant and method (columns :data:`AVAILABILITY_COLUMNS`).

    ``estimates`` needs ``time_s, ego, target, method, reason, sqrt_crlb_m,
    mobility_error_m``; instants after its last one are left out (an interrupted run). The
    tables are joined on integer codes (instant, ego, target, method), not on strings: a city's
    minute has millions of relation-instants."""
    ra = relation_availability(relations, estimates, methods)
    if ra is None:
        return pd.DataFrame({c: [] for c in AVAILABILITY_COLUMNS})
    return pd.concat([ra.method_frame(m) for m in range(len(methods))], ignore_index=True)


#: the columns of :data:`AVAILABILITY_COLUMNS` that are the relation-instant's (the same for
#: every method)
RELATION_COLUMNS = tuple(c for c in AVAILABILITY_COLUMNS if c not in ("method", "fix", "cm_level", "reason"))


@dataclass
class RelationAvailability:
    """A run's availability with the methods as arrays: ``frame`` one row per relation-instant
    (:data:`RELATION_COLUMNS`), ``fix``, ``cm_level``, ``reason`` (methods, relation-instants) in
    the order of ``methods``; ``method_dtype`` the table's method categories (sorted)."""

    frame: pd.DataFrame
    methods: list[str]
    fix: np.ndarray
    cm_level: np.ndarray
    reason: np.ndarray
    method_dtype: pd.CategoricalDtype

    def method_frame(self, m: int) -> pd.DataFrame:
        """The availability table's rows of method ``methods[m]`` (:data:`AVAILABILITY_COLUMNS`)."""
        n, code = len(self.frame), self.method_dtype.categories.get_loc(self.methods[m])
        method = pd.Categorical.from_codes(np.full(n, code), dtype=self.method_dtype)
        per_method = {"method": method, "fix": self.fix[m], "cm_level": self.cm_level[m], "reason": self.reason[m]}
        return pd.DataFrame({c: per_method[c] if c in per_method else self.frame[c] for c in AVAILABILITY_COLUMNS})


def _rows(table) -> int:
    """Rows of a DataFrame or a :class:`~vvlp_sumo.schema.Block`."""
    return table.n_rows if isinstance(table, Block) else len(table)


def relation_availability(relations, estimates, methods: list[str], sort_names: bool = True):
    """:func:`availability_table` as a :class:`RelationAvailability` (None without relations)
    of ``relations`` and ``estimates`` (DataFrames, or a step's
    :class:`~vvlp_sumo.schema.Block`); ``sort_names=False`` (a part of a run, whose names are
    sorted once over the whole run: :class:`StepJoin`) leaves the frame a Block, its
    categorical columns' categories as they come."""
    if _rows(relations) == 0:
        return None
    rel = relations
    if _rows(estimates):
        known = time_key(rel["time_s"]) <= time_key(estimates["time_s"]).max()
        if not known.all():  # (a copy only where rows are cut)
            rel = rel[known] if isinstance(rel, pd.DataFrame) else Block({c: v[known] for c, v in rel.items()})
    codes, n_vehicles = _vehicle_codes(rel["ego"], rel["target"], estimates.get("ego"), estimates.get("target"))
    instants = np.unique(time_key(rel["time_s"]))
    keys = _pair_instant_keys(rel["time_s"], *codes[:2], instants, n_vehicles)
    per_pair = _fixes_per_pair(estimates, codes[2:], instants, n_vehicles, methods)
    link_reason = np.asarray(rel["link_reason"])
    in_view = link_reason == Reason.OK
    columns = {c: np.asarray(rel[c]) for c in ("time_s", "gap_m", "dx_m", "dy_m", "distance_m", "ego_x_m", "ego_y_m")}
    names = ("relation", "weather", "daylight", "road_class", "ego", "target")
    # the names as categoricals over the sorted names present
    columns |= {c: _sorted_categorical(rel[c]) if sort_names else pd.Categorical(rel[c]) for c in names}
    columns["in_view"] = in_view
    fix, cm, reason, found = per_pair.lookup_all(keys)
    if (in_view & ~found).any():  # every pair in view has estimates rows: a bookkeeping bug
        raise AssertionError(f"{int((in_view & ~found).sum())} relation-instants in view without estimates")
    fix &= in_view
    cm &= in_view
    reason = np.where(in_view, np.where(cm, Reason.OK, reason), link_reason).astype(np.int8)
    frame = {c: columns[c] for c in RELATION_COLUMNS}
    frame = pd.DataFrame(frame) if sort_names else Block(frame)
    return RelationAvailability(frame, list(methods), fix, cm, reason, fixed_dtype(tuple(sorted(methods))))


class StepJoin:
    """A run's availability joined instant by instant as the run writes its rows (a study's run:
    :func:`vvlp_sumo.study.execute.execute_run`), so that neither the estimates nor the long
    table are ever held: :meth:`write` takes a step's relations (one sampled instant) and its
    finished estimates (whole steps, in time order, after their instants' relations), joins
    each waiting instant once estimates at or after it have come, and keeps only its
    :class:`RelationAvailability`; :meth:`result` the run's, equal to
    :func:`relation_availability` of the whole relations and estimates tables. The steps'
    rows stay :class:`~vvlp_sumo.schema.Block` columns (no DataFrame per step)."""

    def __init__(self, methods: list[str]):
        self.methods = list(methods)
        self._waiting: list[tuple[int, Block]] = []  # (time key, relation rows) to join
        self._parts: list[RelationAvailability] = []
        self._last_key: int | None = None  # the latest estimates instant (time key)

    def write(self, estimates, relations) -> None:
        """A step's rows (:class:`vvlp_sumo.schema.Block`, DataFrame or None)."""
        if relations is not None and _rows(relations):
            rows = Block({c: relations[c] for c in _RELATION_INPUTS})
            self._waiting.append((int(time_key(rows["time_s"]).max()), rows))
        if estimates is None or _rows(estimates) == 0:
            return
        est = Block({c: estimates[c] for c in ESTIMATES_INPUTS})
        self._last_key = int(time_key(est["time_s"]).max())
        ready = [rel for key, rel in self._waiting if key <= self._last_key]
        self._waiting = [(key, rel) for key, rel in self._waiting if key > self._last_key]
        if ready:
            self._parts.append(relation_availability(concat_blocks(ready), est, self.methods, sort_names=False))

    def result(self) -> RelationAvailability | None:
        """The run's availability (None without relations): instants after the last estimates'
        are left out (an interrupted run), unless the run has no estimates at all."""
        late = [rel for key, rel in self._waiting if self._last_key is None or key <= self._last_key]
        if late:
            empty = Block({c: np.zeros(0) for c in ESTIMATES_INPUTS})
            self._parts.append(relation_availability(concat_blocks(late), empty, self.methods, sort_names=False))
        self._waiting = []
        parts = self._parts
        if not parts:
            return None
        frame = concat_blocks([p.frame for p in parts]).frame()
        for c in ("ego", "target", "relation", "weather", "daylight", "road_class"):
            frame[c] = _sorted_categorical(frame[c])  # (the whole run's sorted names)
        arrays = {
            name: np.concatenate([getattr(p, name) for p in parts], axis=1) for name in ("fix", "cm_level", "reason")
        }
        return RelationAvailability(frame, self.methods, **arrays, method_dtype=parts[0].method_dtype)


#: the relations columns :func:`relation_availability` reads
_RELATION_INPUTS = (
    "time_s", "ego", "target", "relation", "gap_m", "dx_m", "dy_m", "distance_m", "link_reason",
    "weather", "daylight", "road_class", "ego_x_m", "ego_y_m",
)  # fmt: skip


def _vocabulary(*columns) -> list[str]:
    """The sorted names of every categorical or string column given (None: skipped)."""
    names: set[str] = set()
    for col in columns:
        if col is None:
            continue
        names.update(
            map(str, col.dtype.categories) if isinstance(col.dtype, pd.CategoricalDtype) else map(str, pd.unique(col))
        )
    return sorted(names)


def _sorted_categorical(col) -> pd.Categorical:
    """``col`` as a categorical over the sorted names of its values present (as
    ``col.astype(str).astype("category")`` gives, without making a string per row)."""
    cat = pd.Categorical(col)
    present = np.unique(cat.codes[cat.codes >= 0])
    names = np.asarray(cat.categories.astype(str))[present]
    order = np.argsort(names, kind="stable")
    remap = np.full(len(cat.categories), -1)
    remap[present[order]] = np.arange(present.size)
    codes = np.where(cat.codes >= 0, remap[cat.codes], -1)
    return pd.Categorical.from_codes(codes, categories=list(names[order]))


def _vehicle_codes(*columns) -> tuple[list[np.ndarray | None], int]:
    """Each column's vehicles as integer codes over one vocabulary, and its size (None: a column
    not given). Categoricals of one run share their vehicle names' order (the registry's,
    :func:`vvlp_sumo.schema.vehicle_dtype`, which only grows): their codes are used as they
    are, over the longest one's names; else the sorted names of all (:func:`_vocabulary`)."""
    given = [c for c in columns if c is not None]
    cats = [c.dtype.categories for c in given if isinstance(c.dtype, pd.CategoricalDtype)]
    if len(cats) == len(given) and cats:
        longest = max(cats, key=len)
        if all(c is longest or longest[: len(c)].equals(c) for c in cats):  # (one run's: mostly one object)
            return [None if c is None else categorical_codes(c).astype(np.int64) for c in columns], len(longest)
    names = _vocabulary(*columns)
    codes = [None if c is None else pd.Categorical(c, categories=names).codes.astype(np.int64) for c in columns]
    return codes, len(names)


def _pair_instant_keys(time_s, ego: np.ndarray, target: np.ndarray, instants: np.ndarray, n: int) -> np.ndarray:
    """One int64 per (instant, ego, target): the instant's index in ``instants`` and the two
    vehicles' codes (:func:`_vehicle_codes`, ``n`` of them; -1 where an instant is not among
    them)."""
    key = time_key(time_s)
    inst = np.searchsorted(instants, key)
    inst = np.where((inst < instants.size) & (instants[np.minimum(inst, instants.size - 1)] == key), inst, -1)
    n = np.int64(n)
    return np.where(inst >= 0, (inst.astype(np.int64) * n + ego) * n + target, -1)


class _PairFixes:
    """Per (instant, ego, target) key and method index: whether some face pair has a fix, a
    cm-level one, and the smallest reason of those without a fix (NOT_CM_LEVEL where a fix
    misses the criterion). ``keys``: the keys present, sorted; ``fix``, ``cm``, ``reason`` and
    ``found`` (the method has rows for the key) (methods, keys)."""

    def __init__(self, keys: np.ndarray, fix: np.ndarray, cm: np.ndarray, reason: np.ndarray, found: np.ndarray):
        self.keys, self.fix, self.cm, self.reason, self.found = keys, fix, cm, reason, found
        self.n_methods = fix.shape[0]

    @classmethod
    def empty(cls, n_methods: int, keys: np.ndarray | None = None) -> "_PairFixes":
        """Tables for ``keys`` (sorted; default none) with nothing found yet."""
        keys = np.zeros(0, np.int64) if keys is None else keys
        none = np.zeros((n_methods, keys.size), bool)
        return cls(keys, none, none.copy(), np.full(none.shape, Reason.OK, np.int8), none.copy())

    def lookup_all(self, keys: np.ndarray):
        """(fix, cm_level, reason, found), each (methods, keys), of each key (-1: none) and
        method index: one search per key, its methods' entries side by side."""
        shape = (self.n_methods, keys.size)
        if self.keys.size == 0:
            none = np.zeros(shape, bool)
            return none, none.copy(), np.full(shape, Reason.OK, np.int8), none.copy()
        i = np.minimum(np.searchsorted(self.keys, keys), self.keys.size - 1)
        found = ((keys >= 0) & (self.keys[i] == keys))[None, :] & self.found[:, i]
        return found & self.fix[:, i], found & self.cm[:, i], np.where(found, self.reason[:, i], Reason.OK), found


def _method_codes(col, methods: list[str]) -> np.ndarray:
    """Each row's index in ``methods`` (-1: none of them)."""
    if isinstance(col.dtype, pd.CategoricalDtype):
        index = {m: i for i, m in enumerate(methods)}
        remap = np.array([index.get(str(c), -1) for c in col.dtype.categories] + [-1], np.int64)
        return remap[categorical_codes(col)]  # (code -1, no method: the last entry)
    return pd.Categorical(col, categories=methods).codes.astype(np.int64)


def _fixes_per_pair(
    estimates, codes: list[np.ndarray], instants: np.ndarray, n_vehicles: int, methods: list[str]
) -> _PairFixes:
    """:class:`_PairFixes` of the estimates (their ego and target ``codes``, over ``n_vehicles``)
    over each pair's face pairs."""
    n_m = len(methods)
    if _rows(estimates) == 0:
        return _PairFixes.empty(n_m)
    keys = _pair_instant_keys(estimates["time_s"], *codes, instants, n_vehicles)
    method = _method_codes(estimates["method"], methods)
    keep = (keys >= 0) & (method >= 0)
    reason = np.asarray(estimates["reason"]).astype(np.int8)
    ok = reason == Reason.OK
    predicted = np.asarray(estimates["sqrt_crlb_m"]) + np.asarray(estimates["mobility_error_m"])
    with np.errstate(invalid="ignore"):
        cm = ok & (predicted < CM_LEVEL_M)
    combined = (keys * n_m + method)[keep]
    order = np.argsort(combined, kind="stable")
    combined, ok, cm, reason = combined[order], ok[keep][order], cm[keep][order], reason[keep][order]
    if combined.size == 0:
        return _PairFixes.empty(n_m)
    first = np.flatnonzero(np.r_[True, combined[1:] != combined[:-1]])
    any_fix = np.logical_or.reduceat(ok, first)
    # the smallest reason of the face pairs without a fix; a fix that misses the criterion: NOT_CM_LEVEL
    min_reason = np.minimum.reduceat(np.where(ok, np.iinfo(np.int8).max, reason), first)
    min_reason = np.where(any_fix, Reason.NOT_CM_LEVEL, min_reason).astype(np.int8)
    # one column per key present, one row per method (a method without rows for a key: not found)
    pair, m = combined[first] // n_m, combined[first] % n_m
    new_key = np.r_[True, pair[1:] != pair[:-1]]
    slot = np.cumsum(new_key) - 1
    out = _PairFixes.empty(n_m, pair[new_key])
    out.fix[m, slot], out.cm[m, slot], out.reason[m, slot] = any_fix, np.logical_or.reduceat(cm, first), min_reason
    out.found[m, slot] = True
    return out


def shares(av: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Shares of relation-instants with a link in view, a fix and a cm-level fix, grouped by
    ``by`` (with the number of relation-instants ``n``), in the order of the groups' keys
    (categories in their order, other values ascending); rows with a missing key are left out.

    The groups are counted on integer codes (``np.bincount`` over one key per row), not by a
    pandas group-by: a city's minute has millions of rows (pandas' group-by took 2 s of a
    20 s MoST run's 4 s of study tables)."""
    groups = GroupKey(av, by)
    out = groups.columns()
    out["n"] = groups.n
    for name in ("in_view", "fix", "cm_level"):
        out[name] = groups.share(av[name].to_numpy(bool))
    return pd.DataFrame(out)


class GroupKey:
    """The groups of :func:`shares`: each row's key, its columns' codes in mixed radix (the
    first column most significant; rows with a missing value left out), counted densely where
    the key space is small, else over the sorted keys present. ``frame``: a DataFrame, or a
    mapping of column name to equally long arrays, Series or categoricals. ``groups`` the keys
    present (in order), ``n`` their rows, :meth:`share` a column's mean per group,
    :meth:`positions` each kept row's group, :meth:`columns` the groups' values per column."""

    def __init__(self, frame, by: list[str]):
        self.by, self.sizes, self.levels = list(by), [], []
        key, valid = np.zeros(len(frame[by[0]]) if by else len(frame), np.int64), None
        for c in by:
            col = frame[c]
            if isinstance(col.dtype, pd.CategoricalDtype):
                k, level = np.asarray(categorical_codes(col)), col.dtype
            else:
                k, level = pd.factorize(col, sort=True)
            size = len(level.categories) if isinstance(level, pd.CategoricalDtype) else len(level)
            missing = k < 0
            if missing.any():
                valid = ~missing if valid is None else valid & ~missing
            key = key * size + k
            self.sizes.append(size)
            self.levels.append(level)
        self.valid = valid
        key = self.take(key)
        space = int(np.prod(self.sizes, dtype=np.int64))
        if space <= max(4 * len(key), 1 << 16):  # a dense count over every possible key: no sort
            n = np.bincount(key, minlength=space)
            self.groups = np.flatnonzero(n)
            self.n = n[self.groups].astype(np.int64)
            self._index, self._space = key, space
        else:
            self.groups, self._index = np.unique(key, return_inverse=True)
            self.n, self._space = np.bincount(self._index).astype(np.int64), None

    def positions(self) -> np.ndarray:
        """Each kept row's group: its position in ``groups``."""
        if self._space is None:
            return self._index
        at = np.full(self._space, -1, np.int64)
        at[self.groups] = np.arange(self.groups.size)
        return at[self._index]

    def take(self, values: np.ndarray) -> np.ndarray:
        """``values`` (one per row) of the rows with a key."""
        return values if self.valid is None else values[self.valid]

    def share(self, flags: np.ndarray) -> np.ndarray:
        """The mean of ``flags`` (one per row of the frame) per group."""
        w = self.take(flags)
        if self._space is not None:
            return np.bincount(self._index, weights=w, minlength=self._space)[self.groups] / self.n
        return np.bincount(self._index, weights=w, minlength=len(self.groups)) / self.n

    def columns(self, groups: np.ndarray | None = None) -> dict:
        """The values of the ``by`` columns of ``groups`` (default: every group, in order)."""
        groups = self.groups if groups is None else groups
        out = {}
        for c, k, level in zip(self.by, np.unravel_index(groups, self.sizes), self.levels):
            out[c] = pd.Categorical.from_codes(k, dtype=level) if isinstance(level, pd.CategoricalDtype) else level[k]
        return out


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
    return shares(with_cells(av, cell_m), ["relation", "method", "cell_x_m", "cell_y_m"])


def with_cells(table: pd.DataFrame, cell_m: float = CELL_M) -> pd.DataFrame:
    """``table`` with the map cell of its ego's centre (:func:`per_cell`)."""
    x, y = cells_of(table, cell_m)
    return table.assign(cell_x_m=x, cell_y_m=y)


def cells_of(table, cell_m: float = CELL_M) -> tuple[np.ndarray, np.ndarray]:
    """The lower-left corner [m] of the map cell of each row's ego centre (:func:`per_cell`;
    ``table`` a DataFrame or a mapping of its columns)."""
    x, y = (np.floor(np.asarray(table[c], float) / cell_m) * cell_m for c in ("ego_x_m", "ego_y_m"))
    return x, y


def versus(av: pd.DataFrame, column: str, edges) -> pd.DataFrame:
    """:func:`shares` per relation, method and bin (lo, hi] (``bin_lo``, ``bin_hi``) of ``column``
    (``gap_m`` with :data:`GAP_BINS_M`, ``bearing_deg`` with :data:`BEARING_BINS_DEG`: the
    target's centre seen from the ego's, 0 ahead, positive right), and per weather and daylight
    where the table has them; rows outside the bins (no gap: not a leader or follower) are left
    out."""
    table, by = binned(av, column, edges)
    return shares(table, by)


def binned(table: pd.DataFrame, column: str, edges) -> tuple[pd.DataFrame, list[str]]:
    """The rows of ``table`` inside the bins of :func:`versus` with their bins (``bin_lo``,
    ``bin_hi``), and the columns :func:`versus` groups them by."""
    inside, lo, hi = bins_of(table, column, edges)
    out = table[inside].assign(bin_lo=lo, bin_hi=hi)
    return out, versus_groups(table)


def bins_of(table, column: str, edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which rows of ``table`` (a DataFrame or a mapping of its columns) lie inside the bins
    (lo, hi] of :func:`versus` (the first bin includes its lower edge), and the lower and upper
    edges of those rows' bins."""
    values = np.degrees(np.arctan2(table["dx_m"], table["dy_m"])) if column == "bearing_deg" else table[column]
    values, edges = np.asarray(values, float), np.asarray(edges, float)
    i = np.searchsorted(edges, values, side="left") - 1
    i = np.where(values == edges[0], 0, i)  # the first bin includes its lower edge
    inside = (i >= 0) & (i < edges.size - 1)
    return inside, edges[i[inside]], edges[i[inside] + 1]


def versus_groups(table) -> list[str]:
    """The columns :func:`versus` groups ``table``'s binned rows by."""
    conditions = [c for c in ("weather", "daylight") if c in table.columns]
    return ["relation", "method", *conditions, "bin_lo", "bin_hi"]


#: the columns of :func:`outages`
OUTAGE_COLUMNS = ("ego", "target", "relation", "method", "begin_s", "duration_s", "reason", "censored")


def outages(av: pd.DataFrame, sample_s: float) -> pd.DataFrame:
    """Outages of the cm-level fix: per (ego, target, relation, method), each maximal run of
    consecutive sampled instants (``sample_s`` apart) without a cm-level fix while the relation
    lasts. Columns: ego, target, relation, method, begin_s, duration_s (instants x
    ``sample_s``), reason (the first instant's), censored (the run touches the relation's
    first or last instant, so the outage may be longer)."""
    cols = list(OUTAGE_COLUMNS)
    if len(av) == 0:
        return pd.DataFrame({c: [] for c in cols})
    keys = ["ego", "target", "relation", "method"]
    codes = [av[k].cat.codes.to_numpy() if hasattr(av[k], "cat") else pd.factorize(av[k])[0] for k in keys]
    rows, begin_s, n, censored = Spells(codes, av["time_s"].to_numpy(), sample_s).outages(
        ~av["cm_level"].to_numpy(bool)
    )
    if rows.size == 0:
        return pd.DataFrame({c: [] for c in cols})
    out = av.iloc[rows][keys].reset_index(drop=True)
    out["begin_s"] = begin_s
    out["duration_s"] = n * sample_s
    out["reason"] = av["reason"].to_numpy()[rows]
    out["censored"] = censored
    return out[cols]


class Spells:
    """The rows (``codes``: one array of integer codes per key column; ``t_all`` their times)
    sorted by key, then time (stable), cut into spells: uninterrupted stretches of one key at
    consecutive instants ``sample_s`` apart."""

    def __init__(self, codes: list[np.ndarray], t_all: np.ndarray, sample_s: float):
        self.order = order = np.lexsort([t_all, *codes[::-1]])  # by the keys in order, then time
        self.t = t = t_all[order]
        same = np.ones(len(order), bool)
        for k in codes:
            k = k[order]
            same[1:] &= k[1:] == k[:-1]
        same[0] = False
        contiguous = same.copy()
        contiguous[1:] &= np.abs(t[1:] - t[:-1] - sample_s) < 1e-6
        self.contiguous = contiguous
        self.spell = spell = np.cumsum(~contiguous) - 1  # one id per spell (0, 1, ...)
        self.spell_starts = np.flatnonzero(np.r_[True, spell[1:] != spell[:-1]])
        self.spell_ends = np.r_[self.spell_starts[1:] - 1, len(order) - 1]

    def outages(self, down_rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The runs of rows that are ``down`` (one flag per row, in the rows' order) within a
        spell: (each run's first row, its time, its length in instants, whether it touches its
        spell's first or last instant), in the sorted order."""
        order, spell = self.order, self.spell
        down = down_rows[order]
        start = down & ~(np.r_[False, down[:-1]] & self.contiguous)
        sel = np.flatnonzero(down)
        if sel.size == 0:
            empty = np.zeros(0, np.int64)
            return empty, empty.astype(float), empty, empty.astype(bool)
        # the outages: runs of down rows, each within one spell (rows sorted: a run is contiguous)
        run_of = np.cumsum(start)[sel]
        opens = np.r_[True, run_of[1:] != run_of[:-1]]
        first, last = sel[opens], sel[np.r_[opens[1:], True]]
        n = np.diff(np.r_[np.flatnonzero(opens), sel.size])
        censored = (first == self.spell_starts[spell[first]]) | (last == self.spell_ends[spell[last]])
        return order[first], self.t[first], n, censored


def _sampled_estimates(run_dir: Path, relations: pd.DataFrame) -> pd.DataFrame:
    """The estimates rows at the relations' sampled instants, read part by part (memory: one
    part plus the sampled rows, a tenth of the table at 100 Hz and 0.1 s steps)."""
    cols = list(ESTIMATES_INPUTS)
    sampled = np.unique(time_key(relations["time_s"])) if len(relations) else np.zeros(0, np.int64)
    frames = []
    for part in sorted((run_dir / "estimates").glob("part-*.parquet")):
        frame = pd.read_parquet(part, columns=cols)
        frames.append(frame[np.isin(time_key(frame["time_s"]), sampled)])
    frames = [f for f in frames if len(f)]
    return concat_frames(frames) if frames else pd.DataFrame({c: [] for c in cols})


def run_availability(run_dir) -> tuple[pd.DataFrame, float]:
    """The availability table of a run folder written with ``--availability``, and its sampling
    interval [s] (the SUMO step)."""
    relations, est, methods, sample_s = run_inputs(run_dir)
    return availability_table(relations, est, methods), sample_s


def run_inputs(run_dir) -> tuple[pd.DataFrame, pd.DataFrame, list[str], float]:
    """What a run folder's availability is made of: its relations, the estimates rows at their
    instants, its methods and its sampling interval [s] (the SUMO step, or
    ``measure.bound_sample_interval_s``)."""
    from ..recorder import read_run

    data = read_run(run_dir)
    relations = data.table("relations")
    if len(relations) == 0 and not data.manifest.get("availability"):
        from ..errors import VvlpError

        raise VvlpError(f"{run_dir}: no relations table (run with --availability)")
    sample_s = float(data.manifest.get("availability_sample_s", data.manifest["step_length_s"]))
    return relations, _sampled_estimates(data.path, relations), list(data.manifest["methods"]), sample_s
