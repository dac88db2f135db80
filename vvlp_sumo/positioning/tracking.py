"""Ours, beyond the survey: a constant-velocity Kalman filter over successive fixes of a pair.

The survey identifies the mobility-induced error (the target moves while an estimate is the
latest one) as the second main error source. A fix describes the TX at its measurement window's
middle; the filter estimates position and relative velocity there and extrapolates to any later
instant, so between estimates the ego uses a moving prediction instead of a stale fix.

Model: state (x, y, v_x, v_y) in the receiver-face frame, white-noise acceleration with std
``accel_std_m_s2`` per axis (default 10 m/s^2: emergency braking, and the kinks of lane-change
paths, source: ordinary vehicle dynamics; not fitted to any scenario), measurement noise the
fix's per-axis CRLB. Missing fixes (NaN) only predict. One compiled filter step per track and
estimate.
"""

from __future__ import annotations

import numpy as np

from ..jit import inline_kernel, kernel

DEFAULT_ACCEL_STD_M_S2 = 10.0
#: Initial velocity uncertainty [m/s] (relative speeds of vehicles in view).
INITIAL_SPEED_STD_M_S = 20.0

#: One axis's (pos, vel, p11, p12, p22) of a track without a fix yet [m, m/s, m^2, m^2/s, m^2/s^2].
EMPTY_TRACK = (np.nan, 0.0, np.inf, 0.0, INITIAL_SPEED_STD_M_S**2)

#: A track whose last fix is older than this is dropped: the next fix starts a new one (ours;
#: 0.5 s of coasting at the default acceleration noise already grows the position std to
#: ~1.25 m, well past any use for positioning).
TRACK_RESET_GAP_S = 0.5


@inline_kernel
def _cv_step_at(pos, vel, p11, p12, p22, dt, z, r, q):
    """One constant-velocity filter step of one axis of one track: predict by ``dt`` (white
    acceleration of variance q), then update with the fix z (variance r) if z is finite; a track
    without a position (NaN) starts at the fix. Returns (pos, vel, p11, p12, p22)."""
    pos = pos + dt * vel
    p11, p12, p22 = (
        p11 + 2 * dt * p12 + dt**2 * p22 + q * dt**4 / 4,
        p12 + dt * p22 + q * dt**3 / 2,
        p22 + q * dt**2,
    )
    if not np.isfinite(z):
        return pos, vel, p11, p12, p22
    if not np.isfinite(pos):
        return z, vel, r, p12, p22
    s = p11 + r
    k1, k2 = p11 / s, p12 / s
    innov = z - pos
    return pos + k1 * innov, vel + k2 * innov, (1 - k1) * p11, (1 - k1) * p12, p22 - k2 * p12


@kernel
def _cv_step(state, dt, z, r, q):
    """:func:`_cv_step_at` in place for tracks ``state`` (n, 5) (pos, vel, p11, p12, p22) of
    one axis, each with its own ``dt``, fix z and variance r (n,)."""
    for i in range(state.shape[0]):
        state[i, 0], state[i, 1], state[i, 2], state[i, 3], state[i, 4] = _cv_step_at(
            state[i, 0], state[i, 1], state[i, 2], state[i, 3], state[i, 4], dt[i], z[i], r[i], q
        )


@kernel
def _cv_sequence(state, t_state, t_fix, t_s, z, r, q, reset_gap_s, out):
    """:meth:`PairTracks.step` over k instants in one pass: track i (``state`` (n, 2, 5), its
    time ``t_state`` and last fix ``t_fix``, updated in place) steps to each ``t_s[j]`` with the
    fixes z (n, k, 2) and variances r (n, k, 2); a track whose last fix is older than the reset
    gap restarts empty (as :meth:`PairTracks.step`); the states after each instant to ``out``
    (n, k, 2, 5)."""
    for i in range(state.shape[0]):
        for j in range(t_s.size):
            t = t_s[j]
            if t - t_fix[i] <= reset_gap_s:
                dt = t - t_state[i]
            else:
                dt = 0.0
                for a in range(2):
                    for c in range(5):
                        state[i, a, c] = EMPTY_TRACK[c]
                t_fix[i] = -np.inf
            for a in range(2):
                state[i, a, 0], state[i, a, 1], state[i, a, 2], state[i, a, 3], state[i, a, 4] = _cv_step_at(
                    state[i, a, 0], state[i, a, 1], state[i, a, 2], state[i, a, 3], state[i, a, 4],
                    dt, z[i, j, a], r[i, j, a], q,
                )  # fmt: skip
                for c in range(5):
                    out[i, j, a, c] = state[i, a, c]
            t_state[i] = t
            if np.isfinite(z[i, j, 0]) and np.isfinite(z[i, j, 1]):
                t_fix[i] = t


class PairTracks:
    """Constant-velocity filters of many pairs carried across instants, one per int64 pair key
    (the pair stage's tracked methods): a track starts at a pair's first fix, coasts (predicts
    only) through instants without one, and is dropped once its last fix is older than
    ``reset_gap_s``, so the next fix starts afresh."""

    def __init__(self, accel_std_m_s2: float = DEFAULT_ACCEL_STD_M_S2, reset_gap_s: float = TRACK_RESET_GAP_S):
        self.q = accel_std_m_s2**2
        self.reset_gap_s = reset_gap_s
        self.keys = np.zeros(0, np.int64)
        self.state = np.zeros((0, 2, 5))  # per axis: pos, vel, p11, p12, p22
        self.t_s = np.zeros(0)  # time of the state
        self.t_fix_s = np.zeros(0)  # time of the last fix

    def step(self, keys: np.ndarray, t_s: np.ndarray, x_m, y_m, var_x_m2, var_y_m2) -> np.ndarray:
        """Advance the tracks of ``keys`` (unique) to their fix times ``t_s`` and update them with
        the fixes (NaN: predict only); returns the (n, 2, 5) states after the step, per axis
        (pos, vel, p11, p12, p22); position NaN where a pair has no track."""
        n = len(keys)
        t_s = np.broadcast_to(np.asarray(t_s, float), (n,))
        state = np.tile(EMPTY_TRACK, (n, 2, 1))
        dt, t_fix = np.zeros(n), np.full(n, -np.inf)
        match = np.zeros(n, bool)
        if len(self.keys):
            j = np.minimum(np.searchsorted(self.keys, keys), len(self.keys) - 1)
            match = self.keys[j] == keys
            live = match & (t_s - self.t_fix_s[j] <= self.reset_gap_s)  # else: reset
            state[live] = self.state[j[live]]
            dt[live] = t_s[live] - self.t_s[j[live]]
            t_fix[live] = self.t_fix_s[j[live]]
        for axis, (z, r) in enumerate(((x_m, var_x_m2), (y_m, var_y_m2))):
            one_axis = np.ascontiguousarray(state[:, axis])
            _cv_step(one_axis, dt, *(np.broadcast_to(np.asarray(a, float), (n,)) for a in (z, r)), self.q)
            state[:, axis] = one_axis
        t_fix = np.where(np.isfinite(x_m) & np.isfinite(y_m), t_s, t_fix)
        if match.all() and len(self.keys) == n and np.array_equal(self.keys, keys):
            # the same tracks as held, in their order (a replay's iterations, a steady scene)
            self.state, self.t_s, self.t_fix_s = state, t_s.copy(), t_fix
            return state
        keep = np.ones(len(self.keys), bool)
        if len(self.keys):
            keep[j[match]] = False
        self._merge(keep, keys, state, t_s, t_fix)
        return state

    def _merge(self, keep: np.ndarray, keys, state, t_s, t_fix) -> None:
        """The stepped tracks ``keys`` replace their old entries; the others (``keep``) stay
        until they expire; sorted by key."""
        keys_all = np.concatenate([self.keys[keep], keys])
        order = np.argsort(keys_all, kind="stable")
        self.keys = keys_all[order]
        self.state = np.concatenate([self.state[keep], state])[order]
        self.t_s = np.concatenate([self.t_s[keep], t_s])[order]
        self.t_fix_s = np.concatenate([self.t_fix_s[keep], t_fix])[order]

    def step_sequence(self, keys: np.ndarray, t_s: np.ndarray, x_m, y_m, var_x_m2, var_y_m2) -> np.ndarray:
        """:meth:`step` at each of the k instants ``t_s`` (increasing) for the same ``keys`` (unique):
        fixes and variances (n, k); returns the states (n, k, 2, 5). Equal to k calls of
        :meth:`step`, in one compiled pass (a replay's Monte-Carlo iterations over its path)."""
        n, k = len(keys), len(t_s)
        state = np.tile(EMPTY_TRACK, (n, 2, 1))
        t_state, t_fix = np.zeros(n), np.full(n, -np.inf)
        if len(self.keys):
            j = np.minimum(np.searchsorted(self.keys, keys), len(self.keys) - 1)
            match = self.keys[j] == keys
            state[match], t_state[match], t_fix[match] = (
                self.state[j[match]],
                self.t_s[j[match]],
                self.t_fix_s[j[match]],
            )
        z = np.stack([np.asarray(x_m, float), np.asarray(y_m, float)], -1).reshape(n, k, 2)
        r = np.stack(np.broadcast_arrays(np.asarray(var_x_m2, float), np.asarray(var_y_m2, float)), -1).reshape(n, k, 2)
        out = np.empty((n, k, 2, 5))
        t_s = np.asarray(t_s, float)
        _cv_sequence(
            state, t_state, t_fix, t_s, np.ascontiguousarray(z), np.ascontiguousarray(r), self.q, self.reset_gap_s, out
        )
        self._merge(~np.isin(self.keys, keys), keys, state, t_state, t_fix)
        return out

    def expire(self, now_s: float) -> None:
        """Drop tracks whose last fix is older than the reset gap at ``now_s``."""
        self.keep(now_s - self.t_fix_s <= self.reset_gap_s)

    def keep(self, alive: np.ndarray) -> None:
        """Keep only the tracks where ``alive`` (a mask over :attr:`keys`); the others restart at
        their pair's next fix."""
        self.keys, self.state, self.t_s, self.t_fix_s = (
            a[alive] for a in (self.keys, self.state, self.t_s, self.t_fix_s)
        )


#: Name suffix of a tracked method: ``<method>_tracked`` runs ``<method>``'s fixes through one
#: constant-velocity filter per pair (ours; see :class:`PairTracks`).
TRACKED_SUFFIX = "_tracked"


class Tracked:
    """``<base>_tracked``: a base method's fixes through a :class:`PairTracks` filter per pair.

    Stateful over instants, so the pair stage runs it (:class:`vvlp_sumo.pair_stage.PairStage`,
    for every source: SUMO runs and the paper's replays); its output at an instant is the
    track's position extrapolated to the error reference, its bound the track's predicted
    variance there."""

    reference = "ours (vvlp-sumo): constant-velocity Kalman filter over a method's fixes"

    def __init__(self, base):
        self.base = base
        self.name = f"{base.name}{TRACKED_SUFFIX}"
        self.needs = f"fixes of {base.name} at successive instants"
