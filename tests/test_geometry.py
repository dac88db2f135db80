"""Lights and face frames from SUMO poses, hand-computed (PHYSICS.md 1)."""

import numpy as np
import pytest

from vvlp_sumo.geometry import (FRONT, REAR, Vehicles, face_normals, segments_hit_boxes, to_face_frame,
                                unit_positions, vector_to_face_frame)


def car(x, y, angle_deg, length=5.0, width=1.8, inset=0.15, height=1.1):
    one = lambda v: np.array([float(v)])  # noqa: E731
    return Vehicles(one(x), one(y), np.radians(one(angle_deg)), one(length), one(width), one(height), one(inset))


@pytest.mark.parametrize("angle,front_left,front_right,rear_right,rear_left", [
    # heading north: front at y=0, left = west (-x)
    (0.0, (-0.75, 0.0), (0.75, 0.0), (0.75, -5.0), (-0.75, -5.0)),
    # heading east: left = north
    (90.0, (0.0, 0.75), (0.0, -0.75), (-5.0, -0.75), (-5.0, 0.75)),
    # heading south: left = east
    (180.0, (0.75, 0.0), (-0.75, 0.0), (-0.75, 5.0), (0.75, 5.0)),
    # heading west: left = south
    (270.0, (0.0, -0.75), (0.0, 0.75), (5.0, 0.75), (5.0, -0.75)),
])
def test_light_positions_for_the_four_headings(angle, front_left, front_right, rear_right, rear_left):
    u = unit_positions(car(0, 0, angle))[0]
    np.testing.assert_allclose(u[FRONT, 0, :2], front_left, atol=1e-12)   # RX 1 of the front face
    np.testing.assert_allclose(u[FRONT, 1, :2], front_right, atol=1e-12)
    np.testing.assert_allclose(u[REAR, 0, :2], rear_right, atol=1e-12)    # RX 1 of the rear face
    np.testing.assert_allclose(u[REAR, 1, :2], rear_left, atol=1e-12)
    assert np.all(u[..., 2] == 1.1)


def test_curved_road_pose_and_face_frame():
    """30 deg clockwise from north (a curve): hand-computed with h = (sin, cos), l = (-cos, sin)."""
    a = np.radians(30.0)
    h, l = np.array([np.sin(a), np.cos(a)]), np.array([-np.cos(a), np.sin(a)])
    u = unit_positions(car(10.0, 20.0, 30.0))[0]
    np.testing.assert_allclose(u[FRONT, 0, :2], [10, 20] + 0.75 * l, atol=1e-12)
    np.testing.assert_allclose(u[REAR, 1, :2], [10, 20] - 5 * h + 0.75 * l, atol=1e-12)
    n = face_normals(car(10.0, 20.0, 30.0))[0, FRONT]
    np.testing.assert_allclose(n, h)
    # a point 8 m ahead of RX 1 and 1.5 m toward RX 2 is at (1.5, 8) in the face frame
    p = u[FRONT, 0] + np.r_[8 * h - 1.5 * l, 0.4]
    np.testing.assert_allclose(to_face_frame(p[None, None], u[FRONT, 0][None], n[None])[0, 0],
                               [1.5, 8.0, 0.4], atol=1e-12)
    np.testing.assert_allclose(vector_to_face_frame(-h[None], n[None])[0], [0, -1], atol=1e-12)


def test_segment_box_intersection():
    centre, axis = np.array([[0.0, 5.0]]), np.array([[0.0, 1.0]])
    hl, hw = np.array([2.5]), np.array([0.9])
    hit = lambda p0, p1: segments_hit_boxes(np.array([p0], float), np.array([p1], float), centre, axis, hl, hw)[0]  # noqa: E731
    assert hit((0, 0), (0, 10))          # straight through
    assert not hit((2, 0), (2, 10))      # beside it
    assert not hit((0, 0), (0, 2.0))     # stops short of it
    assert hit((-3, 0), (3, 10))         # diagonal through the middle
