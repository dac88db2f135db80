"""The relations rows of a SUMO run (docs/availability.md): each vehicle's relations at a
sampled instant (:mod:`vvlp_sumo.relations`: SUMO's leader, adjacent lanes, oncoming and crossing
traffic) with why a pair has no link in view, from the latest snapshot and the SUMO context the
runner read (lanes, edges, leaders and gaps).

Two parts, either side of the plugin's step: :func:`step_relations` (the pairs, from SUMO's
poses and context alone) before it, so that a study's run can evaluate only those pairs
(:class:`RelationPairs`), and :func:`relation_rows` (with the plugin's reasons) after it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import relations, schema
from ..config import Config
from ..geometry import different_levels
from ..pair_stage import in_sorted, vehicle_pair_keys
from ..reasons import Reason
from ..relation_names import FOLLOWER, LEADER
from .history import PoseHistory
from .network import LaneCodes, codes_of


@dataclass(frozen=True)
class StepRelations:
    """One sampled instant's relations: ``ego``, ``target`` (registry indices) and ``relation``
    (codes of :data:`vvlp_sumo.relation_names.RELATIONS`) per relation, with what their rows need:
    the vehicles' positions ``e``, ``g`` into ``idx`` (the vehicles considered, registry
    indices), their centres [m] and angles [rad] (SUMO's), lengths [m] and edge codes."""

    t_s: float
    idx: np.ndarray
    e: np.ndarray
    g: np.ndarray
    relation: np.ndarray
    centre_xy_m: np.ndarray
    angle_rad: np.ndarray
    length_m: np.ndarray
    edge: np.ndarray

    @property
    def ego(self) -> np.ndarray:
        return self.idx[self.e]

    @property
    def target(self) -> np.ndarray:
        return self.idx[self.g]


def step_relations(
    t_s: float, history: PoseHistory, ctx: dict, cfg: Config, lanes: LaneCodes, parked: np.ndarray
) -> StepRelations:
    """The relations at the step's last VLP instant ``t_s`` among the vehicles of ``history``'s
    latest snapshot present over the whole window, not ``parked`` (by registry index), with
    lights; an ego has two receivers."""
    snap, reg = history.snaps[-1], history.registry
    # vehicles present over the whole window only (one inserted in this step has no
    # measurement yet: not a relation VLP could have served)
    window_s = cfg.timing.window_length_s()
    whole = history.known_at(t_s - window_s, snap.idx)
    whole &= ~parked[snap.idx]  # a parked vehicle is no traffic VLP serves
    light_count = reg.light_counts()
    whole &= light_count[snap.idx] > 0  # bicycles, pedestrians: occluders, no relation
    idx, angle = snap.idx[whole], snap.angle_rad[whole]
    length = reg.arrays(slice(None))[0][idx]  # [m]
    x, y = snap.x_m[whole], snap.y_m[whole]
    centre = np.column_stack([x - np.sin(angle) * length / 2, y - np.cos(angle) * length / 2])
    pos_of = np.full(len(reg.ids), -1)
    pos_of[idx] = np.arange(len(idx))
    # SUMO's leader within the receivers' range (getLeader may return one farther ahead)
    leader_reg = ctx["leader"][idx]
    near = ctx["leader_gap_m"][idx] <= cfg.qrx.max_range_m
    leader_pos = np.where((leader_reg >= 0) & near, pos_of[leader_reg], -1)
    lane_codes = codes_of(ctx["lane"])[idx]
    lane_index = lanes.index_of(lane_codes)
    edge = codes_of(ctx["edge"])[idx]
    e, g, rel = relations.relation_pairs(centre, angle, edge, lane_index, leader_pos, cfg.qrx.max_range_m)
    if snap.has_height:  # a vehicle on a deck above or in a tunnel below is no relation of the ego
        z = snap.z_m[whole] - 0.5 * length * np.sin(snap.slope_rad[whole])  # at the vehicle's centre
        level = ~different_levels(np.hypot(*(centre[e] - centre[g]).T), z[e] - z[g])
        e, g, rel = e[level], g[level], rel[level]
    receives = light_count[idx[e]] == 2  # an ego needs two receivers (a motorcycle is a target only)
    return StepRelations(t_s, idx, e[receives], g[receives], rel[receives], centre, angle, length, edge)


class RelationPairs:
    """The plugin's pair filter of a run that needs the estimates of its relations only (a
    study's availability run at the bound fidelity, :class:`vvlp_sumo.cosim.runner.SumoRun`'s
    ``relation_pairs_only``): keeps the candidate face pairs whose ego and target vehicles are
    a relation of the step's instant (:meth:`set` before the plugin's step)."""

    def __init__(self):
        self._t_s = None
        self._keys = np.zeros(0, np.int64)

    def set(self, rels: StepRelations) -> None:
        keys = np.sort(vehicle_pair_keys(rels.ego, rels.target))  # (np.unique's hashing: ~5x slower here)
        self._t_s, self._keys = rels.t_s, keys[np.r_[True, keys[1:] != keys[:-1]]] if keys.size else keys

    def _check(self, t_s: float) -> None:
        if self._t_s is None or abs(t_s - self._t_s) > 1e-9:  # a bookkeeping bug, not an input's
            raise AssertionError(f"the relation pairs are of {self._t_s} s, the plugin's step ends at {t_s} s")

    def pairs(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(ego, target) registry indices of the relations of the step ending at ``t_s``, each
        pair once: the plugin takes its candidates among them (no search)."""
        self._check(t_s)
        return self._keys >> 32, self._keys & 0xFFFFFFFF

    def __call__(self, t_s: float, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
        self._check(t_s)
        return in_sorted(self._keys, vehicle_pair_keys(ego, target))


def relation_rows(
    rels: StepRelations, history: PoseHistory, ctx: dict, plugin, cfg: Config, lanes: LaneCodes
) -> schema.Block:
    """The relations rows of ``rels``; ``plugin`` (:class:`.plugin.VlpPlugin`, after its step
    at ``rels.t_s``) says which pairs were in view and why not."""
    reg = history.registry
    e, g, rel, centre, angle, length = rels.e, rels.g, rels.relation, rels.centre_xy_m, rels.angle_rad, rels.length_m
    ego, target = rels.ego, rels.target
    gap = ctx["leader_gap_m"]
    gap_m = np.where(rel == LEADER, gap[ego], np.where(rel == FOLLOWER, gap[target], np.nan))
    dxy = relations.relative_xy(centre, angle, e, g)
    equipped = np.asarray(reg.equipped, bool)
    reason = plugin.link_reasons(ego, target)
    # no candidate face pair: out of range (the nearer bumpers farther apart than the range)
    # or faces not toward each other
    apart = np.hypot(dxy[:, 0], dxy[:, 1]) - 0.5 * (length[e] + length[g]) > cfg.qrx.max_range_m
    reason = np.where(reason >= 0, reason, np.where(apart, Reason.OUT_OF_RANGE, Reason.OUT_OF_FOV))
    t_s = rels.t_s
    weather, daylight = cfg.weather.at(t_s), cfg.daylight.at(t_s)
    dark = ~reg.lit(daylight == "night")[target, relations.facing_face(centre, angle, e, g)]
    reason = np.where(dark, Reason.LIGHTS_OFF, reason)
    reason = np.where(equipped[ego] & equipped[target], reason, Reason.NOT_EQUIPPED)
    road_class = lanes.road_class_of(rels.edge[e])  # the ego's edge's
    return schema.relations_block(
        t_s,
        ego,
        target,
        rel,
        gap_m,
        dxy,
        equipped,
        reason,
        reg.ids,
        weather,
        daylight,
        road_class,
        lanes.network.classes,
        centre[e],
        ctx["speed_m_s"],
        np.angle(np.exp(1j * (angle[g] - angle[e]))),
        reg.arrays(slice(None))[:2],
    )
