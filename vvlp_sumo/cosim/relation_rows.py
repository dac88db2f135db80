"""The relations rows of a SUMO run (docs/availability.md): each vehicle's relations at a
sampled instant (:mod:`vvlp_sumo.relations`: SUMO's leader, adjacent lanes, oncoming and crossing
traffic) with why a pair has no link in view, from the latest snapshot and the SUMO context the
runner read (lanes, edges, leaders and gaps)."""

from __future__ import annotations

import numpy as np

from .. import relations, schema
from ..config import Config
from ..geometry import different_levels
from ..reasons import Reason
from .history import PoseHistory
from .network import LaneCodes


def relation_rows(
    t_s: float, history: PoseHistory, ctx: dict, plugin, cfg: Config, lanes: LaneCodes, parked: np.ndarray
) -> schema.Block:
    """The rows at the step's last VLP instant ``t_s`` of the vehicles of ``history``'s latest
    snapshot present over the whole window, not ``parked`` (by registry index), with lights;
    ``plugin`` (:class:`.plugin.VlpPlugin`) says which pairs were in view and why not."""
    snap, reg = history.snaps[-1], history.registry
    # vehicles present over the whole window only (one inserted in this step has no
    # measurement yet: not a relation VLP could have served)
    whole = np.isfinite(history.vehicles_at(np.full(len(snap.idx), t_s - plugin.window_s), snap.idx).x_m)
    whole &= ~parked[snap.idx]  # a parked vehicle is no traffic VLP serves
    light_count = reg.light_counts()
    whole &= light_count[snap.idx] > 0  # bicycles, pedestrians: occluders, no relation
    idx, angle = snap.idx[whole], snap.angle_rad[whole]
    sizes = reg.arrays(slice(None))[:2]  # (length, width) by registry index [m]
    length = sizes[0][idx]
    x, y = snap.x_m[whole], snap.y_m[whole]
    centre = np.column_stack([x - np.sin(angle) * length / 2, y - np.cos(angle) * length / 2])
    pos_of = np.full(len(reg.ids), -1)
    pos_of[idx] = np.arange(len(idx))
    # SUMO's leader within the receivers' range (getLeader may return one farther ahead)
    leader_reg = ctx["leader"][idx]
    near = ctx["leader_gap_m"][idx] <= cfg.qrx.max_range_m
    leader_pos = np.where((leader_reg >= 0) & near, pos_of[leader_reg], -1)
    lane_codes = np.asarray(ctx["lane"].codes)[idx]
    lane_index = lanes.index_of(lane_codes)
    edge = np.asarray(ctx["edge"].codes)[idx]
    e, g, rel = relations.relation_pairs(centre, angle, edge, lane_index, leader_pos, cfg.qrx.max_range_m)
    if snap.has_height:  # a vehicle on a deck above or in a tunnel below is no relation of the ego
        z = snap.z_m[whole] - 0.5 * length * np.sin(snap.slope_rad[whole])  # at the vehicle's centre
        level = ~different_levels(np.hypot(*(centre[e] - centre[g]).T), z[e] - z[g])
        e, g, rel = e[level], g[level], rel[level]
    receives = light_count[idx[e]] == 2  # an ego needs two receivers (a motorcycle is a target only)
    e, g, rel = e[receives], g[receives], rel[receives]
    ego, target = idx[e], idx[g]
    gap = ctx["leader_gap_m"]
    gap_m = np.where(rel == relations.LEADER, gap[ego], np.where(rel == relations.FOLLOWER, gap[target], np.nan))
    dxy = relations.relative_xy(centre, angle, e, g)
    equipped = np.asarray(reg.equipped, bool)
    reason = plugin.link_reasons(ego, target)
    # no candidate face pair: out of range (the nearer bumpers farther apart than the range)
    # or faces not toward each other
    apart = np.hypot(dxy[:, 0], dxy[:, 1]) - 0.5 * (length[e] + length[g]) > cfg.qrx.max_range_m
    reason = np.where(reason >= 0, reason, np.where(apart, Reason.OUT_OF_RANGE, Reason.OUT_OF_FOV))
    weather, daylight = cfg.weather.at(t_s), cfg.daylight.at(t_s)
    dark = ~reg.lit(daylight == "night")[target, relations.facing_face(centre, angle, e, g)]
    reason = np.where(dark, Reason.LIGHTS_OFF, reason)
    reason = np.where(equipped[ego] & equipped[target], reason, Reason.NOT_EQUIPPED)
    road_class = lanes.road_class_of(edge[e])  # the ego's edge's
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
        sizes,
    )
