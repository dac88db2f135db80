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

FRONT, REAR = 0, 1
FACE_NAMES = ("front", "rear")
#: Units of a face in TX order (TX 1, TX 2) for a viewer in front of the face.
TX_ORDER = (1, 0)


@dataclass(frozen=True)
class Vehicles:
    """Poses and dimensions of n vehicles at one instant (world frame)."""

    x_m: np.ndarray
    y_m: np.ndarray
    angle_rad: np.ndarray       # clockwise from north (SUMO)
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
    h, l = v.heading, v.left
    front = np.stack([v.x_m, v.y_m], -1)
    rear = front - h * v.length_m[:, None]
    off = (v.width_m / 2 - v.light_inset_m)[:, None] * l
    # front face looks along h: its left is +l.  rear face looks along -h: its left is -l.
    xy = np.stack([np.stack([front + off, front - off], 1), np.stack([rear - off, rear + off], 1)], 1)
    z = np.broadcast_to(v.light_height_m[:, None, None, None], xy.shape[:-1] + (1,))
    return np.concatenate([xy, z], axis=-1)


def unit_xy(v: Vehicles, face: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """(n, 2) world position of one unit per vehicle (face and unit index per row): the same
    points as :func:`unit_positions` without computing the other seven."""
    a = v.angle_rad
    h = np.stack([np.sin(a), np.cos(a)], -1)
    l = np.stack([-np.cos(a), np.sin(a)], -1)
    rear = face == REAR
    base = np.stack([v.x_m, v.y_m], -1) - h * np.where(rear, v.length_m, 0.0)[:, None]
    # front face: unit 0 at +l; rear face: unit 0 at -l (each face's unit 0 is on its left)
    side = np.where(rear, -1.0, 1.0) * np.where(unit == 0, 1.0, -1.0)
    return base + (side * (v.width_m / 2 - v.light_inset_m))[:, None] * l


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


def segments_hit_boxes(p0: np.ndarray, p1: np.ndarray, centre: np.ndarray, axis_u: np.ndarray,
                       half_len: np.ndarray, half_wid: np.ndarray) -> np.ndarray:
    """Whether 2-D segments p0->p1 (m, 2) cross oriented rectangles (m rows, one box each):
    centre (m, 2), unit long axis (m, 2), half sizes (m,). Liang-Barsky clipping in box frame."""
    axis_v = np.stack([-axis_u[:, 1], axis_u[:, 0]], -1)
    d0, d = p0 - centre, p1 - p0
    a0 = np.stack([_dot2(d0, axis_u), _dot2(d0, axis_v)], -1)
    da = np.stack([_dot2(d, axis_u), _dot2(d, axis_v)], -1)
    half = np.stack([half_len, half_wid], -1)
    t_lo, t_hi = np.zeros(len(p0)), np.ones(len(p0))
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(2):
            inv = 1.0 / da[:, k]
            t1, t2 = (-half[:, k] - a0[:, k]) * inv, (half[:, k] - a0[:, k]) * inv
            lo, hi = np.minimum(t1, t2), np.maximum(t1, t2)
            parallel = da[:, k] == 0
            inside = np.abs(a0[:, k]) <= half[:, k]
            lo = np.where(parallel, np.where(inside, -np.inf, np.inf), lo)
            hi = np.where(parallel, np.where(inside, np.inf, -np.inf), hi)
            t_lo, t_hi = np.maximum(t_lo, lo), np.minimum(t_hi, hi)
    return t_lo <= t_hi
