"""Vehicle lights from SUMO poses, face frames, candidate face pairs and occlusion (PHYSICS.md 1).

World frame: SUMO's network x (east), y (north) [m]. A SUMO pose is the front-bumper centre
and the angle a clockwise from north; heading h = (sin a, cos a), left l = (-cos a, sin a).

Each vehicle has two faces (FRONT with the head lights, REAR with the tail lights); each face has
two VLC units (an LED TX with a co-located receiver, A2) at +-(W/2 - inset) about the centre line
and at a height z. Unit order per face is the *receiver* order of the face frame: unit 0 (RX 1)
is on the left when looking outward along the face normal, unit 1 (RX 2) on the right. Seen as a
target, a face's TX 1 is the unit on the viewer's left, i.e. unit 1 (``TX_ORDER``).

Receiver-face frame of a face: origin at RX 1, x toward RX 2 (the right of the outward normal
n), y = n, z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import kernel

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

    @property
    def heading(self) -> np.ndarray:
        return np.stack([np.sin(self.angle_rad), np.cos(self.angle_rad)], -1)

    @property
    def left(self) -> np.ndarray:
        return np.stack([-np.cos(self.angle_rad), np.sin(self.angle_rad)], -1)

    def centre_xy(self) -> np.ndarray:
        return np.stack([self.x_m, self.y_m], -1) - self.heading * (self.length_m / 2)[:, None]


def face_normals(v: Vehicles) -> np.ndarray:
    """(n, 2 faces, 2) outward unit normals: front = heading, rear = -heading."""
    h = v.heading
    return np.stack([h, -h], axis=1)


def unit_positions(v: Vehicles) -> np.ndarray:
    """(n, 2 faces, 2 units, 3) world positions of the VLC units in receiver order."""
    s, c = np.sin(v.angle_rad), np.cos(v.angle_rad)  # heading h = (s, c), left l = (-c, s)
    half = v.width_m / 2 - v.light_inset_m
    off_x, off_y = -c * half, s * half  # half * l
    out = np.empty((len(s), 2, 2, 3))
    # front face looks along h: its left is +l.  rear face looks along -h: its left is -l.
    for face, (bx, by) in enumerate(((v.x_m, v.y_m), (v.x_m - s * v.length_m, v.y_m - c * v.length_m))):
        sign = 1.0 if face == FRONT else -1.0
        out[:, face, 0, 0], out[:, face, 0, 1] = bx + sign * off_x, by + sign * off_y
        out[:, face, 1, 0], out[:, face, 1, 1] = bx - sign * off_x, by - sign * off_y
    out[..., 2] = v.light_height_m[:, None, None]
    return out


def unit_xy(v: Vehicles, face: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """(n, 2) world position of one unit per vehicle (face and unit index per row): the same
    points as :func:`unit_positions` without computing the other seven."""
    a = v.angle_rad
    h = np.stack([np.sin(a), np.cos(a)], -1)
    left = np.stack([-np.cos(a), np.sin(a)], -1)
    rear = face == REAR
    base = np.stack([v.x_m, v.y_m], -1) - h * np.where(rear, v.length_m, 0.0)[:, None]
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


def _dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (..., 2) arrays (written out: numpy's sum over a length-2 axis is
    several times slower)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


@kernel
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
