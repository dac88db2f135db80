"""The output tables of a run, defined once: their columns (documented in docs/schema.md, which a
test keeps in step with this module) and the functions that build them from the pipeline's
arrays. The recorder (:mod:`vvlp_sumo.recorder`) writes and reads them.

Vehicle and face columns are dictionary-encoded strings (pandas Categorical, parquet
dictionary), reasons int8 codes of :class:`vvlp_sumo.reasons.Reason`.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .config import DAYLIGHTS, WEATHERS
from .reasons import Reason
from .relation_names import RELATIONS

if TYPE_CHECKING:  # (geometry's kernels and k-d trees are for the pipeline, not for reading tables)
    from .geometry import PairSet


class Block(dict):
    """Rows of a table as its columns (name -> numpy array or pandas Categorical, all of one
    length) in the table's order: what the pipeline hands the recorder each step. A DataFrame
    is built only when the recorder writes a part (:meth:`frame`): pandas' cost per frame
    (~1-5 ms for a step's few rows) would otherwise dominate a run at 100 Hz."""

    @property
    def n_rows(self) -> int:
        return len(next(iter(self.values()))) if self else 0

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self, copy=False)


#: Version of the tables and manifest layout; :func:`vvlp_sumo.recorder.read_run` refuses others.
SCHEMA_VERSION = 1

#: estimates: one row per (pair-instant, method). Context columns from SUMO follow these
#: (:data:`CONTEXT_COLUMNS`).
ESTIMATES_COLUMNS = (
    "time_s",
    "ego",
    "target",
    "ego_face",
    "target_face",
    "method",
    "x_true_m",
    "y_true_m",
    "x_est_m",
    "y_est_m",
    "vx_est_m_s",
    "vy_est_m_s",
    "error_m",
    "max_error_m",
    "sqrt_crlb_m",
    "mobility_error_m",
    "reason",
    "distance_m",
)
#: Per-row SUMO context of the estimates (SUMO runs only): the ego's, then the target's.
CONTEXT_COLUMNS = ("speed_m_s", "lane", "edge", "target_speed_m_s", "target_lane", "target_edge", "gap_m")

#: links (``--measurements``): one row per link (pair-instant x RX x TX).
LINKS_COLUMNS = (
    "time_s",
    "ego",
    "target",
    "ego_face",
    "target_face",
    "rx",
    "tx",
    "bearing_rad",
    "bearing_std_rad",
    "bearing_reason",
    "range_m",
    "range_std_m",
    "range_reason",
    "snr_window_db",
)


#: relations (``--availability``): one row per sampled instant x ego x related target
#: (docs/availability.md).
RELATIONS_COLUMNS = (
    "time_s",
    "ego",
    "target",
    "relation",
    "gap_m",
    "ego_speed_m_s",
    "target_speed_m_s",
    "dx_m",
    "dy_m",
    "distance_m",
    "heading_rad",
    "ego_length_m",
    "ego_width_m",
    "target_length_m",
    "target_width_m",
    "ego_equipped",
    "target_equipped",
    "link_reason",
    "weather",
    "daylight",
    "road_class",
    "ego_x_m",
    "ego_y_m",
)


def time_key(t_s) -> np.ndarray:
    """Instants as whole microseconds: the join key of tables' float times (VLP instants are
    multiples of the period; a SUMO step's end is one of them)."""
    return np.rint(np.asarray(t_s, float) * 1e6).astype(np.int64)


#: the latest registry list seen and its dtype per length (:func:`vehicle_dtype`)
_VEHICLE_DTYPES: tuple[list | None, dict] = (None, {})


def vehicle_dtype(registry_ids: list) -> pd.CategoricalDtype:
    """The categorical dtype of a run's vehicle names (the registry's list, which only grows):
    one object per length, so that a run's frames share it until a vehicle registers (their
    concatenation then needs no union of categories). The cache holds the list itself, so
    another list (another run) starts a new cache."""
    global _VEHICLE_DTYPES
    owner, by_length = _VEHICLE_DTYPES
    if owner is not registry_ids:
        owner, by_length = registry_ids, {}
        _VEHICLE_DTYPES = (owner, by_length)
    dtype = by_length.get(len(registry_ids))
    if dtype is None:
        dtype = by_length[len(registry_ids)] = pd.CategoricalDtype(list(registry_ids))
    return dtype


@functools.lru_cache(maxsize=64)
def fixed_dtype(categories: tuple) -> pd.CategoricalDtype:
    """One dtype object per fixed list of categories (faces, relations, conditions, methods, a
    network's road classes): building a dtype validates its categories (~0.2 ms), and blocks
    sharing one concatenate without a union."""
    return pd.CategoricalDtype(list(categories))


def categorical(codes: np.ndarray, dtype: pd.CategoricalDtype) -> pd.Categorical:
    """Codes the pipeline made (valid by construction) as a categorical of ``dtype``."""
    return pd.Categorical.from_codes(codes, dtype=dtype, validate=False)


def relations_block(
    time_s: float,
    ego: np.ndarray,
    target: np.ndarray,
    relation: np.ndarray,
    gap_m: np.ndarray,
    dxy_m: np.ndarray,
    equipped: np.ndarray,
    link_reason: np.ndarray,
    registry_ids: list,
    weather: str,
    daylight: str,
    road_class: np.ndarray,
    road_classes: list[str],
    ego_xy_m: np.ndarray,
    speed_m_s: np.ndarray,
    heading_rad: np.ndarray,
    sizes_m: tuple[np.ndarray, np.ndarray],
) -> Block:
    """The relations rows of one instant: pairs (registry indices) with their relation codes
    (:data:`vvlp_sumo.relation_names.RELATIONS`), SUMO gap, SUMO speeds ``speed_m_s`` (by registry
    index), the target's centre in the ego's vehicle
    frame ``dxy_m`` (n, 2), ``equipped`` per registry index, why there is no link, the
    instant's weather and daylight, the road class of the ego's edge (codes ``road_class`` into
    ``road_classes``: :mod:`vvlp_sumo.cosim.network`) and the ego's centre ``ego_xy_m`` (n, 2) in
    the network frame; the target's heading relative to the ego's ``heading_rad`` (n,) and the
    vehicles' lengths and widths ``sizes_m`` (two arrays by registry index) [m]."""
    vehicles = vehicle_dtype(registry_ids)
    cols = {
        "time_s": np.full(len(ego), time_s),
        "ego": categorical(ego, vehicles),
        "target": categorical(target, vehicles),
        "relation": categorical(relation, fixed_dtype(tuple(RELATIONS))),
        "gap_m": gap_m,
        "ego_speed_m_s": speed_m_s[ego],
        "target_speed_m_s": speed_m_s[target],
        "dx_m": dxy_m[:, 0],
        "dy_m": dxy_m[:, 1],
        "distance_m": np.hypot(dxy_m[:, 0], dxy_m[:, 1]),
        "heading_rad": heading_rad,
        "ego_length_m": sizes_m[0][ego],
        "ego_width_m": sizes_m[1][ego],
        "target_length_m": sizes_m[0][target],
        "target_width_m": sizes_m[1][target],
        "ego_equipped": equipped[ego],
        "target_equipped": equipped[target],
        "link_reason": np.asarray(link_reason, np.int8),
        "weather": _constant(weather, WEATHERS, len(ego)),
        "daylight": _constant(daylight, DAYLIGHTS, len(ego)),
        "road_class": categorical(np.asarray(road_class, np.int64), fixed_dtype(tuple(road_classes))),
        "ego_x_m": ego_xy_m[:, 0],
        "ego_y_m": ego_xy_m[:, 1],
    }
    return Block({c: cols[c] for c in RELATIONS_COLUMNS})


def _constant(value: str, categories, n: int) -> pd.Categorical:
    """``value`` n times as a categorical over ``categories``."""
    return categorical(np.full(n, list(categories).index(value), np.int8), fixed_dtype(tuple(categories)))


def links_block(time_s: np.ndarray, pairs: PairSet, m, registry_ids: list) -> Block:
    """The links rows of pair-instants ``time_s`` (n,) with their measurements ``m``
    (:class:`vvlp_sumo.face_pairs.FaceMeasurements`, (n, 2, 2) [rx, tx])."""
    rep = lambda a: np.repeat(a, 4)  # pair-major, then rx, tx
    n = len(pairs.ego)
    cols = {
        "time_s": rep(time_s),
        "ego": rep(pairs.ego),
        "target": rep(pairs.target),
        "ego_face": rep(pairs.ego_face),
        "target_face": rep(pairs.target_face),
        "rx": np.tile([1, 1, 2, 2], n).astype(np.int8),
        "tx": np.tile([1, 2, 1, 2], n).astype(np.int8),
        "bearing_rad": m.bearing_rad.ravel(),
        "bearing_std_rad": m.bearing_std_rad.ravel(),
        "bearing_reason": m.bearing_reason.ravel().astype(np.int8),
        "range_m": m.range_m.ravel(),
        "range_std_m": m.range_std_m.ravel(),
        "range_reason": m.range_reason.ravel().astype(np.int8),
        "snr_window_db": m.snr_window_db.ravel(),
    }
    cols |= _names(cols, registry_ids)
    return Block({c: cols[c] for c in LINKS_COLUMNS})


def estimates_block(
    time_s: np.ndarray,
    pairs: PairSet,
    fixes: dict,
    truth_xy_m: np.ndarray,
    error_m: np.ndarray,
    max_error_m: np.ndarray,
    sqrt_crlb_m: np.ndarray,
    mobility_error_m: np.ndarray,
    context: dict,
    registry_ids: list,
    velocity_xy_m_s: dict | None = None,
) -> Block:
    """The estimates rows of n pair-instants and k methods (method-major): ``fixes`` name ->
    :class:`~vvlp_sumo.positioning.Fix`; ``truth_xy_m`` (n, 2) TX 1 at the error reference;
    ``error_m``, ``max_error_m``, ``sqrt_crlb_m``, ``mobility_error_m`` (k, n); ``context``
    per-row SUMO columns; ``velocity_xy_m_s`` name -> (vx, vy) (n,) each: a tracked method's
    track velocity (the others' columns NaN)."""
    n, k = len(pairs.ego), len(fixes)
    tile = lambda a: _tile(a, k)
    # the columns a study's join reads, built once (a fix without a truth is NO_TRUTH there too)
    joined = join_rows_block(
        time_s,
        pairs,
        fixes,
        np.isfinite(truth_xy_m[:, 0] + truth_xy_m[:, 1]),
        sqrt_crlb_m,
        mobility_error_m,
        registry_ids,
    )
    faces = _face_dtype()
    cols = {
        "time_s": joined["time_s"],
        "ego": joined["ego"],
        "target": joined["target"],
        "ego_face": categorical(tile(pairs.ego_face), faces),
        "target_face": categorical(tile(pairs.target_face), faces),
        "method": joined["method"],
        "x_true_m": tile(truth_xy_m[:, 0]),
        "y_true_m": tile(truth_xy_m[:, 1]),
        "x_est_m": np.concatenate([f.x_m for f in fixes.values()]),
        "y_est_m": np.concatenate([f.y_m for f in fixes.values()]),
        **_velocity_columns(fixes, velocity_xy_m_s or {}, n),
        "error_m": np.ravel(error_m),
        "max_error_m": np.ravel(max_error_m),
        "sqrt_crlb_m": joined["sqrt_crlb_m"],
        "mobility_error_m": joined["mobility_error_m"],
        "reason": joined["reason"],
        "distance_m": tile(np.hypot(truth_xy_m[:, 0], truth_xy_m[:, 1])),
    }
    cols.update({key: tile(val) for key, val in context.items()})
    return Block(cols)


def join_rows_block(
    time_s: np.ndarray,
    pairs: PairSet,
    fixes: dict,
    truth_known: np.ndarray,
    sqrt_crlb_m: np.ndarray,
    mobility_error_m: np.ndarray,
    registry_ids: list,
) -> Block:
    """The columns of :func:`estimates_block` an availability join reads
    (:data:`vvlp_sumo.study.availability.ESTIMATES_INPUTS`), the same values: ``truth_known``
    (n,) whether TX 1's truth at the error reference is known (it scores a fix)."""
    n, k = len(pairs.ego), len(fixes)
    tile = lambda a: _tile(a, k)
    vehicles = vehicle_dtype(registry_ids)
    reason = np.concatenate([f.reason for f in fixes.values()]).astype(np.int8)
    _score(reason, tile(truth_known))
    return Block(
        {
            "time_s": tile(time_s),
            "ego": categorical(tile(pairs.ego), vehicles),
            "target": categorical(tile(pairs.target), vehicles),
            "method": categorical(np.repeat(np.arange(k), n), fixed_dtype(tuple(fixes))),
            "reason": reason,
            "sqrt_crlb_m": np.ravel(sqrt_crlb_m),
            "mobility_error_m": np.ravel(mobility_error_m),
        }
    )


def _score(reason: np.ndarray, truth_known: np.ndarray) -> None:
    """A fix counts only where it can be scored: OK rows without a truth become NO_TRUTH (in
    place)."""
    reason[(reason == Reason.OK) & ~truth_known] = Reason.NO_TRUTH


def _velocity_columns(fixes: dict, velocity: dict, n: int) -> dict:
    """vx_est_m_s, vy_est_m_s over the method-major rows: the track's velocity where a tracked
    method has a fix, else NaN."""
    nan = np.full(n, np.nan)
    cols = {}
    for axis, name in ((0, "vx_est_m_s"), (1, "vy_est_m_s")):
        parts = []
        for method, f in fixes.items():
            v = velocity.get(method)
            parts.append(nan if v is None else np.where(f.reason == Reason.OK, np.asarray(v[axis], float), np.nan))
        cols[name] = np.concatenate(parts) if parts else np.zeros(0)
    return cols


def row_context(context: dict, ps: PairSet) -> dict:
    """Per-row SUMO context from per-vehicle arrays (registry-indexed): each key for the ego and
    as ``target_<key>`` for the target; ``leader``/``leader_gap_m`` become ``gap_m``, SUMO's
    bumper-to-bumper gap when one of the pair is the other's leader, else NaN."""
    ctx = dict(context)
    leader, leader_gap = ctx.pop("leader", None), ctx.pop("leader_gap_m", None)
    rows = {k: val[ps.ego] for k, val in ctx.items()} | {f"target_{k}": val[ps.target] for k, val in ctx.items()}
    if leader is not None:
        e, g = ps.ego, ps.target
        rows["gap_m"] = np.where(leader[e] == g, leader_gap[e], np.where(leader[g] == e, leader_gap[g], np.nan))
    return rows


def _tile(a, k: int):
    """np.tile that keeps a pandas Categorical categorical."""
    if isinstance(a, pd.Categorical):
        return categorical(np.tile(a.codes, k), a.dtype)
    return np.tile(a, k)


def _names(cols: dict, registry_ids: list) -> dict:
    """Vehicle and face columns (registry / face indices) as dictionary-encoded strings."""
    vehicles, faces = vehicle_dtype(registry_ids), _face_dtype()
    return {
        "ego": categorical(cols["ego"], vehicles),
        "target": categorical(cols["target"], vehicles),
        "ego_face": categorical(cols["ego_face"], faces),
        "target_face": categorical(cols["target_face"], faces),
    }


def _face_dtype() -> pd.CategoricalDtype:
    """The face columns' categories (:data:`vvlp_sumo.geometry.FACE_NAMES`)."""
    from .geometry import FACE_NAMES

    return fixed_dtype(tuple(FACE_NAMES))
