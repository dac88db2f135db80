"""Lights and face frames from SUMO poses, hand-computed (PHYSICS.md 1)."""

import numpy as np
import pytest

from vvlp_sumo.geometry import (
    FRONT,
    REAR,
    Vehicles,
    candidate_face_pairs,
    face_normals,
    face_pairs_of,
    occluder_candidates,
    segment_hits_box,
    to_face_frame,
    unit_positions,
    unit_xy,
    vector_to_face_frame,
)


def car(x, y, angle_deg, length=5.0, width=1.8, inset=0.15, height=1.1):
    one = lambda v: np.array([float(v)])
    return Vehicles(one(x), one(y), np.radians(one(angle_deg)), one(length), one(width), one(height), one(inset))


@pytest.mark.parametrize(
    "angle,front_left,front_right,rear_right,rear_left",
    [
        # heading north: front at y=0, left = west (-x)
        (0.0, (-0.75, 0.0), (0.75, 0.0), (0.75, -5.0), (-0.75, -5.0)),
        # heading east: left = north
        (90.0, (0.0, 0.75), (0.0, -0.75), (-5.0, -0.75), (-5.0, 0.75)),
        # heading south: left = east
        (180.0, (0.75, 0.0), (-0.75, 0.0), (-0.75, 5.0), (0.75, 5.0)),
        # heading west: left = south
        (270.0, (0.0, -0.75), (0.0, 0.75), (5.0, 0.75), (5.0, -0.75)),
    ],
)
def test_light_positions_for_the_four_headings(angle, front_left, front_right, rear_right, rear_left):
    u = unit_positions(car(0, 0, angle))[0]
    np.testing.assert_allclose(u[FRONT, 0, :2], front_left, atol=1e-12)  # RX 1 of the front face
    np.testing.assert_allclose(u[FRONT, 1, :2], front_right, atol=1e-12)
    np.testing.assert_allclose(u[REAR, 0, :2], rear_right, atol=1e-12)  # RX 1 of the rear face
    np.testing.assert_allclose(u[REAR, 1, :2], rear_left, atol=1e-12)
    assert np.all(u[..., 2] == 1.1)


def test_curved_road_pose_and_face_frame():
    """30 deg clockwise from north (a curve): hand-computed with h = (sin, cos), l = (-cos, sin)."""
    a = np.radians(30.0)
    h, left = np.array([np.sin(a), np.cos(a)]), np.array([-np.cos(a), np.sin(a)])
    u = unit_positions(car(10.0, 20.0, 30.0))[0]
    np.testing.assert_allclose(u[FRONT, 0, :2], [10, 20] + 0.75 * left, atol=1e-12)
    np.testing.assert_allclose(u[REAR, 1, :2], [10, 20] - 5 * h + 0.75 * left, atol=1e-12)
    n = face_normals(car(10.0, 20.0, 30.0))[0, FRONT]
    np.testing.assert_allclose(n, h)
    # a point 8 m ahead of RX 1 and 1.5 m toward RX 2 is at (1.5, 8) in the face frame
    p = u[FRONT, 0] + np.r_[8 * h - 1.5 * left, 0.4]
    np.testing.assert_allclose(
        to_face_frame(p[None, None], u[FRONT, 0][None], n[None])[0, 0], [1.5, 8.0, 0.4], atol=1e-12
    )
    np.testing.assert_allclose(vector_to_face_frame(-h[None], n[None])[0], [0, -1], atol=1e-12)


def test_segment_box_intersection():
    # a box centred at (0, 5), long axis along +y, 5 m x 1.8 m
    hit = lambda p0, p1: segment_hits_box(*p0, *p1, 0.0, 5.0, 0.0, 1.0, 2.5, 0.9)
    assert hit((0, 0), (0, 10))  # straight through
    assert not hit((2, 0), (2, 10))  # beside it
    assert not hit((0, 0), (0, 2.0))  # stops short of it
    assert hit((-3, 0), (3, 10))  # diagonal through the middle
    assert hit((0.5, 4.0), (0.5, 6.0))  # inside it
    assert not hit((-5, 5), (-1, 5))  # along its short axis, stops short
    assert not hit((np.nan, 0), (0, 10))  # unknown pose: no occlusion


def test_single_unit_positions_match_all_units():
    """unit_xy (one light per vehicle) gives exactly the points unit_positions gives."""
    rng = np.random.default_rng(3)
    n = 40
    v = Vehicles(
        rng.normal(0, 100, n),
        rng.normal(0, 100, n),
        rng.uniform(-7, 7, n),
        rng.uniform(4, 12, n),
        rng.uniform(1.6, 2.5, n),
        np.full(n, 1.1),
        rng.uniform(0.1, 0.3, n),
    )
    every = unit_positions(v)
    face, unit = rng.integers(0, 2, n), rng.integers(0, 2, n)
    np.testing.assert_array_equal(unit_xy(v, face, unit), every[np.arange(n), face, unit, :2])


def test_follow_period_maximum_is_exact_across_a_sumo_step():
    """The paper's max error over [t, t + T] from the period's ends and the SUMO snapshot inside
    equals the maximum over a dense sampling when the target, first faster than the ego, brakes
    at that snapshot: the relative path turns back there and the maximum is at the kink."""
    from vvlp_sumo.config import preset
    from vvlp_sumo.cosim.history import PoseHistory, Registry, Snapshot
    from vvlp_sumo.cosim.plugin import VlpPlugin
    from vvlp_sumo.geometry import PairSet, face_pair_geometry

    reg = Registry()
    ego, tgt = reg.add("ego", 5.0, 1.8, 1.1, 0.15, True), reg.add("tgt", 5.0, 1.8, 1.1, 0.15, True)
    hist = PoseHistory(reg, keep=8)
    idx = np.array([ego, tgt])
    for t, y_tgt in ((0.0, 20.0), (0.1, 23.5), (0.2, 26.0)):  # ego 30 m/s; target 35, then 25 m/s
        hist.push(Snapshot(t, idx, np.array([0.0, 0.5]), np.array([30.0 * t, y_tgt]), np.zeros(2), np.zeros(2)))
    plugin = VlpPlugin(preset("physics"), [], hist, seed=0)
    ps = PairSet(np.array([ego]), np.array([tgt]), np.array([FRONT]), np.array([REAR]))
    t0 = np.array([0.095])
    follow, _ = plugin._follow_truth({"pairs": ps, "time_s": t0})  # (1, k, 2)
    est = np.array([0.3, 14.0])  # some fix of TX 1
    sampled = np.max(np.hypot(*(follow[0] - est).T))
    dense_t = np.linspace(t0[0], t0[0] + plugin.period_s, 2001)
    v = hist.vehicles_at(np.concatenate([dense_t, dense_t]), np.repeat(idx, dense_t.size))
    m = dense_t.size
    rep = PairSet(*(np.repeat(a, m) for a in (ps.ego, ps.target, ps.ego_face, ps.target_face)))
    tx, _, _ = face_pair_geometry(unit_positions(v), face_normals(v), np.arange(m), m + np.arange(m), rep)
    dense = np.max(np.hypot(*(tx[:, 0, :2] - est).T))
    assert follow.shape[1] == 3  # both ends and the snapshot at 0.1 s
    np.testing.assert_allclose(sampled, dense, rtol=1e-12)
    # the snapshot is where the maximum is: the ends alone would miss it
    assert np.max(np.hypot(*(follow[0, :2] - est).T)) < dense - 1e-3


def test_face_frame_round_trip():
    """face_to_world_xy inverts to_face_frame (random poses and points, road plane)."""
    from vvlp_sumo.geometry import face_to_world_xy

    rng = np.random.default_rng(4)
    n = 50
    a = rng.uniform(-np.pi, np.pi, n)
    normal = np.column_stack([np.sin(a), np.cos(a)])
    origin = np.column_stack([rng.uniform(-100, 100, (n, 2)), np.zeros(n)])
    points = np.column_stack([rng.uniform(-100, 100, (n, 2)), np.zeros(n)])
    face = to_face_frame(points, origin, normal)
    np.testing.assert_allclose(face_to_world_xy(face[:, :2], origin[:, :2], normal), points[:, :2], atol=1e-9)
    # and the face frame is right-handed the documented way: y along the normal, x to its right
    ahead = origin[:, :2] + 3.0 * normal
    np.testing.assert_allclose(
        to_face_frame(np.column_stack([ahead, np.zeros(n)]), origin, normal)[:, :2],
        np.tile([0.0, 3.0], (n, 1)),
        atol=1e-9,
    )


@pytest.mark.parametrize("link_m,width_m", [(60.0, 40.0), (3.0, 2000.0)])
def test_occluder_candidates_are_every_vehicle_within_both_distances(link_m, width_m):
    """The grid search of occluder candidates finds exactly the (pair, vehicle) combinations a
    brute-force test over all of them finds (within the pair's radius of its middle, within
    near_m of its face-centre segment, not its own ego or target), wherever the pairs lie
    relative to the grid (middles outside the vehicles' bounding box included), with cells set
    by the largest radius (long links on a road) or by the area per vehicle (short links spread
    over a wide network)."""
    rng = np.random.default_rng(5)
    centres = np.column_stack([rng.uniform(-300, 900, 400), rng.uniform(-width_m, width_m, 400)])
    known = np.sort(rng.choice(400, 350, replace=False))
    e, g = rng.integers(0, 400, 120), rng.integers(0, 400, 120)
    rx_mid = centres[e] + rng.normal(0, 1, (120, 2))
    tx_mid = rx_mid + rng.uniform(-link_m, link_m, (120, 2))
    rx_mid[:5] += [1500.0, 0.0]  # pairs beyond the vehicles' extent: only what is near them
    tx_mid[:5] += [1500.0, 0.0]
    mid = 0.5 * (rx_mid + tx_mid)
    # and vehicles along some of the pairs' lines, out to their ends (short links have
    # neighbours too, long ones near their far ends)
    p, f = rng.integers(0, 120, 200), rng.uniform(-0.1, 1.1, (200, 1))
    along = rx_mid[p] + f * (tx_mid[p] - rx_mid[p]) + rng.normal(0, 2, (200, 2))
    centres = np.concatenate([centres, along])
    known = np.concatenate([known, 400 + np.arange(200)])
    radius = 0.5 * np.hypot(*(tx_mid - rx_mid).T) + rng.uniform(2, 8, 120)
    near_m = 4.0
    mid[7] = radius[8] = np.nan  # pairs without a pose: no candidates (and no search over every cell)
    pair_of, occ = occluder_candidates(mid, radius, rx_mid, tx_mid, centres, known, near_m, e, g)
    ab, ac = tx_mid[:, None] - rx_mid[:, None], centres[known][None] - rx_mid[:, None]
    f = np.clip((ac * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    off = np.hypot(*(ac - f[..., None] * ab).transpose(2, 0, 1))
    within = np.hypot(*(centres[known][None] - mid[:, None]).transpose(2, 0, 1)) <= radius[:, None]
    own = (known[None] == e[:, None]) | (known[None] == g[:, None])
    p, q = np.nonzero(within & (off <= near_m) & ~own)
    assert len(p) > 50  # the case is not empty
    assert sorted(zip(pair_of.tolist(), occ.tolist())) == sorted(zip(p.tolist(), known[q].tolist()))


def test_occluder_candidates_beyond_the_first_pass_room_are_all_kept():
    """A pair with more candidates than the kernel's first-pass room (16 per pair plus 1024: a
    jammed ramp's queue along one long link) gets every one of them, from its counted second
    pass: none dropped, none repeated."""
    rng = np.random.default_rng(11)
    rx_mid, tx_mid = np.array([[0.0, 0.0]]), np.array([[100.0, 0.0]])
    centres = np.column_stack([rng.uniform(0, 100, 3000), rng.uniform(-2, 2, 3000)])
    known, e, g = np.arange(3000), np.array([0]), np.array([1])
    mid, radius = 0.5 * (rx_mid + tx_mid), np.array([60.0])
    pair_of, occ = occluder_candidates(mid, radius, rx_mid, tx_mid, centres, known, 4.0, e, g)
    assert sorted(occ.tolist()) == list(range(2, 3000))
    assert (pair_of == 0).all()


def test_face_pairs_of_given_vehicle_pairs_are_the_searched_candidates_among_them():
    """The face pairs of given ordered vehicle pairs (a study's relations, no search) are exactly
    the candidates the k-d tree search keeps for those pairs: the same face test either way
    round, for pairs in range, out of range and of one vehicle with itself left out."""
    rng = np.random.default_rng(3)
    n = 300
    v = Vehicles(rng.uniform(0, 400, n), rng.uniform(0, 60, n), rng.uniform(0, 2 * np.pi, n),
                 rng.uniform(4, 12, n), np.full(n, 1.8), np.full(n, 1.1), np.full(n, 0.15))  # fmt: skip
    present = 1000 + np.arange(n)  # registry indices
    ps, _, _ = candidate_face_pairs(v, present, np.ones(n, bool), 50.0, 2.0)
    searched = set(zip(ps.ego.tolist(), ps.target.tolist(), ps.ego_face.tolist(), ps.target_face.tolist()))
    e_pos, g_pos = rng.integers(0, n, 3000), rng.integers(0, n, 3000)
    e_pos, g_pos = e_pos[e_pos != g_pos], g_pos[e_pos != g_pos]
    given, ge, gg = face_pairs_of(v, present, e_pos, g_pos, 50.0, 2.0)
    assert (present[ge] == given.ego).all() and (present[gg] == given.target).all()
    got = list(zip(given.ego.tolist(), given.target.tolist(), given.ego_face.tolist(), given.target_face.tolist()))
    wanted = set(zip(present[e_pos].tolist(), present[g_pos].tolist()))
    assert len(got) > 100 and set(got) == {p for p in searched if (p[0], p[1]) in wanted}
