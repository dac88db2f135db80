"""Vehicle lights from SUMO poses, face frames, candidate face pairs and occlusion (PHYSICS.md 1).

World frame: SUMO's network x (east), y (north) [m]. A SUMO pose is the front-bumper centre
and the angle a clockwise from north; heading h = (sin a, cos a), left l = (-cos a, sin a).

Each vehicle has two faces (FRONT with the head lights, REAR with the tail lights); each face has
two VLC units (an LED TX with a co-located receiver, A2) at +-(W/2 - inset) about the centre line
and at a height z. Unit order per face is the *receiver* order of the face frame: unit 0 (RX 1)
is on the left when looking outward along the face normal, unit 1 (RX 2) on the right. Seen as a
target, a face's TX 1 is the unit on the viewer's left, i.e. unit 1 (``TX_ORDER``).

Receiver-face frame of a face: origin at RX 1, x toward RX 2 (the right of the outward normal
n), y = n, z up; on a network with slopes the vehicle's own frame, pitched with the road (y the
normal tilted by the face's pitch, z = x cross y: :func:`face_pair_geometry`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .jit import inline_kernel, kernel

#: Levels of the road network (ours): two points more than ``LEVEL_SEPARATION_M`` apart in height
#: at an elevation angle steeper than ``MAX_ROAD_GRADE_DEG`` cannot be on one road surface, so a
#: deck or a tunnel's roof lies between them (SUMO's networks carry no 3D structure to test):
#: a link between them has no line of sight, and a vehicle there occludes nothing of the other
#: level. 4 m is a tunnel's or an underpass's clearance above the road (about the 4-4.5 m
#: vehicle height limit of European and US roads); 14 deg (25 %) is steeper than public
#: roads' ramps (motorway ramps up to ~6-8 %, the steepest streets ~20-25 %), so vehicles on one
#: ramp or grade keep their links.
LEVEL_SEPARATION_M = 4.0
MAX_ROAD_GRADE_DEG = 14.0

FRONT, REAR = 0, 1
FACE_NAMES = ("front", "rear")
#: Units of a face in TX order (TX 1, TX 2) for a viewer in front of the face.
TX_ORDER = (1, 0)


@dataclass(frozen=True)
class Vehicles:
    """Poses and dimensions of n vehicles at one instant (world frame)."""

    x_m: np.ndarray
    y_m: np.ndarray
    angle_rad: np.ndarray  # clockwise from north (SUMO)
    length_m: np.ndarray
    width_m: np.ndarray
    light_height_m: np.ndarray
    light_inset_m: np.ndarray
    #: ground height at the front bumper (SUMO's z) [m] and the road's slope along the heading
    #: (SUMO's, uphill positive) [rad]; None: a flat network at z = 0
    ground_z_m: np.ndarray | None = None
    slope_rad: np.ndarray | None = None

    @property
    def heading(self) -> np.ndarray:
        return np.stack([np.sin(self.angle_rad), np.cos(self.angle_rad)], -1)

    @property
    def left(self) -> np.ndarray:
        return np.stack([-np.cos(self.angle_rad), np.sin(self.angle_rad)], -1)

    @property
    def horizontal_length_m(self) -> np.ndarray:
        """The length's horizontal extent [m]: SUMO lays a vehicle along its lane, pitched with
        the road, so its rear lies length cos(slope) behind the front bumper horizontally (and
        length sin(slope) below it, :func:`face_heights_m`); the length on a flat network."""
        if self.slope_rad is None:
            return self.length_m
        return np.asarray(self.length_m, float) * np.cos(np.asarray(self.slope_rad, float))

    def centre_xy(self) -> np.ndarray:
        return np.stack([self.x_m, self.y_m], -1) - self.heading * (self.horizontal_length_m / 2)[:, None]


def face_normals(v: Vehicles) -> np.ndarray:
    """(n, 2 faces, 2) outward unit normals: front = heading, rear = -heading."""
    h = v.heading
    return np.stack([h, -h], axis=1)


def face_pitch_rad(v: Vehicles) -> np.ndarray | None:
    """(n, 2 faces) elevation of each face's outward normal [rad]: the vehicle is pitched with
    the road (SUMO's slope, uphill positive), so its front normal points up the grade by the
    slope and its rear normal down by it; None on a flat network (no slope)."""
    if v.slope_rad is None:
        return None
    s = np.asarray(v.slope_rad, float)
    return np.stack([s, -s], axis=1)


def face_heights_m(v: Vehicles) -> np.ndarray:
    """(n, 2 faces) height of each face's lights [m]: the ground z under the face plus the light
    height; the rear face lies length x sin(slope) below the front bumper on an uphill road (the
    vehicle's pitch is the road's; horizontally length x cos(slope) behind it,
    :attr:`Vehicles.horizontal_length_m`). A flat network (no z): the light height."""
    height = np.asarray(v.light_height_m, float)
    if v.ground_z_m is None:
        return np.stack([height, height], -1)
    z = np.asarray(v.ground_z_m, float) + height
    drop = 0.0 if v.slope_rad is None else np.asarray(v.length_m, float) * np.sin(np.asarray(v.slope_rad, float))
    return np.stack([z, z - drop], -1)


def unit_positions(v: Vehicles) -> np.ndarray:
    """(n, 2 faces, 2 units, 3) world positions of the VLC units in receiver order: the four
    points of :func:`unit_xy` at their face's height (:func:`face_heights_m`; the frame taken
    once for all four; one compiled pass, :func:`_unit_positions`)."""
    n = len(v.x_m)
    out = np.empty((n, 2, 2, 3))
    f = lambda a: np.ascontiguousarray(a, float)
    angle = f(v.angle_rad)
    _unit_positions(
        f(v.x_m),
        f(v.y_m),
        np.sin(angle),
        np.cos(angle),
        f(v.horizontal_length_m),
        f(v.width_m),
        f(v.light_inset_m),
        f(face_heights_m(v)),
        out,
    )
    return out


@kernel
def _unit_positions(x, y, sin_a, cos_a, length, width, inset, face_z, out):
    """:func:`_unit_xy` of every face and unit, in its order of operations (heading (sin, cos),
    left (-cos, sin)), at its face's height ``face_z`` (n, 2)."""
    for i in range(x.size):
        for face in range(2):
            back = length[i] if face == REAR else 0.0
            bx, by = x[i] - sin_a[i] * back, y[i] - cos_a[i] * back
            for unit in range(2):
                side = (-1.0 if face == REAR else 1.0) * (1.0 if unit == 0 else -1.0)
                off = side * (width[i] / 2 - inset[i])
                out[i, face, unit, 0] = bx + off * -cos_a[i]
                out[i, face, unit, 1] = by + off * sin_a[i]
                out[i, face, unit, 2] = face_z[i, face]


def unit_xy(v: Vehicles, face: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """(n, 2) world position of one unit per vehicle (face and unit index per row): the one
    definition of where the lights are (:func:`unit_positions` gives all four)."""
    return _unit_xy(v, *_vehicle_frame(v), face == REAR, unit)


def _vehicle_frame(v: Vehicles) -> tuple[np.ndarray, np.ndarray]:
    """(heading (n, 2), left (n, 2)) unit vectors of each vehicle."""
    sin_a, cos_a = np.sin(v.angle_rad), np.cos(v.angle_rad)
    return np.stack([sin_a, cos_a], -1), np.stack([-cos_a, sin_a], -1)


def _unit_xy(v: Vehicles, h: np.ndarray, left: np.ndarray, rear: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """:func:`unit_xy` in the vehicles' frame (``h``, ``left``); ``rear`` per row."""
    base = np.stack([v.x_m, v.y_m], -1) - h * np.where(rear, v.horizontal_length_m, 0.0)[:, None]
    # front face: unit 0 at +l; rear face: unit 0 at -l (each face's unit 0 is on its left)
    side = np.where(rear, -1.0, 1.0) * np.where(unit == 0, 1.0, -1.0)
    return base + (side * (v.width_m / 2 - v.light_inset_m))[:, None] * left


def to_face_frame(points_xyz: np.ndarray, origin_xyz: np.ndarray, normal_xy: np.ndarray) -> np.ndarray:
    """World points (n, ..., 3) into receiver-face frames (origin (n, 3), normal (n, 2))."""
    right = np.stack([normal_xy[:, 1], -normal_xy[:, 0]], -1)
    shape = (-1,) + (1,) * (points_xyz.ndim - 2)
    d = points_xyz - origin_xyz.reshape(shape + (3,))
    x = d[..., 0] * right[:, 0].reshape(shape) + d[..., 1] * right[:, 1].reshape(shape)
    y = d[..., 0] * normal_xy[:, 0].reshape(shape) + d[..., 1] * normal_xy[:, 1].reshape(shape)
    return np.stack([x, y, d[..., 2]], -1)


def vector_to_face_frame(vec_xy: np.ndarray, normal_xy: np.ndarray) -> np.ndarray:
    """Horizontal directions (n, 2) into face frames (normal (n, 2))."""
    right = np.stack([normal_xy[:, 1], -normal_xy[:, 0]], -1)
    return np.stack([_dot2(vec_xy, right), _dot2(vec_xy, normal_xy)], -1)


def tx1_in_face_frame(ego: Vehicles, target: Vehicles, ego_face: np.ndarray, target_face: np.ndarray) -> np.ndarray:
    """(n, 2) the target's TX 1 in the ego face's receiver frame, one (ego, target) per row:
    the points of :func:`unit_xy` through :func:`to_face_frame`; on a network with slopes in
    the ego face's pitched frame (:func:`face_pair_geometry`): y = cos p (d . n) + sin p dz
    with the lights' height difference dz (:func:`face_heights_m`)."""
    rows = np.arange(len(ego_face))
    origin = unit_xy(ego, ego_face, np.zeros_like(ego_face))  # RX 1
    normal = face_normals(ego)[rows, ego_face]
    tx1 = unit_xy(target, target_face, np.full_like(ego_face, TX_ORDER[0]))
    flat = lambda xy: np.column_stack([xy, np.zeros(len(xy))])  # (2-D: z = 0)
    xy = to_face_frame(flat(tx1), flat(origin), normal)[:, :2]
    pitch = face_pitch_rad(ego)
    if pitch is None:
        return xy
    p = pitch[rows, ego_face]
    dz = face_heights_m(target)[rows, target_face] - face_heights_m(ego)[rows, ego_face]
    return np.column_stack([xy[:, 0], np.cos(p) * xy[:, 1] + np.sin(p) * dz])


def face_to_world_xy(
    xy_face: np.ndarray, origin_xy: np.ndarray, normal_xy: np.ndarray, pitch_rad: np.ndarray | None = None
) -> np.ndarray:
    """Face-frame points (n, 2) back to the world frame (origin (n, 2), normal (n, 2)): the
    inverse of :func:`to_face_frame` in the road plane; with the faces' pitch (n,), the
    horizontal projection of a point of the pitched frame's x-y plane (y cos p along n)."""
    right = np.stack([normal_xy[:, 1], -normal_xy[:, 0]], -1)
    along = xy_face[:, 1:2] if pitch_rad is None else xy_face[:, 1:2] * np.cos(pitch_rad)[:, None]
    return origin_xy + xy_face[:, :1] * right + along * normal_xy


def _dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (..., 2) arrays (written out: numpy's sum over a length-2 axis is
    several times slower)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


@inline_kernel
def segment_hits_box(p0x, p0y, p1x, p1y, cx, cy, ux, uy, half_len, half_wid):
    """Whether the 2-D segment p0 -> p1 crosses the rectangle centred at c with unit long axis u
    and half sizes (half_len, half_wid): Liang-Barsky clipping in the box frame. False where any
    input is NaN (an unknown pose occludes nothing)."""
    dx0, dy0, dx, dy = p0x - cx, p0y - cy, p1x - p0x, p1y - p0y
    t_lo, t_hi = 0.0, 1.0
    for k in range(2):
        if k == 0:  # box frame: along u, then along v = (-u_y, u_x)
            a0, da, half = dx0 * ux + dy0 * uy, dx * ux + dy * uy, half_len
        else:
            a0, da, half = -dx0 * uy + dy0 * ux, -dx * uy + dy * ux, half_wid
        if not (np.isfinite(a0) and np.isfinite(da) and np.isfinite(half)):
            return False
        if da == 0.0:
            if abs(a0) > half:
                return False
            continue
        t1, t2 = (-half - a0) / da, (half - a0) / da
        t_lo, t_hi = max(t_lo, min(t1, t2)), min(t_hi, max(t1, t2))
    return t_lo <= t_hi


@kernel
def occluder_candidates(mid, radius, rx_mid, tx_mid, centres, known, near_m, e_pos, g_pos):
    """(pair, vehicle) candidates of :func:`occluded_links`: the vehicles ``known`` (positions
    in ``centres``) whose centre lies within ``radius[p]`` of ``mid[p]`` and within ``near_m``
    of the segment rx_mid[p] -> tx_mid[p], other than the pair's own ego and target.

    The vehicles are sorted by the square cell of side ``near_m`` they lie in (column-major
    keys); each pair scans the cells of its segment's bounding box widened by ``near_m`` (and
    cut to its disc's), one binary search per column of cells: work proportional to the pairs
    and the vehicles within a strip of the line, however large the network (cells of the
    largest radius, on a city, held hundreds of vehicles each)."""
    n, nk = mid.shape[0], known.size
    near2 = near_m * near_m  # (squared distances: no square roots)
    x0, y0, x1, y1 = np.inf, np.inf, -np.inf, -np.inf
    for q in range(nk):
        x0, y0 = min(x0, centres[known[q], 0]), min(y0, centres[known[q], 1])
        x1, y1 = max(x1, centres[known[q], 0]), max(y1, centres[known[q], 1])
    # the cells' side: the strip's half width, and no finer than 2^-20 of the extent (keys in range)
    cell = max(near_m, max(x1 - x0, y1 - y0) * 2.0**-20, 1e-9)
    nx, ny = int((x1 - x0) / cell) + 1, int((y1 - y0) / cell) + 1
    key = np.empty(nk, np.int64)
    for q in range(nk):
        key[q] = int((centres[known[q], 0] - x0) / cell) * ny + int((centres[known[q], 1] - y0) / cell)
    order = np.argsort(key)
    keys, members = key[order], known[order]
    # one pass into room for 16 candidates per pair (a queue in a city has ~8); a second one,
    # into the exact room counted, only where the first ran out
    room = 16 * n + 1024
    for _ in range(2):
        pair_of, occ = np.empty(room, np.int64), np.empty(room, np.int64)
        count = 0
        for p in range(n):
            mx, my, r = mid[p, 0], mid[p, 1], radius[p]
            ax, ay = rx_mid[p, 0], rx_mid[p, 1]
            bx, by = tx_mid[p, 0], tx_mid[p, 1]
            if not (np.isfinite(mx) and np.isfinite(my) and np.isfinite(r)):
                continue  # a pair without a pose has no occluder (NaN would not fail the tests below)
            r2 = r * r
            abx, aby = bx - ax, by - ay
            ab2 = max(abx * abx + aby * aby, 1e-12)
            # where a candidate's centre can lie: the strip's box cut to the disc's
            lo_x = max(min(ax, bx) - near_m, mx - r, x0)
            hi_x = min(max(ax, bx) + near_m, mx + r, x1)
            lo_y = max(min(ay, by) - near_m, my - r, y0)
            hi_y = min(max(ay, by) + near_m, my + r, y1)
            if lo_x > hi_x or lo_y > hi_y:
                continue
            iy_lo, iy_hi = int((lo_y - y0) / cell), min(int((hi_y - y0) / cell), ny - 1)
            for ix in range(int((lo_x - x0) / cell), min(int((hi_x - x0) / cell), nx - 1) + 1):
                last_key = ix * ny + iy_hi
                s = np.searchsorted(keys, ix * ny + iy_lo)
                while s < nk and keys[s] <= last_key:
                    o = members[s]
                    s += 1
                    if o == e_pos[p] or o == g_pos[p]:
                        continue
                    dx, dy = centres[o, 0] - mx, centres[o, 1] - my
                    if dx * dx + dy * dy > r2:
                        continue
                    acx, acy = centres[o, 0] - ax, centres[o, 1] - ay
                    f = min(max((acx * abx + acy * aby) / ab2, 0.0), 1.0)
                    ox, oy = acx - f * abx, acy - f * aby
                    if ox * ox + oy * oy > near2:
                        continue
                    if count < room:
                        pair_of[count], occ[count] = p, o
                    count += 1
        if count <= room:
            break
        room = count
    return pair_of[:count].copy(), occ[:count].copy()


@kernel
def blocked_face_links(
    units_xy,
    centre,
    axis_u,
    half_len,
    half_wid,
    k,
    m,
    e_pos,
    g_pos,
    ego_face,
    target_face,
    pair_of,
    occluder,
    tx_units,
    out,
):
    """Mark out[(i n + p) 4 + 2 rx + tx] where occluder box ``occluder[c]`` crosses link (rx, tx)
    of face pair p = ``pair_of[c]`` at instant i < k.

    Vehicles are rows i m + (position) of ``units_xy`` (k m, face, unit, 2), ``centre``,
    ``axis_u`` (unit heading) and the half sizes; the ego and target of pair p are at positions
    ``e_pos[p]``, ``g_pos[p]``; link (rx, tx) runs from the ego face's unit rx to the target
    face's unit ``tx_units[tx]``."""
    n = e_pos.shape[0]
    for i in range(k):
        base = i * m
        for c in range(pair_of.shape[0]):
            p, o = pair_of[c], base + occluder[c]
            e, g = base + e_pos[p], base + g_pos[p]
            for link in range(4):
                row = (i * n + p) * 4 + link
                if out[row]:
                    continue
                rx, tx = units_xy[e, ego_face[p], link // 2], units_xy[g, target_face[p], tx_units[link % 2]]
                if segment_hits_box(
                    rx[0],
                    rx[1],
                    tx[0],
                    tx[1],
                    centre[o, 0],
                    centre[o, 1],
                    axis_u[o, 0],
                    axis_u[o, 1],
                    half_len[o],
                    half_wid[o],
                ):
                    out[row] = True


@dataclass
class PairSet:
    """Face pairs of one instant (arrays over pairs)."""

    ego: np.ndarray  # registry indices
    target: np.ndarray
    ego_face: np.ndarray  # FRONT / REAR
    target_face: np.ndarray

    def tile(self, k: int) -> "PairSet":
        """The pairs repeated k times (instant-major rows)."""
        return PairSet(*(np.tile(a, k) for a in (self.ego, self.target, self.ego_face, self.target_face)))


def face_pair_geometry(
    units: np.ndarray,
    normals: np.ndarray,
    pairs_ego_pos: np.ndarray,
    pairs_tgt_pos: np.ndarray,
    ps: PairSet,
    pitch_rad: np.ndarray | None = None,
):
    """TX positions (n, 2, 3) and target boresight in the ego face frames, rx separation, from
    the vehicles' unit positions (m, face, unit, 3), face normals (m, face, 2) and, on a network
    with slopes, the faces' pitch (m, face) (:func:`face_pitch_rad`).

    Flat (no pitch): the frames are horizontal and the boresight is (n, 2). Pitched: each face
    frame is the vehicle's own, its y the outward normal tilted by the face's pitch, x the
    face's (horizontal) right, z = x cross y; the boresight is the target face's tilted normal
    in it, (n, 3) (:func:`_pitched_face_pair_geometry`)."""
    ef, gf = 2 * pairs_ego_pos + ps.ego_face, 2 * pairs_tgt_pos + ps.target_face
    n = len(ef)
    tx, sep = np.empty((n, 2, 3)), np.empty(n)
    args = (np.ascontiguousarray(units, float).reshape(-1, 2, 3), np.ascontiguousarray(normals, float).reshape(-1, 2))
    idx = (np.asarray(ef, np.int64), np.asarray(gf, np.int64))
    if pitch_rad is None:
        bore = np.empty((n, 2))
        _face_pair_geometry(*args, *idx, tx, bore, sep)
    else:
        bore = np.empty((n, 3))
        _pitched_face_pair_geometry(*args, np.ascontiguousarray(pitch_rad, float).reshape(-1), *idx, tx, bore, sep)
    return tx, bore, sep


@kernel
def _face_pair_geometry(face_units, face_normal, ef, gf, tx, bore, sep):
    """Per pair i, ego (vehicle, face) row ef[i], target row gf[i]: the target's units in
    TX_ORDER relative to RX 1 in the ego face frame (:func:`to_face_frame`), the target face's
    normal in it (:func:`vector_to_face_frame`) and the RX separation, in those functions'
    order of operations."""
    for i in range(ef.size):
        e, g = ef[i], gf[i]
        nx, ny = face_normal[e, 0], face_normal[e, 1]
        rx, ry = ny, -nx  # the face's right: normal x z_up
        for t in range(2):
            u = TX_ORDER[t]
            dx = face_units[g, u, 0] - face_units[e, 0, 0]
            dy = face_units[g, u, 1] - face_units[e, 0, 1]
            dz = face_units[g, u, 2] - face_units[e, 0, 2]
            tx[i, t, 0], tx[i, t, 1], tx[i, t, 2] = dx * rx + dy * ry, dx * nx + dy * ny, dz
        bx, by = face_normal[g, 0], face_normal[g, 1]
        bore[i, 0], bore[i, 1] = bx * rx + by * ry, bx * nx + by * ny
        sep[i] = np.hypot(face_units[e, 1, 0] - face_units[e, 0, 0], face_units[e, 1, 1] - face_units[e, 0, 1])


@kernel
def _pitched_face_pair_geometry(face_units, face_normal, face_pitch, ef, gf, tx, bore, sep):
    """:func:`_face_pair_geometry` in pitched face frames: with the ego face's horizontal
    normal n, pitch p (cos c, sin s): y = (c n, s), x = (n_y, -n_x, 0), z = x cross y =
    (-s n, c); the target face's normal (c_g n_g, s_g) is its boresight. On a constant grade
    both vehicles' frames are the flat road's, tilted: the TX lies in the ego's x-y plane
    (lights of equal height) as on a flat road."""
    for i in range(ef.size):
        e, g = ef[i], gf[i]
        nx, ny = face_normal[e, 0], face_normal[e, 1]
        c, s = np.cos(face_pitch[e]), np.sin(face_pitch[e])
        rx, ry = ny, -nx
        for t in range(2):
            u = TX_ORDER[t]
            dx = face_units[g, u, 0] - face_units[e, 0, 0]
            dy = face_units[g, u, 1] - face_units[e, 0, 1]
            dz = face_units[g, u, 2] - face_units[e, 0, 2]
            along = dx * nx + dy * ny
            tx[i, t, 0], tx[i, t, 1], tx[i, t, 2] = dx * rx + dy * ry, c * along + s * dz, c * dz - s * along
        cg, sg = np.cos(face_pitch[g]), np.sin(face_pitch[g])
        bx, by, bz = cg * face_normal[g, 0], cg * face_normal[g, 1], sg
        along = bx * nx + by * ny
        bore[i, 0], bore[i, 1], bore[i, 2] = bx * rx + by * ry, c * along + s * bz, c * bz - s * along
        sep[i] = np.hypot(face_units[e, 1, 0] - face_units[e, 0, 0], face_units[e, 1, 1] - face_units[e, 0, 1])


def _face_combinations(e_pos, g_pos) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The four face combinations of each vehicle pair: (e_pos, g_pos, e_face, g_face), rows by
    pair, then faces (0, 0), (0, 1), (1, 0), (1, 1)."""
    n = len(e_pos)
    ei, gi = np.repeat(np.asarray(e_pos, int), 4), np.repeat(np.asarray(g_pos, int), 4)
    return ei, gi, np.tile([0, 0, 1, 1], n), np.tile([0, 1, 0, 1], n)


def _faces_facing(v: Vehicles, units, e_pos, e_face, g_pos, g_face, reach_m: float) -> np.ndarray:
    """Per row: face ``e_face`` of vehicle ``e_pos`` and face ``g_face`` of ``g_pos`` (positions
    in ``v``; ``units``: :func:`unit_positions` of ``v``, or None) face each other (each lies
    in front of the other's face) and their middles are at most ``reach_m`` apart."""
    if units is None:
        units = unit_positions(v)
    face_mid = (0.5 * (units[:, :, 0, :2] + units[:, :, 1, :2])).reshape(-1, 2)  # (vehicle, face) rows
    normals = face_normals(v).reshape(-1, 2)
    ia, jb = 2 * e_pos + e_face, 2 * g_pos + g_face
    d = face_mid.take(jb, axis=0) - face_mid.take(ia, axis=0)
    n_e, n_g = normals.take(ia, axis=0), normals.take(jb, axis=0)
    facing = (d[:, 0] * n_e[:, 0] + d[:, 1] * n_e[:, 1] > 0) & (d[:, 0] * n_g[:, 0] + d[:, 1] * n_g[:, 1] < 0)
    return facing & (np.hypot(d[:, 0], d[:, 1]) <= reach_m)


def candidate_face_pairs(
    v: Vehicles,
    present: np.ndarray,
    equipped: np.ndarray,
    max_range_m: float,
    margin_m: float = 0.0,
    units: np.ndarray | None = None,
) -> tuple[PairSet, np.ndarray, np.ndarray]:
    """Pairs of equipped vehicles within range (plus ``margin_m`` for the motion over the
    step's instants), faces facing each other; ``units``: :func:`unit_positions` of ``v`` if
    the caller has them.

    Returns the PairSet (registry indices) and the positions of ego and target in ``v``."""
    pos_eq = np.flatnonzero(equipped)
    empty = (PairSet(*(np.zeros(0, int) for _ in range(4))), np.zeros(0, int), np.zeros(0, int))
    if pos_eq.size < 2:
        return empty
    centres = v.centre_xy()[pos_eq]
    reach = max_range_m + float(np.max(v.length_m[pos_eq])) + margin_m
    ij = cKDTree(centres).query_pairs(reach, output_type="ndarray")
    if ij.size == 0:
        return empty
    # the four face combinations (a, b) of each unordered pair (i, j), rows (pair, a, b): face a
    # of i sees face b of j exactly when face b of j sees face a of i (d -> -d flips both signs
    # exactly), so the pairs in the order (j, i) take the same test with the face axes swapped
    i_pos, j_pos, fa, fb = _face_combinations(pos_eq[ij[:, 0]], pos_eq[ij[:, 1]])
    keep_ij = _faces_facing(v, units, i_pos, fa, j_pos, fb, max_range_m + margin_m).reshape(-1, 2, 2)
    # rows in the order (i, j) then (j, i), each with faces (ego, target) = (0, 0) ... (1, 1)
    keep = np.flatnonzero(np.concatenate([keep_ij, keep_ij.transpose(0, 2, 1)]).ravel())
    e_pos, g_pos = np.concatenate([i_pos, j_pos])[keep], np.concatenate([j_pos, i_pos])[keep]
    fe, fg = np.concatenate([fa, fa])[keep], np.concatenate([fb, fb])[keep]
    return PairSet(present[e_pos], present[g_pos], fe, fg), e_pos, g_pos


def face_pairs_of(
    v: Vehicles,
    present: np.ndarray,
    e_pos: np.ndarray,
    g_pos: np.ndarray,
    max_range_m: float,
    margin_m: float = 0.0,
    units: np.ndarray | None = None,
) -> tuple[PairSet, np.ndarray, np.ndarray]:
    """The face pairs of given ordered vehicle pairs (ego ``e_pos``, target ``g_pos``: positions
    in ``v``) that :func:`candidate_face_pairs` keeps: faces facing each other, within range
    (plus ``margin_m``); the same test, without the search (a pair's faces decide the same
    either way round: d -> -d flips both signs exactly). Rows by pair, then faces (ego,
    target) = (0, 0) ... (1, 1)."""
    ei, gi, fe, fg = _face_combinations(e_pos, g_pos)
    keep = np.flatnonzero(_faces_facing(v, units, ei, fe, gi, fg, max_range_m + margin_m))
    e_keep, g_keep = ei[keep], gi[keep]
    return PairSet(present[e_keep], present[g_keep], fe[keep], fg[keep]), e_keep, g_keep


def occluded_links(
    v: Vehicles,
    units_xyz: np.ndarray,
    k: int,
    ps: PairSet,
    e_pos: np.ndarray,
    g_pos: np.ndarray,
    margin_m: float,
) -> np.ndarray:
    """(k n, 2, 2) [rx, tx] per instant (instant-major): True where another vehicle's footprint
    crosses the line of sight at that instant.

    ``v`` holds the present vehicles at the step's k instants (k m rows, instant-major; pair
    vehicles at positions ``e_pos``, ``g_pos`` of each instant's block), ``units_xyz`` their
    unit positions. Occluder candidates of each pair come from the vehicles near it at the
    step's last instant (its four links lie within the hull of the two faces; distances widened
    by ``margin_m`` for the step's motion: :func:`occluder_candidates`); each instant then tests
    its own segments against its own boxes."""
    m, n = len(v.x_m) // k, len(ps.ego)
    units = units_xyz[..., :2]  # (k m, face, unit, 2)
    centres, heading = v.centre_xy(), v.heading
    last = (k - 1) * m
    face_units = units.reshape(-1, 2, 2)  # (vehicle, face) rows
    rx_l, tx_l = (
        face_units.take(2 * (last + e_pos) + ps.ego_face, 0),
        face_units.take(2 * (last + g_pos) + ps.target_face, 0),
    )
    rx_mid, tx_mid = 0.5 * (rx_l[:, 0] + rx_l[:, 1]), 0.5 * (tx_l[:, 0] + tx_l[:, 1])
    mid = 0.5 * (rx_mid + tx_mid)
    seg = tx_l[:, None, :, :] - rx_l[:, :, None, :]
    half_diag = 0.5 * float(np.max(np.hypot(v.length_m, v.width_m)))
    radius = 0.5 * np.hypot(seg[..., 0], seg[..., 1]).reshape(n, 4).max(axis=1) + half_diag + margin_m
    known = np.flatnonzero(np.isfinite(centres[last:]).all(-1))  # vehicles with a pose at the end
    if n == 0 or known.size == 0:
        return np.zeros((k * n, 2, 2), bool)
    # a box can only cross a link if its centre is within the pair's radius of the middle and
    # near the line between the two face centres (the links stay within half a face width of
    # it; the margin covers the step's motion)
    near_m = half_diag + 0.5 * float(np.max(v.width_m)) + margin_m
    f = lambda a: np.ascontiguousarray(a, float)
    pair_of, occ = occluder_candidates(
        f(mid), f(radius), f(rx_mid), f(tx_mid), f(centres[last:]), known, near_m, e_pos, g_pos
    )
    if v.ground_z_m is not None and pair_of.size:  # a vehicle on a deck above hides nothing below
        z = np.asarray(v.ground_z_m, float)[last:]
        keep = same_level(z[occ], 0.5 * (z[e_pos[pair_of]] + z[g_pos[pair_of]]))
        pair_of, occ = pair_of[keep], occ[keep]
    blocked = np.zeros(k * n * 4, bool)
    blocked_face_links(
        f(units),
        f(centres),
        f(heading),
        f(v.horizontal_length_m / 2),
        f(v.width_m / 2),
        k,
        m,
        e_pos,
        g_pos,
        ps.ego_face,
        ps.target_face,
        pair_of,
        occ,
        np.asarray(TX_ORDER),
        blocked,
    )
    return blocked.reshape(-1, 2, 2)


def link_ends_xy(
    units_xyz: np.ndarray, k: int, e_pos: np.ndarray, g_pos: np.ndarray, ego_face: np.ndarray, target_face: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The 2-D ends (k n 4, 2) [m] of the links of n face pairs at k instants (rows (instant,
    pair, 2 rx + tx), the order of :func:`occluded_links`): ``units_xyz`` (k m, face, unit, 3)
    the vehicles' unit positions (instant-major), the pairs' ego and target at positions
    ``e_pos``, ``g_pos`` of each instant's block. Returns the receiver ends, then the TX ends."""
    m = len(units_xyz) // k
    u = np.asarray(units_xyz)[..., :2].reshape(k, m, 2, 2, 2)
    i = np.arange(k)[:, None, None]
    rx_unit = np.array([0, 0, 1, 1])[None, None, :]
    tx_unit = np.asarray(TX_ORDER)[[0, 1, 0, 1]][None, None, :]
    rx = u[i, e_pos[None, :, None], ego_face[None, :, None], rx_unit]
    tx = u[i, g_pos[None, :, None], target_face[None, :, None], tx_unit]
    return rx.reshape(-1, 2), tx.reshape(-1, 2)


def separated_levels(
    tx_xyz_m: np.ndarray, rx_separation_m: np.ndarray, pitch_rad: np.ndarray | None = None
) -> np.ndarray:
    """(n, 2 rx, 2 tx) True where a link's ends lie on different levels of the road network
    (:data:`LEVEL_SEPARATION_M`, :data:`MAX_ROAD_GRADE_DEG`): ``tx_xyz_m`` (n, 2 tx, 3) the TXs in
    the receiver-face frame (origin RX 1, RX 2 at (L, 0, 0)), ``rx_separation_m`` (n,) L and, in
    frames pitched with the road (:func:`face_pair_geometry`), the ego faces' pitch (n,): the
    levels are the world's, so y and z are turned back about the (horizontal) x axis to the
    horizontal distance along the normal and the height difference."""
    tx = np.asarray(tx_xyz_m, float)
    along, dz = tx[..., 1], tx[..., 2]
    if pitch_rad is not None:
        c, s = np.cos(pitch_rad)[:, None], np.sin(pitch_rad)[:, None]
        along, dz = c * along - s * dz, s * along + c * dz
    out = np.empty(tx.shape[:1] + (2, 2), bool)
    for rx, x0 in enumerate((0.0, 1.0)):  # both receivers of a face share its height
        dh = np.hypot(tx[..., 0] - x0 * np.asarray(rx_separation_m, float)[:, None], along)
        out[:, rx] = different_levels(dh, dz)
    return out


def different_levels(horizontal_m: np.ndarray, dz_m: np.ndarray) -> np.ndarray:
    """Whether two points ``horizontal_m`` apart horizontally and ``dz_m`` in height lie on
    different levels of the road network (:data:`LEVEL_SEPARATION_M`, :data:`MAX_ROAD_GRADE_DEG`)."""
    dz = np.abs(np.asarray(dz_m, float))
    return (dz > LEVEL_SEPARATION_M) & (dz > np.asarray(horizontal_m, float) * np.tan(np.radians(MAX_ROAD_GRADE_DEG)))


def same_level(z_a_m: np.ndarray, z_b_m: np.ndarray) -> np.ndarray:
    """Whether ground heights ``z_a_m`` and ``z_b_m`` [m] can be one level: within
    :data:`LEVEL_SEPARATION_M` (an occluder counts for the links at its level only)."""
    return np.abs(np.asarray(z_a_m, float) - np.asarray(z_b_m, float)) <= LEVEL_SEPARATION_M
