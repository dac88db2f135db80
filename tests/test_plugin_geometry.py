"""The per-instant pipeline (:class:`vvlp_sumo.cosim.plugin.VlpPlugin`) on synthetic poses: where
occlusion, the receiver's FoV and the pair search decide, on geometry built so that they do.

Poses are SUMO's (front-bumper centre, angle clockwise from north); vehicles 5 m x 1.8 m with
lights 0.15 m inside the sides, i.e. 0.75 m either side of the centre line.
"""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.history import PoseHistory, Registry, Snapshot
from vvlp_sumo.cosim.plugin import VlpPlugin
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.reasons import Reason

LENGTH_M, WIDTH_M, INSET_M, HEIGHT_M = 5.0, 1.8, 0.15, 1.1
HALF_LIGHTS_M = WIDTH_M / 2 - INSET_M
FOV_DEG = preset("physics").qrx.usable_fov_deg
LENS_FOV_DEG = preset("physics").qrx.lens_fov_deg
MAX_RANGE_M = preset("physics").qrx.max_range_m


def pipeline(vehicles, step_s=0.1, methods="direct_bearing", overrides=None, z_m=None, slope_deg=None, **plugin_kw):
    """A plugin over vehicles given as (id, x, y, vx, vy) at t = 0 [m, m/s], all heading north
    (angle 0) and moving at constant velocity over one SUMO step, optionally at ground heights
    ``z_m`` [m] on roads of slope ``slope_deg`` (a network with z), the plugin built with
    ``plugin_kw`` (:class:`VlpPlugin`'s keywords); returns (plugin, registry
    indices, VLP instants of the step)."""
    reg = Registry()
    idx = np.array([reg.add(v[0], LENGTH_M, WIDTH_M, HEIGHT_M, INSET_M, True) for v in vehicles])
    hist = PoseHistory(reg, keep=8)
    xy0 = np.array([v[1:3] for v in vehicles], float)
    vel = np.array([v[3:5] for v in vehicles], float)
    height = ()
    if z_m is not None:
        slope = np.radians(np.zeros(len(idx)) if slope_deg is None else np.asarray(slope_deg, float))
        height = (np.asarray(z_m, float), slope)
    for t in (0.0, step_s):
        xy = xy0 + vel * t
        speed = np.hypot(vel[:, 0], vel[:, 1])
        hist.push(Snapshot(t, idx, xy[:, 0], xy[:, 1], np.zeros(len(idx)), speed, *height))
    cfg = preset("physics").replace({"daylight.condition": "night", **(overrides or {})})
    plugin = VlpPlugin(cfg, get_methods(methods), hist, seed=0, **plugin_kw)
    period = plugin.period_s
    times = np.arange(1, int(round(step_s / period)) + 1) * period
    return plugin, idx, times


def seen_pairs(plugin, reg_idx, ids):
    """(ego id, target id) pairs with a measured link at the latest instant."""
    ps = plugin.current["pairs"]
    return {(ids[list(reg_idx).index(e)], ids[list(reg_idx).index(g)]) for e, g in zip(ps.ego, ps.target)}


@pytest.mark.parametrize("occluder_x_m,blocked", [(0.0, True), (3.5, False), (None, False)])
def test_a_vehicle_between_two_in_range_blocks_their_links(occluder_x_m, blocked):
    """Ego and target 20 m apart bumper to bumper in one lane, well within range: a third
    (unequipped) vehicle between them blocks all their links; in the next lane, or absent, it
    does not, and both see each other (follower front RX <- tail lights, leader rear RX <-
    head lights)."""
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, 25.0, 0.0, 0.0)]
    if occluder_x_m is not None:
        cars.append(("occluder", occluder_x_m, 15.0, 0.0, 0.0))  # spans y = 10..15 m
    plugin, idx, times = pipeline(cars)
    counts = plugin.estimate(times, idx, np.array([c[0] != "occluder" for c in cars]))
    ids = [c[0] for c in cars]
    if blocked:
        assert counts == [0] * len(times)  # in range, facing: only the occluder hides them
    else:
        assert counts == [2] * len(times)
        assert seen_pairs(plugin, idx, ids) == {("ego", "target"), ("target", "ego")}
        m = plugin.current["measurements"]
        assert (m.bearing_reason == Reason.OK).all() and (m.range_reason == Reason.OK).all()


def test_links_exist_just_inside_the_fov_edge_and_not_just_outside():
    """Targets in the next lane (3.5 m to the right) just ahead of each ego, at gaps that put
    each of the four links on either side of the usable bearing FoV edge (53 deg) and of the
    lens FoV (60 deg): every link within 0.3 deg inside 53 deg has a bearing and a range; between
    the two edges a range but no bearing (OUT_OF_FOV); beyond 0.3 deg outside 60 deg neither.
    Pairs sit 300 m apart so that they do not see one another."""
    gaps = np.linspace(1.2, 4.4, 33)
    cars = []
    for k, gap in enumerate(gaps):
        x0 = 300.0 * k
        cars += [(f"ego{k}", x0, 0.0, 0.0, 0.0), (f"tgt{k}", x0 + 3.5, gap + LENGTH_M, 0.0, 0.0)]
    plugin, idx, times = pipeline(cars)
    plugin.estimate(times, idx, np.ones(len(idx), bool))
    ids = [c[0] for c in cars]
    ps, m = plugin.current["pairs"], plugin.current["measurements"]
    inside = between = outside = 0
    for row, (e, g) in enumerate(zip(ps.ego, ps.target)):
        ego, tgt = ids[list(idx).index(e)], ids[list(idx).index(g)]
        if not (ego.startswith("ego") and tgt.startswith("tgt") and ps.ego_face[row] == 0):
            continue
        gap = gaps[int(ego[3:])]
        # face frame of the ego's front: RX 1 on its left (x = -0.75), x to the right; the
        # target's TX 1 is its left tail light as seen from behind (x = 3.5 - 0.75)
        for rx, rx_x in enumerate((-HALF_LIGHTS_M, HALF_LIGHTS_M)):
            for tx, tx_x in enumerate((3.5 - HALF_LIGHTS_M, 3.5 + HALF_LIGHTS_M)):
                theta_deg = np.degrees(np.arctan2(tx_x - rx_x, gap))
                if theta_deg < FOV_DEG - 0.3:
                    inside += 1
                    assert np.isfinite(m.bearing_rad[row, rx, tx]) and np.isfinite(m.range_m[row, rx, tx]), theta_deg
                elif FOV_DEG + 0.3 < theta_deg < LENS_FOV_DEG - 0.3:
                    between += 1
                    assert m.bearing_reason[row, rx, tx] == Reason.OUT_OF_FOV, theta_deg
                    assert np.isnan(m.bearing_rad[row, rx, tx]) and np.isfinite(m.range_m[row, rx, tx]), theta_deg
                elif theta_deg > LENS_FOV_DEG + 0.3:
                    outside += 1
                    assert m.range_reason[row, rx, tx] == Reason.OUT_OF_FOV, theta_deg
                    assert np.isnan(m.bearing_rad[row, rx, tx]) and np.isnan(m.range_m[row, rx, tx])
    assert inside >= 20 and between >= 10 and outside >= 10  # every side of both edges is exercised


def test_pair_search_reaches_lights_in_range_behind_long_vehicles():
    """The k-d tree works on vehicle centres, which lie half a length behind the lights: a target
    whose tail lights are 48 m ahead of the ego's head lights (in range) has its centre 53 m from
    the ego's; it is found."""
    gap = MAX_RANGE_M - 2.0
    plugin, idx, times = pipeline([("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, gap + LENGTH_M, 0.0, 0.0)])
    counts = plugin.estimate(times, idx, np.ones(2, bool))
    assert counts == [2] * len(times)


def test_pair_search_covers_the_motion_within_a_sumo_step():
    """The pairs are searched once per SUMO step at its last instant; a target pulling away at
    60 m/s relative speed leaves the range during the step (in range at its first 10 ms instants,
    out at its last). The search margin covers the motion, so the early instants have the pair."""
    gap0 = MAX_RANGE_M - 1.5  # 48.5 m at t = 0; +0.6 m per 10 ms
    plugin, idx, times = pipeline([("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, gap0 + LENGTH_M, 0.0, 60.0)])
    counts = plugin.estimate(times, idx, np.ones(2, bool))
    gaps = gap0 + 60.0 * times
    in_range = gaps < MAX_RANGE_M - 0.7  # a window's motion (0.6 m) away from the edge
    out_range = gaps > MAX_RANGE_M + 0.7
    assert in_range.any() and out_range.any()
    assert all(c == 2 for c, ok in zip(counts, in_range) if ok)
    assert all(c == 0 for c, out in zip(counts, out_range) if out)


def running_fix_run(overrides):
    """One SUMO step (10 VLP instants) of a target 10 m ahead moving sideways at 20 m/s relative to
    the ego (0.2 m per 10 ms: a baseline the running fixes can use), night, under the physics
    preset with ``overrides``; the finalised estimates table."""
    plugin, idx, times = pipeline(
        [("ego", 0.0, 0.0, 0.0, 0.0), ("target", -1.0, 15.0, 20.0, 0.0)],
        methods="running_bearing,running_range",
        overrides=overrides,
    )
    plugin.estimate(times, idx, np.ones(2, bool))
    est = plugin.finalize(times[-1], ["ego", "target"], force=True).frame()
    return est[(est.ego == "ego") & (est.target == "target")].sort_values(["method", "time_s"])


def test_running_fixes_follow_the_configured_conventions():
    """The plugin's running-fix inputs come from the pair stage with every positioning setting:
    from +x (physics) the fixes are cm-level; the survey's angle from +y (fed to the same
    formulas) turns a sideways displacement into a forward one and the fixes go metres off; the
    survey's interval-end displacement equals the measurement-instant one for constant velocity
    (the interval end of the step's last instant lies beyond the latest SUMO snapshot and is
    extrapolated); 'odd' leaves running fixes at odd interval indices only."""
    physics = running_fix_run({})
    ok = physics[physics.reason == Reason.OK]
    # 9 of 10 instants per method have a predecessor; errors at their bound (0.14-0.27 m here)
    # plus the 10 cm the target moves in the half window between the fix's instant and the truth's
    assert len(ok) >= 16 and ok.error_m.median() < 0.5
    from_y = running_fix_run({"positioning.running_fix_angle": "survey_from_y"})
    assert np.nanmedian(from_y.error_m) > 10 * ok.error_m.median()  # measured 9.5 and 14 m
    ends = running_fix_run({"positioning.running_fix_displacement": "survey_interval_ends"})
    np.testing.assert_allclose(ends.x_est_m, physics.x_est_m, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ends.reason, physics.reason)
    odd = running_fix_run({"positioning.running_fix_every": "odd"})
    index = np.rint((odd.time_s - 0.01) * 100).astype(int)  # window [t - 10 ms, t]: interval t / T - 1
    assert (odd.reason[index % 2 == 0] == Reason.NO_SECOND_LINK).all()
    assert (odd.reason[index % 2 == 1] == Reason.OK).sum() >= 8


def tracked_run(duration_s=3.0, methods="hybrid,hybrid_tracked,fused,fused_tracked"):
    """A target 12 m ahead closing at 2 m/s while drifting 1 m/s sideways (constant velocity),
    stepped like a SUMO run (0.1 s steps, VLP at 100 Hz), night; the ego's estimates of it."""
    reg = Registry()
    idx = np.array([reg.add(v, LENGTH_M, WIDTH_M, HEIGHT_M, INSET_M, True) for v in ("ego", "target")])
    hist = PoseHistory(reg, keep=8)
    plugin = VlpPlugin(preset("physics").replace({"daylight.condition": "night"}), get_methods(methods), hist, seed=3)
    xy0, vel = np.array([[0.0, 0.0], [-0.5, 17.0]]), np.array([[0.0, 0.0], [1.0, -2.0]])
    frames = []
    for step in range(int(round(duration_s / 0.1)) + 1):
        t = 0.1 * step
        xy = xy0 + vel * t
        hist.push(Snapshot(t, idx, xy[:, 0], xy[:, 1], np.zeros(2), np.hypot(vel[:, 0], vel[:, 1])))
        if step:
            plugin.estimate(t - 0.1 + np.arange(1, 11) * 0.01, idx, np.ones(2, bool))
            frames.append(plugin.finalize(t, ["ego", "target"]))
    frames.append(plugin.finalize(duration_s, ["ego", "target"], force=True))
    est = pd.concat([f.frame() for f in frames if f is not None])
    return est[(est.ego == "ego") & (est.target == "target") & (est.ego_face == "front")]


def test_tracked_fix_converges_to_the_truth_without_lag():
    """Constant relative velocity: a fix describes its window's middle, 5 ms before the truth it
    is compared with, so the untracked fixes lag by |v| 5 ms = 1.1 cm; the tracked ones,
    extrapolated along the filter's velocity, carry no lag once converged (last 2 s: bias below
    3 standard errors of the mean, and below a fifth of the lag) and a smaller error."""
    est = tracked_run()
    late = est[est.time_s > 1.0]
    lag_m = np.hypot(1.0, 2.0) * 0.005
    for base in ("hybrid", "fused"):
        raw, trk = late[late.method == base], late[late.method == f"{base}_tracked"]
        assert (trk.reason == Reason.OK).all() and len(trk) > 150
        for g, bounded in ((raw, False), (trk, True)):
            bias = np.hypot(np.mean(g.x_est_m - g.x_true_m), np.mean(g.y_est_m - g.y_true_m))
            sem = np.hypot(np.std(g.x_est_m - g.x_true_m), np.std(g.y_est_m - g.y_true_m)) / np.sqrt(len(g))
            if bounded:
                assert bias < max(3 * sem, 0.2 * lag_m), (base, bias, sem)
            else:
                assert bias > 0.5 * lag_m, (base, bias)  # the lag the tracker removes
        assert trk.error_m.median() < raw.error_m.median()
        assert trk.max_error_m.median() < raw.max_error_m.median()
        # its bound column holds the filter's predicted std at the error reference
        assert np.isfinite(trk.sqrt_crlb_m).all() and (trk.sqrt_crlb_m > 0).all()


def test_tracks_coast_through_short_gaps_and_restart_after_long_ones():
    """pair_stage.tracked_fixes on one pair: fixes every 10 ms, then the pair is out of view
    (no rows, e.g. occluded) for 0.2 s or 0.6 s. After 0.2 s the track coasts on (its output is
    not the new fix); after more than the reset gap (0.5 s) it starts afresh at the new fix."""
    from vvlp_sumo import pair_stage
    from vvlp_sumo.positioning import Fix
    from vvlp_sumo.positioning.tracking import INITIAL_SPEED_STD_M_S, TRACK_RESET_GAP_S, PairTracks

    cfg = preset("physics")
    key = np.array([7], np.int64)
    for gap_s, restarts in ((0.2, False), (0.6, True)):
        assert (gap_s > TRACK_RESET_GAP_S) == restarts
        tracks = PairTracks()
        times = list(np.arange(1, 51) * 0.01) + list(0.5 + gap_s + np.arange(1, 4) * 0.01)
        out = []
        for t in times:
            x, y = 0.2 * t, 10.0 - 3.0 * t  # constant velocity
            fix = Fix(np.array([x + 0.003]), np.array([y - 0.002]), np.zeros(1, np.int8))
            bound = (np.full(1, 1e-4),) * 2
            got, var, _ = pair_stage.tracked_fixes(tracks, cfg, key, np.array([t]), fix, bound, np.full(1, 1.6))
            tracks.expire(t)
            out.append((fix.x_m[0], got.x_m[0], var[0][0]))
        first_after = out[50]
        # a new track starts at the fix with zero velocity of std INITIAL_SPEED_STD_M_S; its output
        # is extrapolated 5 ms to the error reference (window end): variance r + (5 ms)^2 s_v^2
        fresh_var = 1e-4 + 0.005**2 * INITIAL_SPEED_STD_M_S**2
        if restarts:
            assert first_after[1] == first_after[0]
            assert first_after[2] == pytest.approx(fresh_var, rel=1e-9, abs=0)
        else:  # the old track, predicted over the gap and updated: not at the fix, better known
            assert abs(first_after[1] - first_after[0]) > 1e-6 and first_after[2] < fresh_var / 10


def test_previous_instants_found_alike_in_regular_and_shuffled_batches():
    """PairStage finds a row's previous instant (same pair, one period earlier) in the batch or
    the one before it; a SUMO step's regular instant-major batch and the same rows pair-major
    (the replay's order) give the same previous instants, and a pair missing one instant has
    none there."""
    from vvlp_sumo import pair_stage

    cfg = preset("physics")
    rng = np.random.default_rng(0)
    keys = np.array([5, 9, 2], np.int64)
    t = np.arange(1, 4) * 0.01

    batches = []
    for times in (t, t + 0.03):
        k, tt = np.tile(keys, len(times)), np.repeat(times, len(keys))
        batches.append((k, tt, rng.standard_normal((len(k), 2, 2))))
    results = []
    for shuffle in (False, True):
        stage = pair_stage.PairStage(cfg, [])
        out = []
        for k, tt, vals in batches:
            order = np.argsort(k, kind="stable") if shuffle else np.arange(len(k))
            pb, _, _ = stage._previous(k[order], tt[order], vals[order], vals[order], vals[order, 0])
            back = np.empty_like(pb)
            back[order] = pb
            out.append((vals, back))
        results.append(out)
    for (_, p0), (_, p1) in zip(*results):
        np.testing.assert_array_equal(p0, p1)
    (v_a, p_a), (v_b, p_b) = results[0]
    assert np.isnan(p_a[:3]).all()  # the first instant has no predecessor
    np.testing.assert_array_equal(p_a[3:], v_a[:-3])
    np.testing.assert_array_equal(p_b[:3], v_a[-3:])  # from the previous batch
    # a gap of one instant: no predecessor
    stage = pair_stage.PairStage(cfg, [])
    stage._previous(keys, np.full(3, 0.01), np.zeros((3, 2, 2)), np.zeros((3, 2, 2)), np.zeros((3, 2)))
    pb, _, _ = stage._previous(keys, np.full(3, 0.03), np.ones((3, 2, 2)), np.ones((3, 2, 2)), np.ones((3, 2)))
    assert np.isnan(pb).all()


def test_pose_history_knows_a_vehicle_at_its_last_and_first_snapshot():
    """A vehicle present in one snapshot only (its last before it leaves, its first after it
    enters) has its pose at that snapshot's time, NaN strictly between the snapshots where it is
    missing, and NaN outside the history (a + (b - a) f with b NaN was NaN even at f = 0)."""
    from vvlp_sumo.cosim.history import PoseHistory, Registry, Snapshot

    reg = Registry()
    for vid in ("stays", "leaves", "enters"):
        reg.add(vid, 4.5, 1.8, 0.7, 0.2, True)
    hist = PoseHistory(reg, keep=4)
    snap = lambda t, idx, x: Snapshot(
        t, np.array(idx), np.array(x, float), np.zeros(len(idx)), np.zeros(len(idx)), np.ones(len(idx))
    )
    hist.push(snap(0.0, [0, 1], [0.0, 10.0]))
    hist.push(snap(0.1, [0, 2], [1.0, 20.0]))
    st = hist.state_at(np.array([0.0, 0.0, 0.05, 0.1, 0.1, 0.05, 0.1]), np.array([1, 0, 1, 2, 0, 2, 1]))
    np.testing.assert_array_equal(st[:, 0], [10.0, 0.0, np.nan, 20.0, 1.0, np.nan, np.nan])


def test_a_fix_without_a_truth_is_not_counted():
    """A pair-instant whose truth at the error reference is unknown (a vehicle left between the
    fix and its error reference, 4 ms later under survey2023) keeps its fix's coordinates but is
    NO_TRUTH, not OK; rows with a truth keep their reasons. A study's join rows (the columns
    it reads, the truth only known or not) say the same."""
    from vvlp_sumo import schema
    from vvlp_sumo.geometry import PairSet
    from vvlp_sumo.positioning import Fix
    from vvlp_sumo.reasons import Reason
    from vvlp_sumo.study.availability import ESTIMATES_INPUTS

    ps = PairSet(np.array([0, 1]), np.array([1, 0]), np.array([0, 1]), np.array([1, 0]))
    truth = np.array([[0.1, 10.0], [np.nan, np.nan]])
    fix = Fix(np.array([0.12, -0.3]), np.array([9.9, 8.0]), np.array([Reason.OK, Reason.OK], np.int8))
    other = Fix(np.array([np.nan, np.nan]), np.array([np.nan, np.nan]), np.full(2, Reason.OCCLUDED, np.int8))
    two, crlb, lag = np.zeros((2, 2)), np.array([[0.01, 0.02], [0.03, 0.04]]), np.array([[0.5, 0.6], [0.7, 0.8]])
    fixes, t, ids = {"a": fix, "b": other}, np.array([1.0, 1.0]), ["v0", "v1"]
    frame = schema.estimates_block(t, ps, fixes, truth, two, two, crlb, lag, {}, ids).frame()
    assert list(frame["reason"]) == [Reason.OK, Reason.NO_TRUTH, Reason.OCCLUDED, Reason.OCCLUDED]
    assert frame["x_est_m"].iloc[1] == -0.3
    join = schema.join_rows_block(t, ps, fixes, np.isfinite(truth).all(1), crlb, lag, ids).frame()
    pd.testing.assert_frame_equal(join, frame[list(ESTIMATES_INPUTS)])


@pytest.mark.parametrize(
    "dz_m,linked",
    [(6.0, False), (-6.0, False), (2.0, True), (0.0, True)],
    ids=["deck-above", "tunnel-below", "ramp", "flat"],
)
def test_vehicles_on_different_levels_have_no_link(dz_m, linked):
    """A target 10 m ahead (bumper to bumper) 6 m above or below the ego (a bridge deck, a tunnel:
    more than 4 m apart at 31 deg, steeper than any road) has no link; 2 m above (11 deg, a ramp)
    it keeps its links, and the measured range is the 3-D distance (within 5 predicted stds)."""
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, 10.0 + LENGTH_M, 0.0, 0.0)]
    plugin, idx, times = pipeline(cars, z_m=[0.0, dz_m])
    counts = plugin.estimate(times, idx, np.ones(2, bool))
    if not linked:
        assert counts == [0] * len(times)
        return
    assert counts == [2] * len(times)
    ps, m = plugin.current["pairs"], plugin.current["measurements"]
    row = int(np.flatnonzero(ps.ego == idx[0])[0])  # the ego's front receivers
    for rx, rx_x in enumerate((-HALF_LIGHTS_M, HALF_LIGHTS_M)):
        for tx, tx_x in enumerate((-HALF_LIGHTS_M, HALF_LIGHTS_M)):
            d3 = np.sqrt((tx_x - rx_x) ** 2 + 10.0**2 + dz_m**2)
            assert abs(m.range_m[row, rx, tx] - d3) < 5 * m.range_std_m[row, rx, tx], (rx, tx, d3)


def test_vehicles_whose_network_points_are_on_different_levels_have_no_link():
    """A target whose front bumper (SUMO's position) lies 17 m ahead and 4.5 m above the ego's
    (14.8 deg: steeper than any road, MAX_ROAD_GRADE_DEG) on a 20 deg grade: its rear lights are
    only 4.5 - 5 sin(20 deg) = 2.8 m above the ego's front lights, so only the network points say
    "another level"; they decide (a lane shape that steep is not one road). At 3.5 m above
    (11.6 deg) the pair keeps its links."""
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, 17.0, 0.0, 0.0)]
    for dz_m, linked in ((4.5, False), (3.5, True)):
        plugin, idx, times = pipeline(cars, z_m=[0.0, dz_m], slope_deg=[0.0, 20.0])
        counts = plugin.estimate(times, idx, np.ones(2, bool))
        assert counts == ([2] if linked else [0]) * len(times), dz_m


@pytest.mark.parametrize("occluder_z_m,blocked", [(7.0, False), (0.0, True)], ids=["on-a-deck-above", "same-road"])
def test_an_occluder_on_another_level_hides_nothing(occluder_z_m, blocked):
    """Ego and target 20 m apart on one road; a third vehicle between them blocks their links
    when it is on their road, not when it drives on a deck 7 m above."""
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, 25.0, 0.0, 0.0), ("occluder", 0.0, 15.0, 0.0, 0.0)]
    plugin, idx, times = pipeline(cars, z_m=[0.0, 0.0, occluder_z_m])
    counts = plugin.estimate(times, idx, np.array([True, True, False]))
    assert counts == ([0] if blocked else [2]) * len(times)


def test_the_rear_lights_follow_the_road_slope():
    """On a 10 % uphill road (5.71 deg) the rear face of a 5 m car lies 5 sin(5.71 deg) = 0.497 m
    below its front bumper's ground height; both faces' lights at the light height above it."""
    from vvlp_sumo.geometry import FRONT, REAR, Vehicles, unit_positions

    one = lambda x: np.array([x], float)
    v = Vehicles(one(3.0), one(4.0), one(0.0), one(LENGTH_M), one(WIDTH_M), one(HEIGHT_M), one(INSET_M),
                 one(12.0), one(np.arctan(0.1)))  # fmt: skip
    z = unit_positions(v)[0, :, :, 2]
    np.testing.assert_allclose(z[FRONT], 12.0 + HEIGHT_M, rtol=1e-15)
    np.testing.assert_allclose(z[REAR], 12.0 + HEIGHT_M - LENGTH_M * np.sin(np.arctan(0.1)), rtol=1e-15)


def test_a_teleport_breaks_off_the_motion_and_the_pair_state():
    """A vehicle SUMO teleported in the latest step: its earlier poses are dropped (nothing is
    interpolated over the jump; the others keep theirs), and the pair stage forgets the running
    fix inputs and tracks of its pairs, not of the others."""
    from vvlp_sumo import pair_stage

    reg = Registry()
    for vid in ("a", "b", "c"):
        reg.add(vid, LENGTH_M, WIDTH_M, HEIGHT_M, INSET_M, True)
    hist = PoseHistory(reg, keep=4)
    idx = np.arange(3)
    for t, x in ((0.0, 0.0), (0.1, 1.0), (0.2, 40.0)):  # "b" jumps 39 m in the last step
        xs = np.array([x if k == 1 else 5.0 * k for k in range(3)])
        hist.push(Snapshot(t, idx, xs, np.zeros(3), np.zeros(3), np.ones(3)))
    hist.forget_before_latest(np.array([1]))
    st = hist.state_at(np.array([0.05, 0.15, 0.2, 0.15]), np.array([1, 1, 1, 2]))
    assert np.isnan(st[:2, 0]).all() and st[2, 0] == 40.0 and st[3, 0] == 10.0

    stage = pair_stage.PairStage(preset("physics"), get_methods("hybrid_tracked"))
    keys = pair_stage.pair_keys(np.array([0, 1, 2]), np.array([2, 2, 0]), np.zeros(3, int), np.ones(3, int))
    t = np.full(3, 0.2)
    z = np.zeros((3, 2, 2))
    stage.running_inputs(keys, t, z, z + 1e-3, z + 10.0, z + 1e-3, np.full(3, 1.5), np.zeros((3, 2)), None)
    tracks = stage.tracks["hybrid_tracked"]
    tracks.step(keys, t, np.zeros(3), np.ones(3), np.full(3, 1e-4), np.full(3, 1e-4))
    stage.forget(np.array([1]))
    ego, target = pair_stage.key_vehicles(stage._last[0])
    assert sorted(zip(ego.tolist(), target.tolist())) == [(0, 2), (2, 0)]
    assert sorted(tracks.keys.tolist()) == sorted([keys[0], keys[2]])


@pytest.mark.parametrize("ego,target", [(0, 2), (2**29 + 5, 7), (12, 2**30 - 1)])
def test_pair_keys_decode_to_their_vehicles(ego, target):
    from vvlp_sumo import pair_stage

    for ef in (0, 1):
        for tf in (0, 1):
            key = pair_stage.pair_keys(np.array([ego]), np.array([target]), np.array([ef]), np.array([tf]))
            e, g = pair_stage.key_vehicles(key)
            assert (int(e[0]), int(g[0])) == (ego, target)


def test_on_a_constant_grade_the_frames_pitch_with_the_vehicles_and_fixes_are_unbiased():
    """A follower 20 m behind a leader's front bumper (horizontally) on one 12 deg grade, both at
    rest: the receivers and lights are fixed to the pitched bodies, so the ego's frame is the
    road's. TX 1 lies at y = 20 / cos(12 deg) - L along the grade (the rear face L along it
    behind the bumper), in the ego's x-y plane (both lights at one height above the road); the
    hybrid fixes it within 5 predicted range stds. Horizontal frames would see the slant range
    as a longitudinal bias of y (1 / cos s - 1) = 34 cm (the stds are ~9 mm)."""
    from vvlp_sumo.geometry import (
        FRONT,
        REAR,
        PairSet,
        face_normals,
        face_pair_geometry,
        face_pitch_rad,
        unit_positions,
    )

    s, y_bumper = np.radians(12.0), 20.0
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, y_bumper, 0.0, 0.0)]
    plugin, idx, times = pipeline(cars, methods="hybrid", z_m=[0.0, y_bumper * np.tan(s)], slope_deg=[12.0, 12.0])
    assert plugin.estimate(times, idx, np.ones(2, bool)) == [2] * len(times)
    cur = plugin.current
    row = int(np.flatnonzero((cur["pairs"].ego == idx[0]) & (cur["pairs"].ego_face == FRONT))[0])
    along = y_bumper / np.cos(s) - LENGTH_M
    np.testing.assert_allclose(cur["tx1_xy_m"][row], [0.0, along], atol=1e-9)
    tx, _, _ = face_pair_geometry(
        unit_positions(v := plugin.history.vehicles_at(np.zeros(2), idx)), face_normals(v), np.array([0]),
        np.array([1]), PairSet(*(np.array([a]) for a in (idx[0], idx[1], FRONT, REAR))), face_pitch_rad(v),
    )  # fmt: skip
    np.testing.assert_allclose(tx[0, :, 2], 0.0, atol=1e-12)
    fix, range_std = cur["fixes"]["hybrid"], cur["measurements"].range_std_m[row]
    tolerance = 5 * np.nanmax(range_std)
    assert along * (1 / np.cos(s) - 1) > 5 * tolerance  # the horizontal frames' bias would show
    assert fix.reason[row] == Reason.OK
    assert abs(fix.y_m[row] - along) < tolerance and abs(fix.x_m[row]) < tolerance


def test_the_levels_test_in_pitched_frames_is_the_worlds():
    """Levels are the world's: an ego on a 10 deg grade and targets 8-30 m ahead at heights from
    the same road to a deck 9.25 m above (none on a threshold). The level test of the TXs in the
    ego's pitched frame, its pitch given, equals that of the same TXs in the horizontal frame, on
    both sides of the thresholds; without the pitch it would not (a deck 5.75 m above 20 m
    ahead: 16.0 deg in the world, 6.0 deg in the ego's frame)."""
    from vvlp_sumo.geometry import (
        FRONT,
        REAR,
        PairSet,
        Vehicles,
        face_normals,
        face_pair_geometry,
        face_pitch_rad,
        separated_levels,
        unit_positions,
    )

    ahead_m, above_m = (a.ravel() for a in np.meshgrid(np.linspace(8.0, 30.0, 12), np.linspace(0.25, 9.25, 19)))
    n = ahead_m.size
    ego_grade = np.radians(10.0)
    # rows: the egos (at the origin, heading north), then the targets (their front bumpers
    # LENGTH_M beyond their rear lights, on flat decks)
    y = np.concatenate([np.zeros(n), ahead_m + LENGTH_M])
    z = np.concatenate([np.zeros(n), above_m])
    slope = np.concatenate([np.full(n, ego_grade), np.zeros(n)])
    full = lambda value: np.full(2 * n, value)
    v = Vehicles(full(0.0), y, full(0.0), full(LENGTH_M), full(WIDTH_M), full(HEIGHT_M), full(INSET_M), z, slope)
    ps = PairSet(np.arange(n), np.arange(n, 2 * n), np.full(n, FRONT), np.full(n, REAR))
    units, normals = unit_positions(v), face_normals(v)
    pitch = face_pitch_rad(v)
    tx_pitched, _, sep = face_pair_geometry(units, normals, ps.ego, ps.target, ps, pitch)
    tx_flat, _, _ = face_pair_geometry(units, normals, ps.ego, ps.target, ps)
    world = separated_levels(tx_flat, sep)
    assert 0 < world.sum() < world.size  # both sides of the thresholds
    np.testing.assert_array_equal(separated_levels(tx_pitched, sep, pitch[ps.ego, ps.ego_face]), world)
    assert (separated_levels(tx_pitched, sep) != world).any()


@pytest.mark.parametrize("target_z_m,linked", [(3.5, False), (2.0, True)], ids=["deck", "same-level"])
def test_the_lights_levels_are_judged_by_the_worlds_heights_in_pitched_frames(target_z_m, linked):
    """An ego climbing a 10 deg grade, a target 20 m ahead (front bumper) descending at 20 deg:
    its rear lights lie 5 cos 20 deg = 4.70 m behind its bumper and 5 sin 20 deg = 1.71 m above
    it. At 3.5 m they are 5.21 m above the ego's front lights over 15.30 m (18.8 deg: another
    level; the network points, 3.5 m apart, are not): no link either way, although in the ego's
    pitched frame they are only 2.47 m up. At 2.0 m (3.71 m above) the pair keeps its links."""
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, 20.0, 0.0, 0.0)]
    plugin, idx, times = pipeline(cars, z_m=[0.0, target_z_m], slope_deg=[10.0, -20.0])
    counts = plugin.estimate(times, idx, np.ones(2, bool))
    assert counts == ([2] if linked else [0]) * len(times)
