"""Traffic relations between vehicles: which vehicle is whose leader, follower, adjacent-lane
neighbour or oncoming vehicle (the cases a fleet availability study asks about).

On one instant's poses, no SUMO calls (numpy, a k-d tree of the centres and one compiled pass
over the pairs in range): the runner passes SUMO's own leader relation (``vehicle.getLeader``
within the receivers' range) and each vehicle's edge and lane index. The names and codes are
:mod:`vvlp_sumo.relation_names`'.

Relations of an ego vehicle to a target (first match wins):

``leader``
    the target is SUMO's leader of the ego (the collision-avoidance case: the ego's front
    receivers and the target's tail lights) and lies ahead of it, within
    :data:`LEADER_MAX_BEARING_DEG` of its heading (SUMO's leader along the lanes can be behind
    the ego or far to its side on a junction's internal lanes or around a bend: not a leader
    the ego's front receivers could face);
``follower``
    the ego is SUMO's leader of the target (the same pair the other way);
``adjacent``
    the target is on a lane next to the ego's on the same edge, its centre within the range;
``oncoming``
    the target drives the other way (headings more than :data:`ONCOMING_MIN_HEADING_RAD`
    apart) on the same road: ahead of the ego, its centre within the range and at most
    :data:`ONCOMING_MAX_LATERAL_M` to the side;
``crossing``
    the target crosses the ego's path (headings :data:`CROSSING_HEADING_DEG` apart) ahead of
    the ego, its centre within the range: traffic at a junction.

Other vehicles in range (two lanes over, on another road, behind) are not a relation. A
leader or follower may overlap its partner (SUMO's gap is negative on junctions and in the
sub-lane model): the relation is kept with SUMO's gap.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .jit import kernel
from .relation_names import ADJACENT, CROSSING, FOLLOWER, LEADER, ONCOMING

#: Headings more than 135 deg apart are "the other way" (ours: half-way between crossing at
#: 90 deg and head-on at 180 deg).
ONCOMING_MIN_HEADING_RAD = 0.75 * np.pi
#: An oncoming vehicle on the same road is at most this far to the ego's side [m]: three lanes
#: of 3.5 m each way from the ego's lane centre, plus a 1.5 m median (ours; a wider offset is
#: another road).
ONCOMING_MAX_LATERAL_M = 12.0
#: Headings 60-120 deg apart cross (ours: a third of the way to parallel on either side).
CROSSING_HEADING_DEG = (60.0, 120.0)
#: A leader's centre within this angle of the ego's heading [deg]: the receivers' lens field of
#: view (60 deg, docs/spec/PHYSICS.md), so a leader the front receivers could face.
LEADER_MAX_BEARING_DEG = 60.0


def relative_xy(centre_xy: np.ndarray, angle_rad: np.ndarray, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(n, 2) the target's centre in the ego's vehicle frame [m]: x to the ego's right, y ahead
    (SUMO angles clockwise from north: heading (sin a, cos a), right (cos a, -sin a))."""
    d = centre_xy[target] - centre_xy[ego]
    if len(ego) > len(angle_rad):  # the trigonometry once per vehicle, not per pair (the same bits)
        sin, cos = np.sin(angle_rad)[ego], np.cos(angle_rad)[ego]
    else:
        a = angle_rad[ego]
        sin, cos = np.sin(a), np.cos(a)
    return np.stack([d[:, 0] * cos - d[:, 1] * sin, d[:, 0] * sin + d[:, 1] * cos], -1)


def relation_pairs(
    centre_xy: np.ndarray,
    angle_rad: np.ndarray,
    edge: np.ndarray,
    lane_index: np.ndarray,
    leader: np.ndarray,
    range_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The relations among m vehicles at one instant: (ego, target, relation code) over pairs,
    positions into the inputs, ordered by ego then target.

    ``centre_xy`` (m, 2) [m] and ``angle_rad`` (m,) (SUMO's, clockwise from north) the poses;
    ``edge`` (m,) int codes and ``lane_index`` (m,) the lane each is on (-1: none);
    ``leader`` (m,) the position of each vehicle's SUMO leader, -1 where none; ``range_m`` how
    far apart two centres may be for ``adjacent`` and ``oncoming``."""
    m = len(angle_rad)
    has = np.flatnonzero(leader >= 0)
    # leader and follower: SUMO's relation, whatever the centres' distance, where the leader is
    # ahead of its follower within the lens field of view
    rxy = relative_xy(centre_xy, angle_rad, has, leader[has])
    faced = (rxy[:, 1] > 0) & (np.abs(rxy[:, 0]) <= rxy[:, 1] * np.tan(np.radians(LEADER_MAX_BEARING_DEG)))
    has = has[faced]
    lead = np.full(m, -1, np.int64)
    lead[has] = leader[has]
    # then adjacent, oncoming and crossing among the other pairs of centres within the range
    near = cKDTree(centre_xy).query_pairs(range_m, output_type="ndarray") if m >= 2 else np.zeros((0, 2), np.int64)
    lo, hi = np.radians(CROSSING_HEADING_DEG)
    return _sorted_relations(
        np.concatenate([has, lead[has]]).astype(np.int64),
        np.concatenate([lead[has], has]).astype(np.int64),
        np.repeat(np.array([LEADER, FOLLOWER], np.int8), has.size),
        np.ascontiguousarray(near, np.int64),
        np.ascontiguousarray(centre_xy, float),
        np.asarray(angle_rad, float),
        np.sin(angle_rad),
        np.cos(angle_rad),
        np.asarray(edge, np.int64),
        np.asarray(lane_index, np.int64),
        lead,
        (ONCOMING_MAX_LATERAL_M, ONCOMING_MIN_HEADING_RAD, lo, hi),
    )


@kernel
def _sorted_relations(ego, target, relation, near, centre_xy, angle_rad, sin_a, cos_a, edge, lane_index, lead, limits):
    """The relations of :func:`relation_pairs` ordered by ego then target (where SUMO's leader
    relation names a pair twice, in the order given): the leader and follower rows ``ego``,
    ``target``, ``relation``, and the classes of the vehicle pairs ``near`` (i < j: centres
    within the range) in both directions other than those; ``lead`` the faced leader of each
    vehicle (-1: none); ``limits`` (oncoming's lateral limit [m], its least heading difference
    [rad], the crossing headings' bounds [rad]). One pass over the pairs, then a counting sort
    by ego and an insertion sort of each ego's few targets (both stable)."""
    max_lateral_m, oncoming_min_rad, cross_lo_rad, cross_hi_rad = limits
    m, n_lead = angle_rad.size, ego.size
    room = n_lead + 2 * near.shape[0]
    e, g, r = np.empty(room, np.int64), np.empty(room, np.int64), np.empty(room, np.int8)
    e[:n_lead], g[:n_lead], r[:n_lead] = ego, target, relation
    count = n_lead
    for p in range(near.shape[0]):
        for s in range(2):
            a, b = (near[p, 0], near[p, 1]) if s == 0 else (near[p, 1], near[p, 0])
            if lead[a] == b or lead[b] == a:  # SUMO's leader relation: given above
                continue
            if edge[a] == edge[b] and edge[a] >= 0 and abs(lane_index[a] - lane_index[b]) == 1:
                code = ADJACENT
            else:
                # the target's centre in the ego's frame (relative_xy), its heading's difference
                dx, dy = centre_xy[b, 0] - centre_xy[a, 0], centre_xy[b, 1] - centre_xy[a, 1]
                if dx * sin_a[a] + dy * cos_a[a] <= 0:  # not ahead
                    continue
                turn = angle_rad[b] - angle_rad[a]
                if turn > np.pi:
                    turn -= 2 * np.pi
                elif turn < -np.pi:
                    turn += 2 * np.pi
                turn = abs(turn)
                if turn > oncoming_min_rad and abs(dx * cos_a[a] - dy * sin_a[a]) <= max_lateral_m:
                    code = ONCOMING
                elif cross_lo_rad <= turn <= cross_hi_rad:
                    code = CROSSING
                else:
                    continue
            e[count], g[count], r[count] = a, b, code
            count += 1
    # counting sort by ego (stable), then each ego's targets by insertion (stable)
    start = np.zeros(m + 1, np.int64)
    for q in range(count):
        start[e[q] + 1] += 1
    for i in range(m):
        start[i + 1] += start[i]
    fill = start[:m].copy()
    out_g, out_r = np.empty(count, np.int64), np.empty(count, np.int8)
    for q in range(count):
        at = fill[e[q]]
        fill[e[q]] += 1
        out_g[at], out_r[at] = g[q], r[q]
    out_e = np.empty(count, np.int64)
    for i in range(m):
        out_e[start[i] : start[i + 1]] = i
        for q in range(start[i] + 1, start[i + 1]):
            gq, rq, w = out_g[q], out_r[q], q
            while w > start[i] and out_g[w - 1] > gq:
                out_g[w], out_r[w] = out_g[w - 1], out_r[w - 1]
                w -= 1
            out_g[w], out_r[w] = gq, rq
    return out_e, out_g, out_r


def facing_face(centre_xy: np.ndarray, angle_rad: np.ndarray, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(n,) the target's face toward the ego: 0 (front) where the ego is ahead of the target,
    else 1 (rear)."""
    behind = relative_xy(centre_xy, angle_rad, target, ego)[:, 1] <= 0
    return behind.astype(np.int64)
