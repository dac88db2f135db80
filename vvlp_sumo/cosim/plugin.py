"""The per-instant VLP pipeline over all vehicles: pairs in view -> measurements -> fixes.

Pure numpy on poses (no SUMO here, so it is testable with synthetic poses); the runner
(:mod:`.runner`) feeds it SUMO's vehicles. At each VLP instant t (window [t - T_w, t]):

1. equipped vehicles present over the window; neighbours within range by a k-d tree (no all-pairs
   step, once per SUMO step for all its VLP instants); for each ordered (ego, target) pair and
   each (ego face, target face) combination, keep those where the target face's lights are ahead
   of the ego face and the ego face is ahead of the target face (followers see tail lights with
   front receivers, leaders see head lights with rear receivers, oncoming traffic head light to
   front receiver);
2. their four links in the ego face's receiver frame at the window's start and end; a link whose
   line of sight crosses another vehicle's footprint is OCCLUDED;
3. measurements for all of them at once (:func:`vvlp_sumo.face_pairs.measure_face_pairs`);
   pairs with no measured link are dropped (not in view);
4. every estimator on every pair; running fixes use the pair's previous estimate if it was the
   previous VLP instant.

Errors against the truth over the following period need poses after t, so they are finished
later by :meth:`VlpPlugin.finalize` once the history covers t + T.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import pair_stage, schema
from ..channel import ChannelModel
from ..config import Config
from ..containers import take_rows
from ..face_pairs import FaceMeasurements, blank_links, face_budgets, measure_from_budgets
from ..geometry import (
    PairSet,
    candidate_face_pairs,
    face_normals,
    face_pair_geometry,
    occluded_links,
    tx1_in_face_frame,
    unit_positions,
)
from ..positioning import Estimator, PairMeasurements, Tracked
from ..positioning.tracking import PairTracks
from ..recorder import concat_frames
from .history import PoseHistory

#: Slack [m] added to the step's motion margin: SUMO paths bend between snapshots, so a pose
#: within the step can lie slightly off the chord between its ends (ours; 0.1 s at 30 m/s on a
#: 100 m radius bends ~1 cm off the chord, so 1 m is generous).
MOTION_SLACK_M = 1.0
#: Fastest plausible vehicle [m/s] (360 km/h, above any road vehicle). A vehicle that moved
#: faster over a step jumped (SUMO teleports a stuck vehicle, or a user moved it): it takes part
#: in no pair during that step, and does not widen every other pair's search margin.
MAX_PLAUSIBLE_SPEED_M_S = 100.0


class VlpPlugin:
    def __init__(
        self, cfg: Config, methods: list[Estimator], history: PoseHistory, seed: int, keep_links: bool = False
    ):
        self.cfg, self.methods, self.history = cfg, methods, history
        #: tracked methods run their base method (computed even when not logged) through one
        #: filter per pair, carried across steps (pair_stage.tracked_fixes)
        self.tracked = [m for m in methods if isinstance(m, Tracked)]
        self._instant_methods = [m for m in methods if not isinstance(m, Tracked)]
        self._instant_methods += [
            t.base for t in self.tracked if t.base.name not in {m.name for m in self._instant_methods}
        ]
        self._tracks = {t.name: PairTracks() for t in self.tracked}
        self.model = ChannelModel.from_config(cfg)
        self.period_s = cfg.timing.period_s()
        self.window_s = cfg.timing.window_length_s()
        #: windows back to back (the default: window = VLP period): a window's start budget is
        #: the previous window's end budget
        self._windows_abut = abs(self.window_s - self.period_s) < 1e-12
        #: survey2023 (SURVEY_PRESET.md 1): the channel is frozen at the window's start
        self._frozen_channel = cfg.timing.channel_frozen()
        self.max_range_m = cfg.qrx.max_range_m
        self.seed_seq = np.random.SeedSequence(seed)
        #: the previous step's last-instant rows per pair (running fixes), see _pair_measurements
        self._prev: dict | None = None
        self.pending: list[dict] = []
        #: with keep_links, per-link measurement rows of the latest step (see take_links)
        self.keep_links = keep_links
        self._links: list[dict] = []
        #: the latest instant's pairs, measurements and fixes (run-time API)
        self.current: dict = {}

    # ----------------------------------------------------------------- a step's instants
    def estimate(
        self, times_s: np.ndarray, present_idx: np.ndarray, equipped_mask: np.ndarray, context: dict | None = None
    ) -> list[int]:
        """Run the pipeline at the VLP instants ``times_s`` of one SUMO step, all at once.

        Candidate pairs come from the poses at the last instant (range with a margin for the
        step's motion); each instant then has its own geometry, visibility and occlusion.
        Returns the number of pairs in view per instant."""
        times_s = np.atleast_1d(np.asarray(times_s, float))
        k_n = times_s.size
        v_last = self.history.vehicles_at(times_s[-1], present_idx)
        v_first = self.history.vehicles_at(times_s[0] - self.window_s, present_idx)
        moved = np.hypot(v_last.x_m - v_first.x_m, v_last.y_m - v_first.y_m)
        span_s = times_s[-1] - (times_s[0] - self.window_s)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(moved) & (moved <= MAX_PLAUSIBLE_SPEED_M_S * span_s + MOTION_SLACK_M)
        # two vehicles' distance changes over the step by at most the sum of their displacements
        margin_m = 2.0 * float(moved[ok].max(initial=0.0)) + MOTION_SLACK_M
        ps, e_pos, g_pos = candidate_face_pairs(v_last, present_idx, equipped_mask & ok, self.max_range_m, margin_m)
        n = len(ps.ego)
        self.current = {"time_s": float(times_s[-1]), "pairs": ps, "fixes": {}, "measurements": None}
        if n == 0:
            return [0] * k_n
        # rows: instant-major (k, pair); vehicles of row r: its ego and target at its instant
        t_rows = np.repeat(times_s, n)
        rep = ps.tile(k_n)
        m_rows = k_n * n
        # the noise of a step depends only on the seed and the step's last instant, so a resumed
        # run (or any subset of steps) draws exactly what the uninterrupted run drew
        step_key = int(round(times_s[-1] / self.period_s))
        rng = np.random.default_rng(np.random.SeedSequence(self.seed_seq.entropy, spawn_key=(step_key,)))
        # geometry and link budgets at the windows' edges; back-to-back windows (the default)
        # share theirs: a window starts where the previous one ended (k + 1 edges, not 2 k)
        if self._windows_abut:
            edges, end0 = np.concatenate([[times_s[0] - self.window_s], times_s]), n
        else:
            edges, end0 = np.concatenate([times_s - self.window_s, times_s]), m_rows
        # the present vehicles at every edge (edge-major rows), then the pairs' geometry from them
        n_veh, n_edges = len(present_idx), len(edges)
        v_e = self.history.vehicles_at(np.repeat(edges, n_veh), np.tile(present_idx, n_edges))
        units_e = unit_positions(v_e)
        block = np.arange(n_edges)[:, None] * n_veh
        tx_e, bore_e, sep_e = face_pair_geometry(
            units_e, face_normals(v_e), (block + e_pos).ravel(), (block + g_pos).ravel(), ps.tile(n_edges)
        )
        g, lb = face_budgets(tx_e, bore_e, sep_e, self.model)
        tx0, tx1, sep = tx_e[:m_rows], tx_e[end0 : end0 + m_rows], sep_e[:m_rows]
        start = slice(0, 4 * m_rows)
        end = start if self._frozen_channel else slice(4 * end0, 4 * (end0 + m_rows))
        m = measure_from_budgets(
            take_rows(g, start), take_rows(lb, start), take_rows(g, end), take_rows(lb, end), self.model, rng
        )
        # the instants themselves are the last k edges (window ends)
        at_times = slice((n_edges - k_n) * n_veh, None)
        m = blank_links(m, occluded_links(take_rows(v_e, at_times), units_e[at_times], k_n, ps, e_pos, g_pos, margin_m))
        # a fix describes its window's middle: TX positions there (SUMO's motion is linear within a
        # step, so the mean of the window's ends)
        tx_mid = 0.5 * (tx0 + tx1)
        pm = self._pair_measurements(t_rows, rep, m, self._displacement_xy(t_rows, rep, tx_mid), sep, n, rng)
        seen = (np.isfinite(m.bearing_rad) | np.isfinite(m.range_m)).reshape(m_rows, -1).any(-1)
        sel = np.flatnonzero(seen)
        counts = np.bincount(sel // n, minlength=k_n).tolist()
        if sel.size == 0:
            return counts
        pm, rows_ps, m = take_rows(pm, sel), take_rows(rep, sel), take_rows(m, sel)
        if self.keep_links:
            self._links.append({"time_s": t_rows[sel], "pairs": rows_ps, "m": m})
        found, bounds = pair_stage.fixes_and_bounds(pm, self._instant_methods, tx_mid[sel])
        velocity = {}
        if self.tracked:
            keys = _pair_keys(rows_ps.ego, rows_ps.target, rows_ps.ego_face, rows_ps.target_face)
            for trk in self.tracked:
                base = trk.base.name
                found[trk.name], bounds[trk.name], velocity[trk.name] = pair_stage.tracked_fixes(
                    self._tracks[trk.name], self.cfg, keys, t_rows[sel], found[base], bounds[base]
                )
                self._tracks[trk.name].expire(float(times_s[-1]))
        fixes = {est.name: found[est.name] for est in self.methods}
        crlb = {est.name: bounds[est.name] for est in self.methods}
        last = np.flatnonzero(t_rows[sel] == times_s[-1])
        self.current.update(
            pairs=take_rows(rows_ps, last),
            measurements=take_rows(m, last),
            fixes={k: take_rows(f, last) for k, f in fixes.items()},
        )
        self.pending.append(
            {
                "time_s": t_rows[sel],
                "pairs": rows_ps,
                "fixes": fixes,
                "crlb": crlb,
                "velocity": velocity,
                "ctx": schema.row_context(context or {}, rows_ps),
            }
        )
        return counts

    def _displacement_xy(self, t_rows: np.ndarray, rep: PairSet, tx_mid: np.ndarray) -> np.ndarray:
        """(rows, 2) TX 1 at each row's running-fix displacement instant (pair_stage): the window's
        middle, or under ``survey_interval_ends`` its interval's end, up to one VLP period after the
        instant; a pose beyond the latest SUMO snapshot is extrapolated along the step's motion."""
        if self.cfg.positioning.running_fix_displacement == "measurement_instants":
            return tx_mid[:, 0, :2]
        t = pair_stage.displacement_instant_s(self.cfg, t_rows)
        return self._tx1_face_xy(rep.ego, rep.target, rep.ego_face, rep.target_face, t, extrapolate_s=self.period_s)

    def _pair_measurements(
        self,
        t_rows: np.ndarray,
        rep: PairSet,
        m: FaceMeasurements,
        disp_xy: np.ndarray,
        sep: np.ndarray,
        n: int,
        rng: np.random.Generator,
    ) -> PairMeasurements:
        """Running-fix inputs (pair_stage.running_fix_inputs): the previous instant's row of the
        same pair (within the step), or the pair's last row of the previous step."""
        rows = len(rep.ego)
        prev_b = np.full((rows, 2, 2), np.nan)
        prev_r = np.full((rows, 2, 2), np.nan)
        prev_p = np.full((rows, 2), np.nan)
        prev_b[n:], prev_r[n:], prev_p[n:] = m.bearing_rad[:-n], m.range_m[:-n], disp_xy[:-n]
        # the pair's last row of the previous step, matched by pair key (sorted keys of that step)
        keys = _pair_keys(rep.ego[:n], rep.target[:n], rep.ego_face[:n], rep.target_face[:n])
        old = self._prev
        if old is not None and abs(old["time_s"] - (t_rows[0] - self.period_s)) < 1e-9 and old["keys"].size:
            j = np.minimum(np.searchsorted(old["keys"], keys), old["keys"].size - 1)
            hit = np.flatnonzero(old["keys"][j] == keys)
            prev_b[hit], prev_r[hit], prev_p[hit] = old["bearing"][j[hit]], old["range"][j[hit]], old["pos"][j[hit]]
        order = np.argsort(keys)
        last = rows - n + order
        self._prev = {
            "time_s": float(t_rows[-1]),
            "keys": keys[order],
            "bearing": m.bearing_rad[last],
            "range": m.range_m[last],
            "pos": disp_xy[last],
        }
        return pair_stage.running_fix_inputs(
            self.cfg,
            m.bearing_rad,
            m.bearing_std_rad,
            m.range_m,
            m.range_std_m,
            sep,
            prev_b,
            prev_r,
            disp_xy,
            prev_p,
            pair_stage.instant_index(self.cfg, t_rows),
            rng,
        )

    def take_links(self, registry_ids: list) -> pd.DataFrame | None:
        """The links table rows gathered since the last call (docs/schema.md, links)."""
        if not self._links:
            return None
        frames = [schema.links_frame(item["time_s"], item["pairs"], item["m"], registry_ids) for item in self._links]
        self._links = []
        return concat_frames(frames)

    # ----------------------------------------------------------------- errors
    def finalize(self, up_to_s: float, registry_ids: list, force: bool = False) -> pd.DataFrame | None:
        """Rows of pending estimates whose following period is covered by the history (or all,
        with ``force``: the run's end, where the period is cut to what is known)."""
        ready = [
            p
            for p in self.pending
            if force or pair_stage.error_reference_s(self.cfg, p["time_s"].max()) + self.period_s <= up_to_s + 1e-9
        ]
        if not ready:
            return None
        self.pending = self.pending[len(ready) :] if not force else []
        return concat_frames([self._columns(p, registry_ids) for p in ready])

    def _tx1_face_xy(self, ego, target, ego_face, target_face, t_s, extrapolate_s: float = 0.0) -> np.ndarray:
        """(n, 2) target TX 1 in the ego face frame at times ``t_s`` (n,) from the pose history
        (NaN where unknown; up to ``extrapolate_s`` past the latest snapshot along its motion)."""
        ve = self.history.vehicles_at(t_s, ego, extrapolate_s)
        vg = self.history.vehicles_at(t_s, target, extrapolate_s)
        return tx1_in_face_frame(ve, vg, ego_face, target_face)

    def _follow_truth(self, p: dict) -> tuple[np.ndarray, np.ndarray]:
        """(n, k, 2) TX 1 in the ego face frame at both ends of the following period
        [t_ref, t_ref + T] (t_ref the error reference, pair_stage) and at every SUMO snapshot in
        between (NaN where unknown), [:, 0] the truth at the error reference; and (n, k) those
        instants' times after t_ref [s].

        The truth is linear in time between snapshots, so the paper's maximum error over the
        period is reached at one of these instants (exactly for a fixed face frame; the ego's
        turning within T bends the path by under 0.1 mm at 20 m)."""
        ps = p["pairs"]
        t0 = pair_stage.error_reference_s(self.cfg, p["time_s"])
        snaps = self.history.snapshot_times_s
        inside = snaps[(snaps > t0.min()) & (snaps < t0.max() + self.period_s)]
        t = np.concatenate([t0, t0 + self.period_s] + [np.clip(s, t0, t0 + self.period_s) for s in inside])
        k = 2 + len(inside)
        tile = lambda a: np.tile(a, k)  # noqa: E731
        xy = self._tx1_face_xy(tile(ps.ego), tile(ps.target), tile(ps.ego_face), tile(ps.target_face), t)
        return xy.reshape(k, len(t0), 2).transpose(1, 0, 2), (t.reshape(k, len(t0)) - t0).T

    def _columns(self, p: dict, registry_ids: list) -> pd.DataFrame:
        """The estimates rows of one pending batch (docs/schema.md, estimates): errors against
        the truth over the following period (pair_stage), now that the history covers it."""
        follow, follow_dt = self._follow_truth(p)
        truth = follow[:, 0]
        errors = [
            pair_stage.errors_m(f.x_m, f.y_m, truth, follow, p["velocity"].get(name), follow_dt)
            for name, f in p["fixes"].items()
        ]
        return schema.estimates_frame(
            p["time_s"],
            p["pairs"],
            p["fixes"],
            truth,
            np.stack([e[0] for e in errors]),
            np.stack([e[1] for e in errors]),
            np.stack([pair_stage.sqrt_crlb_m(c) for c in p["crlb"].values()]),
            p["ctx"],
            registry_ids,
        )


def _pair_keys(ego: np.ndarray, target: np.ndarray, ego_face: np.ndarray, target_face: np.ndarray) -> np.ndarray:
    """One int64 per (ego, target, ego face, target face): registry indices below 2^30."""
    return (
        (ego.astype(np.int64) << 32)
        | (target.astype(np.int64) << 2)
        | (ego_face.astype(np.int64) << 1)
        | target_face.astype(np.int64)
    )
