"""Traffic relations between vehicles: which vehicle is whose leader, follower, adjacent-lane
neighbour or oncoming vehicle (the cases a fleet availability study asks about).

Pure numpy on one instant's poses (no SUMO calls): the runner passes SUMO's own leader relation
(``vehicle.getLeader`` within the receivers' range) and each vehicle's edge and lane index.

Relations of an ego vehicle to a target (first match wins):

``leader``
    the target is SUMO's leader of the ego (the collision-avoidance case: the ego's front
    receivers and the target's tail lights);
``follower``
    the ego is SUMO's leader of the target;
``adjacent``
    the target is on a lane next to the ego's on the same edge, its centre within the range;
``oncoming``
    the target drives the other way (headings more than :data:`ONCOMING_MIN_HEADING_RAD` apart),
    ahead of the ego, its centre within the range.

Other vehicles in range (two lanes over, on another road at a junction) are not a relation.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

RELATIONS = ("leader", "follower", "adjacent", "oncoming")
LEADER, FOLLOWER, ADJACENT, ONCOMING = range(4)
#: Headings more than 135 deg apart are "the other way" (ours: half-way between crossing at
#: 90 deg and head-on at 180 deg).
ONCOMING_MIN_HEADING_RAD = 0.75 * np.pi


def relative_xy(centre_xy: np.ndarray, angle_rad: np.ndarray, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(n, 2) the target's centre in the ego's vehicle frame [m]: x to the ego's right, y ahead
    (SUMO angles clockwise from north: heading (sin a, cos a), right (cos a, -sin a))."""
    d = centre_xy[target] - centre_xy[ego]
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
    # leader and follower: SUMO's relation, whatever the centres' distance
    e = [has, leader[has]]
    g = [leader[has], has]
    rel = [np.full(has.size, LEADER), np.full(has.size, FOLLOWER)]
    if m >= 2:
        ij = cKDTree(centre_xy).query_pairs(range_m, output_type="ndarray")
        pe, pg = np.concatenate([ij[:, 0], ij[:, 1]]), np.concatenate([ij[:, 1], ij[:, 0]])
        led = (leader[pe] == pg) | (leader[pg] == pe)
        pe, pg = pe[~led], pg[~led]
        adjacent = (edge[pe] == edge[pg]) & (edge[pe] >= 0) & (np.abs(lane_index[pe] - lane_index[pg]) == 1)
        turn = np.abs(np.angle(np.exp(1j * (angle_rad[pg] - angle_rad[pe]))))
        ahead = relative_xy(centre_xy, angle_rad, pe, pg)[:, 1] > 0
        oncoming = ~adjacent & (turn > ONCOMING_MIN_HEADING_RAD) & ahead
        for mask, code in ((adjacent, ADJACENT), (oncoming, ONCOMING)):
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
