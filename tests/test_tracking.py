"""The per-pair constant-velocity tracker (vvlp_sumo.positioning.tracking.PairTracks) against
the textbook Kalman filter written out here in matrix form: state (p, v) per axis, transition
F = [[1, dt], [0, 1]], white-noise acceleration of variance q (Q = q [[dt^4/4, dt^3/2],
[dt^3/2, dt^2]]), fix z with variance r (H = [1, 0]). The target accelerates (a constant
velocity would make the process noise invisible), some instants have no fix (rows whose fix is
NaN: the track coasts) and a gap longer than the reset time restarts the track."""

import numpy as np
import pytest

from vvlp_sumo.positioning.tracking import EMPTY_TRACK, INITIAL_SPEED_STD_M_S, TRACK_RESET_GAP_S, PairTracks

Q = 10.0**2  # the default acceleration variance [m^2/s^4]


def reference(times, z, r, q=Q, reset_gap_s=TRACK_RESET_GAP_S):
    """(pos, vel, p11, p12, p22) after each time of one axis, by matrices (no track yet: the
    empty track, position NaN)."""
    out, x, P, t_state, t_fix = [], None, None, None, None
    for t, zk, rk in zip(times, z, r):
        if x is not None and t - t_fix > reset_gap_s:
            x = None  # the last fix is too old: the next fix starts a new track
        if x is None:
            if np.isfinite(zk):
                x, P, t_state, t_fix = np.array([zk, 0.0]), np.diag([rk, INITIAL_SPEED_STD_M_S**2]), t, t
                out.append((x[0], x[1], P[0, 0], P[0, 1], P[1, 1]))
            else:
                out.append(EMPTY_TRACK)  # no track: no position
            continue
        dt = t - t_state
        F = np.array([[1.0, dt], [0.0, 1.0]])
        Qk = q * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
        x, P, t_state = F @ x, F @ P @ F.T + Qk, t
        if np.isfinite(zk):
            H = np.array([[1.0, 0.0]])
            K = P @ H.T / (H @ P @ H.T + rk)
            x = x + (K * (zk - H @ x)).ravel()
            P = (np.eye(2) - K @ H) @ P
            t_fix = t
        out.append((x[0], x[1], P[0, 0], P[0, 1], P[1, 1]))
    return np.array(out)


@pytest.fixture
def case():
    rng = np.random.default_rng(7)
    times = np.round(np.arange(0.0, 1.6, 0.01), 10)
    truth_x = 0.2 + 1.5 * times + 0.5 * 6.0 * times**2  # 6 m/s^2 lateral
    truth_y = 10.0 - 4.0 * times - 0.5 * 8.0 * times**2  # braking target
    var = np.full(times.size, 0.02**2)
    x = truth_x + 0.02 * rng.standard_normal(times.size)
    y = truth_y + 0.02 * rng.standard_normal(times.size)
    no_fix = ((times >= 0.20) & (times < 0.27)) | ((times >= 0.50) & (times < 1.10))  # a coast, then a reset
    x[no_fix], y[no_fix] = np.nan, np.nan
    return times, x, y, var


def tracked(times, x, y, var) -> np.ndarray:
    """(n, 2 axes, 5) the states of one pair's track after each fix (NaN: none)."""
    tracks, key = PairTracks(), np.array([42], np.int64)
    one = lambda a, k: a[k : k + 1]
    return np.array(
        [tracks.step(key, t, one(x, k), one(y, k), one(var, k), one(var, k))[0] for k, t in enumerate(times)]
    )


def test_pair_tracks_equal_the_matrix_kalman_filter(case):
    times, x, y, var = case
    got = tracked(times, x, y, var)
    for axis, z in enumerate((x, y)):
        want = reference(times, z, var)
        np.testing.assert_allclose(got[:, axis], want, rtol=1e-9, atol=1e-12, equal_nan=True)


def test_the_reset_restarts_at_the_fix_and_a_coast_grows_the_variance(case):
    times, x, y, var = case
    states = tracked(times, x, y, var)
    first_after_reset = int(np.flatnonzero(times >= 1.10)[0])
    assert states[first_after_reset, 0, 0] == x[first_after_reset]  # a new track at the fix
    assert states[first_after_reset, 0, 2] == var[first_after_reset]
    coast = np.flatnonzero((times >= 0.20) & (times < 0.27))
    assert np.all(np.diff(states[coast, 0, 2]) > 0)  # p11 grows while coasting


def test_a_sequence_of_instants_in_one_pass_equals_one_step_per_instant(case):
    """step_sequence (the replays' path: every pair at the same instants) gives exactly the
    states of step() called at each instant, coast and reset included, for several pairs, one
    of which already has a track."""
    times, x, y, var = case
    xs = np.stack([x, x + 1.0, np.where(times < 0.8, np.nan, x)])  # three pairs, one starting late
    ys = np.stack([y, y - 0.5, y])
    keys = np.array([3, 5, 9])
    one, seq = PairTracks(), PairTracks()
    for t in (one, seq):  # key 5 already tracked before the sequence
        t.step(np.array([5]), np.array([-0.01]), np.array([1.2]), np.array([10.6]), np.array([4e-4]), np.array([4e-4]))
    steps = np.stack(
        [one.step(keys, np.full(3, t), xs[:, j], ys[:, j], var[j], var[j]) for j, t in enumerate(times)], 1
    )
    got = seq.step_sequence(keys, times, xs, ys, np.tile(var, (3, 1)), np.tile(var, (3, 1)))
    np.testing.assert_array_equal(got, steps)
    for a in ("keys", "state", "t_s", "t_fix_s"):
        np.testing.assert_array_equal(getattr(seq, a), getattr(one, a))
