"""The SUMO-free pair stage: what every traffic source shares after its geometry.

A source (the relative-trajectory replay of ES2-ES4, the SUMO plugin, ...) turns its poses into
per-instant pair geometry in the ego face's receiver frame and measures it
(:mod:`vvlp_sumo.face_pairs`). This module holds the rest of the chain and its timing rules, so
that every source follows the same ones and honours every configuration field:

running-fix inputs -> every estimator -> CRLBs -> errors against the truth.

Timing (PHYSICS.md 5, SURVEY_PRESET.md 1 and 11), for a fix at VLP instant t (the end of its
measurement window [t - T_w, t]; T = 1 / vlp_rate the estimation period):

* the fix describes the window's middle t - T_w / 2: its CRLB is evaluated at the TX positions
  there (the measurements' predicted stds are mid-window values too);
* its error is taken against the truth at the *error reference*
  (``positioning.error_reference``): the window's end t ("window_end", when the fix becomes
  available) or the estimation interval's middle t - T_w + T / 2 ("interval_middle", the
  survey's sample 10 i + 5); the paper's error is the maximum over the following period
  [t_ref, t_ref + T];
* a running fix's displacement (``positioning.running_fix_displacement``) is the TX 1
  displacement between the window middles of two consecutive instants ("measurement_instants"),
  or between the ends of their estimation intervals ("survey_interval_ends": t - T_w + T, for a
  sampled source its last sample before that, the survey's p[10 i + 9]); its angle
  (``running_fix_angle``) is measured from +x or, as the survey did, from +y; running fixes are
  made at every instant or at odd interval indices only (``running_fix_every``; the fix at t
  belongs to interval round((t - T_w) / T)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import metrics
from .config import Config
from .containers import take_rows
from .errors import VvlpError
from .jit import kernel
from .normals import standard_normals
from .positioning import Estimator, Fix, PairMeasurements, Tracked
from .positioning.tracking import PairTracks
from .reasons import Reason


def window_start_s(cfg: Config, t_s: np.ndarray) -> np.ndarray:
    """Start of the measurement window of the fix at instant ``t_s`` [s]."""
    return np.asarray(t_s, float) - cfg.timing.window_length_s()


def window_middle_s(cfg: Config, t_s: np.ndarray) -> np.ndarray:
    """The instant a fix describes: its window's middle [s]."""
    return np.asarray(t_s, float) - 0.5 * cfg.timing.window_length_s()


def error_reference_s(cfg: Config, t_s: np.ndarray) -> np.ndarray:
    """The instant a fix at ``t_s`` is compared with the truth (``positioning.error_reference``)."""
    t = np.asarray(t_s, float)
    if cfg.positioning.error_reference == "window_end":
        return t
    return window_start_s(cfg, t) + 0.5 * cfg.timing.period_s()


def mobility_lag_s(cfg: Config) -> float:
    """How long after the instant a fix describes (its window's middle) its following period ends
    [s]: error reference + T - window middle (T + T_w / 2 under ``window_end``)."""
    return float(error_reference_s(cfg, 0.0)) + cfg.timing.period_s() - float(window_middle_s(cfg, 0.0))


def mobility_error_m(cfg: Config, relative_velocity_xy_m_s: np.ndarray) -> np.ndarray:
    """The predicted mobility-induced error [m] (paper Section II-B) of a noiseless held fix: TX 1
    moving at ``relative_velocity_xy_m_s`` (n, 2) in the ego face frame (constant over the
    window and the following period) gets :func:`mobility_lag_s` away from the fix by the
    following period's end, where the paper's maximum error over the period is reached."""
    v = np.asarray(relative_velocity_xy_m_s, float)
    return np.hypot(v[:, 0], v[:, 1]) * mobility_lag_s(cfg)


def displacement_instant_s(cfg: Config, t_s: np.ndarray, sample_period_s: float = 0.0) -> np.ndarray:
    """The instant whose TX 1 position enters a running fix's displacement at ``t_s``
    (``positioning.running_fix_displacement``); ``sample_period_s`` of a sampled source (its
    last sample before the interval's end), 0 for a continuous one."""
    if cfg.positioning.running_fix_displacement == "measurement_instants":
        return window_middle_s(cfg, t_s)
    return window_start_s(cfg, t_s) + cfg.timing.period_s() - sample_period_s


def instant_index(cfg: Config, t_s: np.ndarray) -> np.ndarray:
    """Index i of the estimation interval [i T, (i + 1) T) whose window ends at ``t_s``:
    round((t - T_w) / T) (the survey's estimate index), for ``running_fix_every = "odd"``."""
    return np.rint(window_start_s(cfg, t_s) / cfg.timing.period_s()).astype(np.int64)


def running_fix_inputs(
    cfg: Config,
    bearing_rad: np.ndarray,
    bearing_std_rad: np.ndarray,
    range_m: np.ndarray,
    range_std_m: np.ndarray,
    rx_separation_m: np.ndarray,
    prev_bearing_rad: np.ndarray,
    prev_range_m: np.ndarray,
    disp_xy_m: np.ndarray,
    prev_disp_xy_m: np.ndarray,
    index: np.ndarray,
    rng: np.random.Generator | None,
) -> PairMeasurements:
    """The estimators' input for n rows: the measurements (n, 2, 2) [rx, tx] with the previous
    instant's of the same pair (NaN where there is none) and the TX 1 displacement the target
    reports over VLC, with its odometry noise (std ``positioning.displacement_std_m`` on d_v,
    ``heading_std_deg`` on alpha_v; drawn from ``rng``: n values, then n; none without ``rng``,
    the ``bound`` fidelity).

    ``disp_xy_m``, ``prev_disp_xy_m`` (n, 2): TX 1 in the ego face frame at this row's and the
    previous row's :func:`displacement_instant_s`; ``index`` (n,): :func:`instant_index`."""
    pos = cfg.positioning
    rows = len(index)
    disp = disp_xy_m - prev_disp_xy_m
    noise = standard_normals(rng, (2, rows)) if rng is not None else np.zeros((2, rows))  # (d_v's, then alpha_v's)
    d_v = np.hypot(disp[:, 0], disp[:, 1]) + pos.displacement_std_m * noise[0]
    if pos.running_fix_angle == "from_x":
        angle = np.arctan2(disp[:, 1], disp[:, 0])
    else:  # the survey's angle from +y, fed to formulas that expect it from +x
        angle = np.arctan2(disp[:, 0], disp[:, 1])
    alpha = angle + np.radians(pos.heading_std_deg) * noise[1]
    if pos.running_fix_every == "odd":
        d_v = np.where(index % 2 == 1, d_v, np.nan)
    return PairMeasurements(
        bearing_rad,
        bearing_std_rad,
        range_m,
        range_std_m,
        rx_separation_m,
        prev_bearing_rad,
        prev_range_m,
        d_v,
        alpha,
        pos.displacement_std_m,
        pos.running_range_root,
    )


#: Plausibility gate (ours): a fix more than this beyond the receivers' maximum range, or more
#: than ``IMPLAUSIBLE_FOV_MARGIN_DEG`` outside both receivers' usable field of view, cannot be of
#: a target they saw (a legitimate fix at the range limit is off by at most a few metres).
IMPLAUSIBLE_RANGE_MARGIN_M = 10.0
IMPLAUSIBLE_FOV_MARGIN_DEG = 10.0
_IMPLAUSIBLE = int(Reason.IMPLAUSIBLE)  # (a compile-time constant of the gate kernel)


def gate_implausible(cfg: Config, fix: Fix, rx_separation_m: np.ndarray) -> Fix:
    """``fix`` with IMPLAUSIBLE where an OK fix lies beyond the gate (coordinates kept, so the
    tables still show where it was; it does not count as a fix)."""
    n = len(fix.reason)
    reason = np.array(fix.reason, np.int8)
    fov = np.radians(cfg.qrx.usable_fov_deg + IMPLAUSIBLE_FOV_MARGIN_DEG)
    L = np.broadcast_to(np.asarray(rx_separation_m, float), (n,))
    r_max = cfg.qrx.max_range_m + IMPLAUSIBLE_RANGE_MARGIN_M
    if not _gate(np.asarray(fix.x_m, float), np.asarray(fix.y_m, float), L, r_max, np.cos(fov), reason):
        return fix
    return Fix(fix.x_m, fix.y_m, reason)


@kernel
def _gate(x, y, L, r_max, cos_fov, reason):
    """Mark IMPLAUSIBLE in ``reason`` the OK rows beyond ``r_max`` from RX 1 or outside both
    receivers' field of view: |atan2(x - rx, y)| > fov, i.e. y < |p - rx| cos(fov) (cos is
    decreasing on [0, pi]: no angle needed); return how many."""
    marked = 0
    for i in range(x.size):
        if reason[i] != 0:
            continue
        r1 = np.sqrt(x[i] * x[i] + y[i] * y[i])
        dx = x[i] - L[i]
        r2 = np.sqrt(dx * dx + y[i] * y[i])
        if r1 > r_max or (y[i] < r1 * cos_fov and y[i] < r2 * cos_fov):
            reason[i] = _IMPLAUSIBLE
            marked += 1
    return marked


def fixes_and_bounds(
    cfg: Config,
    pm: PairMeasurements,
    methods: list[Estimator],
    tx_mid_xyz_m: np.ndarray,
    bound_rows: np.ndarray | None = None,
) -> tuple[dict[str, Fix], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Every method's fix of every row (through :func:`gate_implausible`), and its CRLB (var x,
    var y) [m^2] at the TX positions of the window's middle ``tx_mid_xyz_m`` (n, 2, 3).

    ``bound_rows``: the rows of ``pm`` the bounds are evaluated on, when they depend on the
    geometry only and the rows repeat it (Monte-Carlo iterations); ``tx_mid_xyz_m`` then holds
    those rows' positions."""
    pm_bound = pm if bound_rows is None else take_rows(pm, bound_rows)
    fixes = {est.name: gate_implausible(cfg, est.estimate(pm), pm.rx_separation_m) for est in methods}
    bounds = {est.name: est.crlb_xy_m2(tx_mid_xyz_m[:, 0, :2], pm_bound, tx_mid_xyz_m[:, 1, :2]) for est in methods}
    if bound_rows is None:  # (repeated geometry: the paper's Monte-Carlo tables keep every draw)
        fixes = {name: undetermined_unbounded(fix, bounds[name]) for name, fix in fixes.items()}
    return fixes, bounds


def undetermined_unbounded(fix: Fix, bound: tuple[np.ndarray, np.ndarray]) -> Fix:
    """``fix`` with DEGENERATE_GEOMETRY where an OK fix has no finite bound: the Fisher
    information of its measurements is singular at this geometry, or so nearly that round-off
    made var x + var y negative or infinite (a target almost on a receiver's axis at arm's
    length, a running fix over a vanishing displacement); the measurements do not determine
    TX 1, so the estimate's coordinates are kept but it does not count as a fix."""
    total = bound[0] + bound[1]  # (sqrt_crlb_m is finite exactly where this is finite and >= 0)
    with np.errstate(invalid="ignore"):
        unbounded = (fix.reason == Reason.OK) & ~(np.isfinite(total) & (total >= 0))
    if not unbounded.any():
        return fix
    return Fix(fix.x_m, fix.y_m, np.where(unbounded, Reason.DEGENERATE_GEOMETRY, fix.reason).astype(np.int8))


def predicted_fixes(bounds: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Fix]:
    """The ``bound`` fidelity's stand-in for fixes (no estimator runs): no coordinates (NaN), the
    reason OK where the method's CRLB is finite (its inputs are there: it would have a fix),
    else NO_SECOND_LINK."""
    out = {}
    for name, (var_x, var_y) in bounds.items():
        with np.errstate(invalid="ignore"):
            have = np.isfinite(var_x) & np.isfinite(var_y) & (var_x + var_y >= 0)
        nan = np.full(len(var_x), np.nan)
        out[name] = Fix(nan, nan.copy(), np.where(have, Reason.OK, Reason.NO_SECOND_LINK).astype(np.int8))
    return out


def sqrt_crlb_m(bound: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """sqrt(var x + var y) [m]; NaN where round-off made the sum negative (a geometry that barely
    fixes TX 1)."""
    total = bound[0] + bound[1]
    return np.sqrt(np.where(total >= 0, total, np.nan))


def errors_m(
    x_m: np.ndarray,
    y_m: np.ndarray,
    truth_xy_m: np.ndarray,
    follow_xy_m: np.ndarray,
    velocity_xy_m_s: tuple[np.ndarray, np.ndarray] | None = None,
    follow_dt_s: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(Eq. 1 error at the error reference, the paper's maximum over the following period) [m].

    ``x_m``, ``y_m`` (..., n) fixes; ``truth_xy_m`` (n, 2) TX 1 at the error reference;
    ``follow_xy_m`` (n, k, 2) TX 1 at the following period's instants (the truth is linear
    between them, so the maximum is reached at one of them). A held fix stays put over the
    period; a tracked one (``velocity_xy_m_s``, (..., n) each) moves on, ``follow_dt_s`` (n, k)
    after the error reference. NaN where there is no fix."""
    err = metrics.euclidean_error_m(x_m, y_m, truth_xy_m[:, 0], truth_xy_m[:, 1])
    fx, fy = follow_xy_m[..., 0], follow_xy_m[..., 1]
    px, py = np.asarray(x_m)[..., None], np.asarray(y_m)[..., None]
    if velocity_xy_m_s is not None:
        px = px + np.asarray(velocity_xy_m_s[0])[..., None] * follow_dt_s
        py = py + np.asarray(velocity_xy_m_s[1])[..., None] * follow_dt_s
    follow = metrics.euclidean_error_m(px, py, fx, fy)
    max_err = metrics.nan_quiet(np.nanmax, follow, axis=-1)
    return err, np.where(np.isfinite(err), max_err, np.nan)


def tracked_fixes(
    tracks: PairTracks,
    cfg: Config,
    keys: np.ndarray,
    t_s: np.ndarray,
    fix: Fix,
    bound: tuple[np.ndarray, np.ndarray],
    rx_separation_m: np.ndarray,
) -> tuple[Fix, tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """A tracked method's output for rows of pair-instants (instant-major: ``t_s``
    non-decreasing, ``keys`` unique within an instant) from its base method's fixes and bounds:
    each pair's filter (``tracks``) is updated at the fix's window middle with the fix and its
    CRLB as measurement noise (a fix without a finite positive bound only predicts), then
    extrapolated to the error reference. Returns (the fix there, the filter's predicted
    variances there (var x, var y) [m^2], its velocity (v_x, v_y) [m/s]); where a pair has no
    track yet the base fix's reason."""
    n = len(keys)
    t_fix, t_ref = window_middle_s(cfg, t_s), error_reference_s(cfg, t_s)
    var_x, var_y = bound
    with np.errstate(invalid="ignore"):
        usable = (fix.reason == Reason.OK) & (var_x > 0) & (var_y > 0)
    zx, zy = np.where(usable, fix.x_m, np.nan), np.where(usable, fix.y_m, np.nan)
    per_key = _key_major_blocks(keys, t_s)
    if per_key:  # each key at the same k instants, key-major (a replay's iterations): one pass
        k = per_key
        state = tracks.step_sequence(keys[::k], t_fix[:k], *(a.reshape(-1, k) for a in (zx, zy, var_x, var_y))).reshape(
            n, 2, 5
        )
    else:
        state = np.full((n, 2, 5), np.nan)
        for t in np.unique(t_s):
            rows = np.flatnonzero(t_s == t)
            state[rows] = tracks.step(keys[rows], t_fix[rows], zx[rows], zy[rows], var_x[rows], var_y[rows])
    dt = t_ref - t_fix
    pos, vel, p11, p12, p22 = (state[..., i] for i in range(5))  # (n, axis) each
    est = pos + vel * dt[:, None]
    var = p11 + 2 * dt[:, None] * p12 + dt[:, None] ** 2 * p22
    have = np.isfinite(est).all(-1)
    reason = np.where(have, Reason.OK, fix.reason).astype(np.int8)
    nan = lambda a: np.where(have, a, np.nan)
    return (
        gate_implausible(cfg, Fix(nan(est[:, 0]), nan(est[:, 1]), reason), rx_separation_m),
        (nan(var[:, 0]), nan(var[:, 1])),
        (nan(vel[:, 0]), nan(vel[:, 1])),
    )


def _key_major_blocks(keys: np.ndarray, t_s: np.ndarray) -> int:
    """k when the rows are n unique keys, each at the same k > 1 increasing instants, key-major
    (rows i k ... i k + k - 1 are key i's), else 0."""
    n_rows = len(keys)
    k = int(np.searchsorted(keys, keys[0], side="right")) if n_rows else 0
    if k < 2 or n_rows % k or np.any(np.diff(t_s[:k]) <= 0):
        return 0
    kk, tt = keys.reshape(-1, k), t_s.reshape(-1, k)
    if not (np.all(kk == kk[:, :1]) and np.all(tt == tt[:1]) and np.unique(kk[:, 0]).size == len(kk)):
        return 0
    return k


def pair_keys(ego: np.ndarray, target: np.ndarray, ego_face: np.ndarray, target_face: np.ndarray) -> np.ndarray:
    """One int64 per (ego, target, ego face, target face) with vehicle indices below 2^30: the
    identity of a face pair across instants."""
    return (
        (ego.astype(np.int64) << 32)
        | (target.astype(np.int64) << 2)
        | (ego_face.astype(np.int64) << 1)
        | target_face.astype(np.int64)
    )


def vehicle_pair_keys(ego, target) -> np.ndarray:
    """One int64 per (ego, target) vehicle pair (indices below 2^31), the ego in the high half."""
    return (np.asarray(ego, np.int64) << 32) | np.asarray(target, np.int64)


def in_sorted(sorted_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Whether each of ``keys`` is among ``sorted_keys`` (ascending): a sorted search (np.isin
    hashes both sides, several times slower on a step's thousands of keys)."""
    if sorted_keys.size == 0:
        return np.zeros(len(keys), bool)
    at = np.minimum(np.searchsorted(sorted_keys, keys), sorted_keys.size - 1)
    return sorted_keys[at] == keys


def key_vehicles(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ego, target) vehicle indices of :func:`pair_keys`."""
    keys = np.asarray(keys, np.int64)
    return keys >> 32, (keys >> 2) & ((1 << 30) - 1)


@dataclass(frozen=True)
class PairBatch:
    """A set of pair-instants as every source hands them to :meth:`PairStage.run` (arrays over
    rows; each pair's rows in time order).

    ``keys`` (:func:`pair_keys`, or any int64 naming a pair across batches), ``t_s`` the VLP
    instants (window ends) [s]; the measurements (rows, 2 rx, 2 tx) [rad, m] with their predicted
    stds, ``rx_separation_m``; ``disp_xy_m`` (rows, 2) TX 1 in the ego face frame at the row's
    :func:`displacement_instant_s` (and ``prev_disp_xy_m`` at the previous one, from the truth,
    for rows whose previous instant the batch does not hold: the bound fidelity's sampled
    instants); ``tx_mid_xyz_m`` (rows, 2, 3) the TXs at the windows' middles (the bounds'
    geometry), or only the ``bound_rows``' where the rows repeat that geometry in blocks
    (Monte-Carlo iterations)."""

    keys: np.ndarray
    t_s: np.ndarray
    bearing_rad: np.ndarray
    bearing_std_rad: np.ndarray
    range_m: np.ndarray
    range_std_m: np.ndarray
    rx_separation_m: np.ndarray
    disp_xy_m: np.ndarray
    tx_mid_xyz_m: np.ndarray
    prev_disp_xy_m: np.ndarray | None = None
    bound_rows: np.ndarray | None = None


class PairStage:
    """The pair stage of one source with its per-pair state, carried across calls: each pair's
    previous instant (running fixes) and one track per tracked method.

    A source hands it batches of rows (pair-instants, :class:`PairBatch`) through :meth:`run`,
    each pair identified by an int64 key (:func:`pair_keys`), each pair's rows in time order;
    the rows of one batch may hold several instants of a pair. A row's
    previous instant is the same pair's row one period earlier, in the same batch or the last
    one."""

    def __init__(self, cfg: Config, methods: list):
        self.cfg = cfg
        self.methods = methods
        #: tracked methods run their base method (computed even when not asked for)
        self.tracked = [m for m in methods if isinstance(m, Tracked)]
        self.instant_methods = [m for m in methods if not isinstance(m, Tracked)]
        self.instant_methods += [
            t.base for t in self.tracked if t.base.name not in {m.name for m in self.instant_methods}
        ]
        self.tracks = {t.name: PairTracks() for t in self.tracked}
        #: the bound fidelity: bounds only, no estimator (docs/availability.md)
        self.bound_only = cfg.measure.fidelity == "bound"
        if self.bound_only and self.tracked:
            raise VvlpError(
                f"the bound fidelity has no tracked methods (a track needs fixes): drop "
                f"{', '.join(t.name for t in self.tracked)} or use --fidelity analytic"
            )
        self._last: tuple | None = None  # each pair's latest row: keys (sorted), t, bearing, range, position

    def run(
        self, batch: PairBatch, rng: np.random.Generator | None, rows: np.ndarray | None = None
    ) -> tuple[dict[str, Fix], dict[str, tuple[np.ndarray, np.ndarray]], dict[str, tuple[np.ndarray, np.ndarray]]]:
        """The stage over a batch: running-fix inputs for every row (each row is also the next
        instant's previous one), then :meth:`fixes` of ``rows`` (default: all; e.g. the pairs in
        view); ``rng`` draws the odometry noise (None: the bound fidelity)."""
        pm = self.running_inputs(
            batch.keys,
            batch.t_s,
            batch.bearing_rad,
            batch.bearing_std_rad,
            batch.range_m,
            batch.range_std_m,
            batch.rx_separation_m,
            batch.disp_xy_m,
            rng,
            batch.prev_disp_xy_m,
        )
        if rows is None:
            return self.fixes(pm, batch.tx_mid_xyz_m, batch.keys, batch.t_s, batch.bound_rows)
        tx_mid = batch.tx_mid_xyz_m if batch.bound_rows is not None else batch.tx_mid_xyz_m[rows]
        return self.fixes(take_rows(pm, rows), tx_mid, batch.keys[rows], batch.t_s[rows], batch.bound_rows)

    def running_inputs(
        self,
        keys: np.ndarray,
        t_s: np.ndarray,
        bearing_rad: np.ndarray,
        bearing_std_rad: np.ndarray,
        range_m: np.ndarray,
        range_std_m: np.ndarray,
        rx_separation_m: np.ndarray,
        disp_xy_m: np.ndarray,
        rng: np.random.Generator | None,
        prev_disp_xy_m: np.ndarray | None = None,
    ) -> PairMeasurements:
        """:func:`running_fix_inputs` for the rows, with each row's previous instant found by key;
        ``prev_disp_xy_m`` (rows, 2): the previous displacement positions from the truth, for
        rows without a previous instant (the bound fidelity evaluating one instant per step:
        a running fix's bound needs only the displacement)."""
        prev_b, prev_r, prev_p = self._previous(keys, t_s, bearing_rad, range_m, disp_xy_m)
        if prev_disp_xy_m is not None:
            prev_p = np.where(np.isnan(prev_p), prev_disp_xy_m, prev_p)
        return running_fix_inputs(
            self.cfg,
            bearing_rad,
            bearing_std_rad,
            range_m,
            range_std_m,
            rx_separation_m,
            prev_b,
            prev_r,
            disp_xy_m,
            prev_p,
            instant_index(self.cfg, t_s),
            rng,
        )

    def fixes(
        self,
        pm: PairMeasurements,
        tx_mid_xyz_m: np.ndarray,
        keys: np.ndarray | None = None,
        t_s: np.ndarray | None = None,
        bound_rows: np.ndarray | None = None,
    ) -> tuple[dict[str, Fix], dict[str, tuple[np.ndarray, np.ndarray]], dict[str, tuple[np.ndarray, np.ndarray]]]:
        """(fixes, bounds, velocities) of every method asked for, name -> arrays over the rows:
        :func:`fixes_and_bounds` for the instant methods, :func:`tracked_fixes` (with the rows'
        ``keys`` and ``t_s``) for the tracked ones, whose velocities let their errors follow the
        track over the following period. ``bound_rows``: as :func:`fixes_and_bounds` (the rows
        then repeat those rows' geometry in blocks, e.g. Monte-Carlo iterations; a tracker
        takes each row's bound from its block)."""
        if self.bound_only:
            pm_bound = pm if bound_rows is None else take_rows(pm, bound_rows)
            bounds = {
                est.name: est.crlb_xy_m2(tx_mid_xyz_m[:, 0, :2], pm_bound, tx_mid_xyz_m[:, 1, :2])
                for est in self.methods
            }
            return predicted_fixes(bounds), bounds, {}
        found, bounds = fixes_and_bounds(self.cfg, pm, self.instant_methods, tx_mid_xyz_m, bound_rows)
        velocity = {}
        blocks = 1 if bound_rows is None else len(pm.rx_separation_m) // max(len(bound_rows), 1)
        for trk in self.tracked:
            base = trk.base.name
            base_bound = tuple(np.tile(b, blocks) for b in bounds[base])
            found[trk.name], bounds[trk.name], velocity[trk.name] = tracked_fixes(
                self.tracks[trk.name], self.cfg, keys, t_s, found[base], base_bound, pm.rx_separation_m
            )
            self.tracks[trk.name].expire(float(np.max(t_s)))
        names = [m.name for m in self.methods]
        return {k: found[k] for k in names}, {k: bounds[k] for k in names}, velocity

    def forget(self, vehicles: np.ndarray) -> None:
        """Forget the per-pair state of every pair with one of ``vehicles`` (vehicle indices as in
        the keys): its previous instant (no running fix across the break) and its tracks (they
        restart at the next fix). For vehicles whose motion broke off: a teleport."""
        vehicles = np.asarray(vehicles, np.int64)
        if vehicles.size == 0:
            return

        def unaffected(keys: np.ndarray) -> np.ndarray:
            ego, target = key_vehicles(keys)
            return ~(np.isin(ego, vehicles) | np.isin(target, vehicles))

        if self._last is not None:
            keep = unaffected(self._last[0])
            self._last = tuple(a[keep] for a in self._last)
        for tracks in self.tracks.values():
            tracks.keep(unaffected(tracks.keys))

    def _previous(self, keys, t_s, bearing, range_m, pos):
        """(bearing, range, displacement position) of each row's previous instant (NaN where
        none); then each pair's latest row is kept for the next batch. Each pair's rows must be
        in time order."""
        n, period = len(keys), self.cfg.timing.period_s()
        prev_b, prev_r, prev_p = np.full((n, 2, 2), np.nan), np.full((n, 2, 2), np.nan), np.full((n, 2), np.nan)
        if n == 0:
            return prev_b, prev_r, prev_p
        block = _regular_block(keys, t_s, period)
        if block:  # k instants of the same pairs in the same order (a SUMO step): no sort needed
            prev_b[block:], prev_r[block:], prev_p[block:] = bearing[:-block], range_m[:-block], pos[:-block]
            first = np.arange(block)
            latest = n - block + np.argsort(keys[-block:])
        else:
            order = np.argsort(keys, kind="stable")  # by pair, then time
            k_sorted, t_sorted = keys[order], t_s[order]
            same = k_sorted[1:] == k_sorted[:-1]
            inside = same & (np.abs(t_sorted[1:] - t_sorted[:-1] - period) < 1e-9)
            rows, before = order[1:][inside], order[:-1][inside]
            prev_b[rows], prev_r[rows], prev_p[rows] = bearing[before], range_m[before], pos[before]
            first = order[np.concatenate([[True], ~same])]
            latest = order[np.concatenate([~same, [True]])]
        if self._last is not None and len(self._last[0]):
            last_keys, last_t, last_b, last_r, last_p = self._last
            j = np.minimum(np.searchsorted(last_keys, keys[first]), len(last_keys) - 1)
            hit = (last_keys[j] == keys[first]) & (np.abs(t_s[first] - last_t[j] - period) < 1e-9)
            f, j = first[hit], j[hit]
            prev_b[f], prev_r[f], prev_p[f] = last_b[j], last_r[j], last_p[j]
        self._last = (keys[latest], t_s[latest], bearing[latest], range_m[latest], pos[latest])
        return prev_b, prev_r, prev_p


def _regular_block(keys: np.ndarray, t_s: np.ndarray, period_s: float) -> int:
    """n when the rows are k >= 1 instants one period apart, each the same n keys in the same
    order (instant-major), else 0."""
    n = int(np.searchsorted(t_s, t_s[0], side="right")) if t_s[0] <= t_s[-1] else 0
    if n == 0 or len(keys) % n or not np.all(np.diff(t_s) >= 0):
        return 0
    k = len(keys) // n
    if k > 1 and not (
        np.array_equal(keys[n:], keys[:-n]) and np.allclose(np.diff(t_s[::n]), period_s, rtol=0, atol=1e-9)
    ):
        return 0
    return n
