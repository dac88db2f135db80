"""Relative-trajectory source and its replay through the whole pipeline with Monte-Carlo draws.

A relative trajectory gives the target's two TX positions in the ego's RX 1 face frame (origin
at the ego's left receiver, x toward the right receiver at (L, 0), y forward) at a fixed sample
rate, plus the target heading. This is the survey's trajectory format (shared/data/README.md:
``x_RL, y_RL, x_RR, y_RR, hdg`` at 1 kHz, hdg in degrees). The target's tail lights point back:
boresight -(sin h, cos h) for heading h from +y toward +x.

:func:`replay` runs geometry -> channel -> measurements -> the pair stage
(:class:`vvlp_sumo.pair_stage.PairStage`: every method, tracked ones included, the plausibility
gate, the bounds) for every estimate instant and every Monte-Carlo iteration at once (vectorised
over both; each iteration is one pair to the stage), and returns the fixes, the truth, the errors
and the bounds. Timing (PHYSICS.md 5): estimate k's window starts at k T
(T = 1 / vlp_rate) and lasts T_w; the estimate is available at the window's end.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import metrics, pair_stage
from .channel import ChannelModel
from .config import Config
from .constants import PAPER_EGO_RX_SEPARATION_M
from .errors import VvlpError
from .face_pairs import heading_boresight, measure_face_pairs
from .positioning import Estimator, PairMeasurements
from .reasons import Reason

TRAJECTORY_KEYS = ("x_RL", "y_RL", "x_RR", "y_RR", "hdg")


@dataclass(frozen=True)
class RelativeTrajectory:
    """Target TX positions relative to the ego's RX 1, sampled at ``sample_rate_hz``."""

    tx_xyz_m: np.ndarray  # (n_samples, 2, 3): [TX 1 (left), TX 2 (right)]
    heading_rad: np.ndarray  # (n_samples,) target heading from +y toward +x
    sample_rate_hz: float
    rx_separation_m: float

    @property
    def duration_s(self) -> float:
        return (self.tx_xyz_m.shape[0] - 1) / self.sample_rate_hz

    def at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tx_xyz (..., 2, 3), heading (...)) at times t_s, linear between samples."""
        pos = np.clip(np.asarray(t_s) * self.sample_rate_hz, 0, self.tx_xyz_m.shape[0] - 1)
        i0 = np.minimum(np.floor(pos).astype(int), self.tx_xyz_m.shape[0] - 2)
        f = (pos - i0)[..., None, None]
        xyz = self.tx_xyz_m[i0] * (1 - f) + self.tx_xyz_m[i0 + 1] * f
        h = self.heading_rad[i0] * (1 - f[..., 0, 0]) + self.heading_rad[i0 + 1] * f[..., 0, 0]
        return xyz, h

    @classmethod
    def from_npz(
        cls,
        path: str | Path,
        rx_separation_m: float = PAPER_EGO_RX_SEPARATION_M,
        sample_rate_hz: float = 1000.0,
        tx_height_m: float = 0.0,
    ) -> "RelativeTrajectory":
        """Load the survey's format (``x_RL, y_RL, x_RR, y_RR, hdg`` in m and deg)."""
        path = Path(path)
        expected = f"expected a NumPy .npz archive with arrays {', '.join(TRAJECTORY_KEYS)}"
        try:
            with path.open("rb") as fh:
                magic = fh.read(4)
        except OSError as exc:
            raise VvlpError(f"{path}: cannot read relative trajectory ({exc.strerror or exc})") from None
        if magic != b"PK\x03\x04":  # an .npz is a zip archive; np.load would try to unpickle anything else
            raise VvlpError(f"{path}: {'empty file' if not magic else 'not an .npz archive'}; {expected}")
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as exc:
            raise VvlpError(f"{path}: cannot read relative trajectory ({exc}); {expected}") from None
        missing = [k for k in TRAJECTORY_KEYS if k not in data]
        if missing:
            raise VvlpError(f"{path}: missing array(s) {', '.join(missing)}; expected {', '.join(TRAJECTORY_KEYS)}")
        arrays = [np.asarray(data[k], float) for k in TRAJECTORY_KEYS]
        if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 1 or arrays[0].size < 2:
            raise VvlpError(f"{path}: {', '.join(TRAJECTORY_KEYS)} must be 1-D arrays of one length >= 2")
        x_l, y_l, x_r, y_r, hdg = arrays
        z = np.full_like(x_l, tx_height_m)
        xyz = np.stack([np.stack([x_l, y_l, z], -1), np.stack([x_r, y_r, z], -1)], axis=1)
        return cls(xyz, np.radians(hdg), sample_rate_hz, rx_separation_m)


def from_vehicles(ego, target, sample_rate_hz: float, frame: str = "rigid") -> RelativeTrajectory:
    """The target's tail lights in the ego's front receiver frame from world poses sampled at
    ``sample_rate_hz`` (``ego``, ``target``: :class:`vvlp_sumo.geometry.Vehicles` of n samples
    each): a transform per sample, translation to the ego's RX 1 and, with ``frame="rigid"``,
    rotation by the ego's heading; with ``"survey_world_axes"`` (the survey's ES5 conversion)
    the axes are the world's, turned by the multiple of 90 deg nearest the ego's first heading,
    at every sample (the ego's yaw is not removed). Light positions from
    :func:`vvlp_sumo.geometry.unit_xy`; z = target light height minus ego light height; heading
    = the target's in that frame (from +y toward +x); the RX separation is the ego's (width - 2
    inset, at its first sample)."""
    from .geometry import FRONT, REAR, TX_ORDER, face_normals, to_face_frame, unit_xy, vector_to_face_frame

    n = len(ego.x_m)
    origin = unit_xy(ego, np.full(n, FRONT), np.zeros(n, int))  # RX 1
    normal = face_normals(ego)[:, FRONT]
    if frame == "survey_world_axes":
        quarter = np.round(float(ego.angle_rad[0]) / (np.pi / 2)) * (np.pi / 2)  # SUMO angle, from north
        normal = np.tile([np.sin(quarter), np.cos(quarter)], (n, 1))
    elif frame != "rigid":
        raise ValueError(f"frame {frame!r}: expected rigid or survey_world_axes")
    tx = np.stack([unit_xy(target, np.full(n, REAR), np.full(n, u)) for u in TX_ORDER], axis=1)  # (n, 2, 2)
    flat = np.zeros((n, 2, 1))  # horizontal transform first, heights after
    xyz = to_face_frame(np.concatenate([tx, flat], -1), np.column_stack([origin, np.zeros(n)]), normal)
    xyz[..., 2] = (target.light_height_m - ego.light_height_m)[:, None]
    h = vector_to_face_frame(target.heading, normal)
    separation = float(ego.width_m[0] - 2 * ego.light_inset_m[0])
    return RelativeTrajectory(xyz, np.arctan2(h[:, 0], h[:, 1]), sample_rate_hz, separation)


@dataclass(frozen=True)
class ReplayResult:
    """Fixes of every method at every estimate (n_iter, n_est) plus truth and bounds."""

    t_window_start_s: np.ndarray  # (n_est,) start of each estimate's measurement window
    t_estimate_s: np.ndarray  # (n_est,) time the estimate refers to (error reference)
    t_measured_s: np.ndarray  # (n_est,) window middle: the instant a fix describes
    truth_xy_m: np.ndarray  # (n_est, 2) TX 1 truth at the error reference
    fixes: dict  # method -> (x (n_iter, n_est), y, reason); x, y NaN unless the reason is OK
    max_error_m: dict  # method -> (n_iter, n_est) max error over the following period
    crlb_xy_m2: dict  # method -> (n_est, 2) CRLB of the x and y variances (tracked: NaN, no CRLB)
    follow_t_s: np.ndarray  # (n_est, n_follow) instants of the following period
    follow_xy_m: np.ndarray  # (n_est, n_follow, 2) TX 1 truth at those instants
    #: tracked method -> (vx, vy) (n_iter, n_est) its track's velocity of TX 1 [m/s] (NaN
    #: without a fix)
    velocity_xy_m_s: dict = field(default_factory=dict)


def replay(
    traj: RelativeTrajectory, cfg: Config, methods: list[Estimator], iterations: int, seed: int = 0
) -> ReplayResult:
    """Run the pipeline over the trajectory for ``iterations`` noise realisations; a tracked
    method's filter runs over each iteration's fixes in time (the stage's own tracker)."""
    from .positioning import Tracked

    model = ChannelModel.from_config(cfg)
    period = cfg.timing.period_s()
    window = cfg.timing.window_length_s()
    # every window that lies inside the trajectory (the survey's 100 estimates of its 1 s path: the
    # last window starts at 0.99 s); the following period of the last ones is cut to the
    # trajectory's end (traj.at holds the last sample), as a SUMO run's end cuts it
    n_est = int(np.floor((traj.duration_s - window) / period + 1e-9)) + 1
    if n_est < 2:
        raise VvlpError(f"trajectory of {traj.duration_s:g} s is too short for {cfg.timing.vlp_rate_hz:g} Hz")
    t0 = np.arange(n_est) * period
    t1 = t0 + window  # the VLP instants (window ends)
    xyz0, h0 = traj.at(t0)
    xyz1, h1 = traj.at(t1)
    L = traj.rx_separation_m
    rep = lambda a: np.broadcast_to(a, (iterations,) + a.shape).reshape((-1,) + a.shape[1:])
    xyz_mid, _ = traj.at(pair_stage.window_middle_s(cfg, t1))
    rng_meas, rng_odo = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    meas = measure_face_pairs(
        rep(xyz0), rep(heading_boresight(h0)), rep(xyz1), rep(heading_boresight(h1)), L, model, rng_meas
    )
    stage = pair_stage.PairStage(cfg, methods)
    disp_xy = traj.at(pair_stage.displacement_instant_s(cfg, t1, 1 / traj.sample_rate_hz))[0][:, 0, :2]
    # rows: iteration-major (iteration, estimate), each iteration one pair; bounds depend on the
    # geometry only: evaluated on the first iteration's rows
    batch = pair_stage.PairBatch(
        np.repeat(np.arange(iterations, dtype=np.int64), n_est),
        rep(t1),
        meas.bearing_rad,
        meas.bearing_std_rad,
        meas.range_m,
        meas.range_std_m,
        np.full(iterations * n_est, L),
        rep(disp_xy),
        xyz_mid,
        bound_rows=np.arange(n_est),
    )
    t_ref = pair_stage.error_reference_s(cfg, t1)
    truth_xy = traj.at(t_ref)[0][:, 0, :2]
    # truth over the following period, at the trajectory's sample rate, for the max error
    n_follow = max(2, int(round(period * traj.sample_rate_hz)) + 1)
    follow_t = t_ref[:, None] + np.linspace(0.0, period, n_follow)[None, :]
    follow_xy = traj.at(follow_t)[0][..., 0, :2]  # (n_est, n_follow, 2)
    found, bounds, velocity = stage.run(batch, rng_odo)
    fixes, max_err, crlbs, velocities = {}, {}, {}, {}
    tracked = {m.name for m in methods if isinstance(m, Tracked)}
    for name, f in found.items():
        # a fix counts only with reason OK (an IMPLAUSIBLE one keeps its coordinates in the stage)
        ok = f.reason == Reason.OK
        x = np.where(ok, f.x_m, np.nan).reshape(iterations, n_est)
        y = np.where(ok, f.y_m, np.nan).reshape(iterations, n_est)
        fixes[name] = (x, y, f.reason.reshape(iterations, n_est))
        if name in tracked:  # the track moves on over the following period
            v = tuple(a.reshape(iterations, n_est) for a in velocity[name])
            velocities[name] = tuple(np.where(ok.reshape(iterations, n_est), a, np.nan) for a in v)
            max_err[name] = pair_stage.errors_m(x, y, truth_xy, follow_xy, v, follow_t - t_ref[:, None])[1]
            crlbs[name] = np.full((n_est, 2), np.nan)  # (the filter's variance is no CRLB)
        else:
            max_err[name] = pair_stage.errors_m(x, y, truth_xy, follow_xy)[1]
            crlbs[name] = np.stack(bounds[name], -1)
    return ReplayResult(
        t0, t_ref, pair_stage.window_middle_s(cfg, t1), truth_xy, fixes, max_err, crlbs, follow_t, follow_xy, velocities
    )


def survey_metric(result: ReplayResult, method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The survey's plotted metric per estimate (:func:`vvlp_sumo.metrics.survey_metric`) of a
    method's fixes against the truth at the error reference, and the share of valid fixes."""
    x, y, _ = result.fixes[method]
    ex, ey = x - result.truth_xy_m[:, 0], y - result.truth_xy_m[:, 1]
    std, mean = metrics.survey_metric(ex, ey)
    return std, mean, np.isfinite(ex).mean(axis=0)


def static_pair_measurements(
    tx_xyz_m: np.ndarray, heading_rad: np.ndarray, rx_separation_m: float, cfg: Config, iterations: int, seed: int = 0
) -> PairMeasurements:
    """Measurements of static targets (no previous estimate, no displacement).

    ``tx_xyz_m`` (n_points, 2, 3) in the RX 1 face frame; returns PairMeasurements over
    iterations x points (point index fastest).
    """
    model = ChannelModel.from_config(cfg)
    rep = lambda a: np.broadcast_to(a, (iterations,) + a.shape).reshape((-1,) + a.shape[1:])
    m = measure_face_pairs(
        rep(tx_xyz_m),
        rep(heading_boresight(heading_rad)),
        None,
        None,
        rx_separation_m,
        model,
        np.random.default_rng(seed),
    )
    n = iterations * tx_xyz_m.shape[0]
    nan = np.full(n, np.nan)
    return PairMeasurements(
        m.bearing_rad,
        m.bearing_std_rad,
        m.range_m,
        m.range_std_m,
        np.full(n, rx_separation_m),
        np.full((n, 2, 2), np.nan),
        np.full((n, 2, 2), np.nan),
        nan,
        nan,
    )
