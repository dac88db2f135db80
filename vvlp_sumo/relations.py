"""Traffic relations between vehicles: which vehicle is whose leader, follower, adjacent-lane
neighbour or oncoming vehicle (the cases a fleet availability study asks about).

Pure numpy on one instant's poses (no SUMO calls): the runner passes SUMO's own leader relation
(``vehicle.getLeader`` within the receivers' range) and each vehicle's edge and lane index.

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

RELATIONS = ("leader", "follower", "adjacent", "oncoming", "crossing")
LEADER, FOLLOWER, ADJACENT, ONCOMING, CROSSING = range(5)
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
    lead = np.full(m, -1)
    lead[has] = leader[has]
    e = [has, lead[has]]
    g = [lead[has], has]
    rel = [np.full(has.size, LEADER), np.full(has.size, FOLLOWER)]
    if m >= 2:
        ij = cKDTree(centre_xy).query_pairs(range_m, output_type="ndarray")
        pe, pg = np.concatenate([ij[:, 0], ij[:, 1]]), np.concatenate([ij[:, 1], ij[:, 0]])
        led = (lead[pe] == pg) | (lead[pg] == pe)
        pe, pg = pe[~led], pg[~led]
        adjacent = (edge[pe] == edge[pg]) & (edge[pe] >= 0) & (np.abs(lane_index[pe] - lane_index[pg]) == 1)
        turn = np.abs(np.angle(np.exp(1j * (angle_rad[pg] - angle_rad[pe]))))
        xy = relative_xy(centre_xy, angle_rad, pe, pg)
        ahead = xy[:, 1] > 0
        oncoming = ~adjacent & (turn > ONCOMING_MIN_HEADING_RAD) & ahead & (np.abs(xy[:, 0]) <= ONCOMING_MAX_LATERAL_M)
        lo, hi = np.radians(CROSSING_HEADING_DEG)
        crossing = ~adjacent & (turn >= lo) & (turn <= hi) & ahead
        for mask, code in ((adjacent, ADJACENT), (oncoming, ONCOMING), (crossing, CROSSING)):
            e.append(pe[mask])
            g.append(pg[mask])
            rel.append(np.full(int(mask.sum()), code))
    ego, target, relation = (np.concatenate(x).astype(np.int64) for x in (e, g, rel))
    order = np.lexsort((target, ego))
    return ego[order], target[order], relation[order].astype(np.int8)


def facing_face(centre_xy: np.ndarray, angle_rad: np.ndarray, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(n,) the target's face toward the ego: 0 (front) where the ego is ahead of the target,
    else 1 (rear)."""
    behind = relative_xy(centre_xy, angle_rad, target, ego)[:, 1] <= 0
    return behind.astype(np.int64)
