"""The SUMO-pose adapter: a SUMO run's pose history -> per-instant pair geometry -> the pair stage.

Pure numpy on poses (no SUMO calls here, so it is testable with synthetic poses); the runner
(:mod:`.runner`) feeds it SUMO's vehicles. For the VLP instants of one SUMO step (window
[t - T_w, t] each):

1. candidate face pairs of the equipped vehicles from the step's last poses
   (:func:`vvlp_sumo.geometry.candidate_face_pairs`: k-d tree, faces facing each other, a margin
   for the step's motion; a vehicle that jumped takes part in no pair); an ego needs two lights
   per face (its receivers: :mod:`.vehicle_classes`);
2. their four links in the ego face's receiver frame at every window edge (edges shared between
   back-to-back windows), link budgets and measurements (:mod:`vvlp_sumo.face_pairs`); a
   single-light target's TX 2 is LIGHTS_OFF; links another vehicle's footprint crosses on its
   level, a building's outline crosses (:mod:`vvlp_sumo.obstacles`), or that join two levels of
   the network, are OCCLUDED (:func:`vvlp_sumo.geometry.occluded_links`,
   :func:`vvlp_sumo.geometry.separated_levels`);
   pairs with no measured link are dropped (not in view);
3. the SUMO-free pair stage (:class:`vvlp_sumo.pair_stage.PairStage`: running-fix inputs, every
   method, tracked ones included, and their bounds, with per-pair state carried across steps).

Errors against the truth over the following period need poses after t, so they are finished
later by :meth:`VlpPlugin.finalize` once the history covers it; the tables are built by
:mod:`vvlp_sumo.schema`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import pair_stage, schema
from ..channel import ChannelModel
from ..config import Config
from ..containers import rows, take_rows
from ..face_pairs import blank_links, face_budgets, measure_from_budgets
from ..geometry import (
    PairSet,
    Vehicles,
    candidate_face_pairs,
    different_levels,
    face_normals,
    face_pair_geometry,
    face_pairs_of,
    face_pitch_rad,
    link_ends_xy,
    occluded_links,
    separated_levels,
    tx1_in_face_frame,
    unit_positions,
)
from ..positioning import Estimator
from ..reasons import Reason
from ..recorder import concat_blocks
from .history import PoseHistory

#: Slack [m] added to the step's motion margin: SUMO paths bend between snapshots, so a pose
#: within the step can lie slightly off the chord between its ends (ours; 0.1 s at 30 m/s on a
#: 100 m radius bends ~1 cm off the chord, so 1 m is generous).
MOTION_SLACK_M = 1.0
#: Fastest plausible vehicle [m/s] (360 km/h, above any road vehicle). A vehicle that moved
#: faster over a step jumped (SUMO teleports a stuck vehicle, or a user moved it): it takes part
#: in no pair during that step, and does not widen every other pair's search margin.
MAX_PLAUSIBLE_SPEED_M_S = 100.0


def unseen_reason(link_reason: np.ndarray) -> np.ndarray:
    """(n,) why a face pair has no link in view, from its links' expected reasons (n, 2, 2): the
    smallest non-OK code (OUT_OF_FOV before OCCLUDED before BELOW_THRESHOLD ...)."""
    codes = np.where(link_reason == 0, np.iinfo(np.int8).max, link_reason).reshape(len(link_reason), 4)
    return codes.min(axis=1).astype(np.int8)


@dataclass
class _StepPoses:
    """One SUMO step's poses for :meth:`VlpPlugin.estimate`: the present vehicles at every
    window edge (edge-major rows, ``n_veh`` per edge), their unit positions, which moved
    plausibly, and the pair search's motion margin [m]."""

    times_s: np.ndarray  # the step's VLP instants (window ends)
    v_e: Vehicles
    units_e: np.ndarray
    n_veh: int
    n_edges: int
    ok: np.ndarray
    margin_m: float

    def at_edge(self, first: int) -> slice:
        """The rows from window edge ``first`` to the last."""
        return slice(first * self.n_veh, None)


@dataclass(frozen=True)
class Keep:
    """What a :class:`VlpPlugin` keeps besides its latest instant (:attr:`VlpPlugin.current`)."""

    #: each step's estimate rows for :meth:`VlpPlugin.finalize` (a run with output files);
    #: without, memory does not grow with the run
    rows: bool = True
    #: per-link measurement rows of the latest step (:meth:`VlpPlugin.take_links`)
    links: bool = False
    #: the latest instant's candidate pairs not in view with their reasons
    #: (:meth:`VlpPlugin.link_reasons`: the runner's relations table)
    unseen: bool = False
    #: the estimate rows are written to a table: every column of docs/schema.md, the step's SUMO
    #: context among them; else only an availability join reads them (a study's): its columns
    #: (:data:`vvlp_sumo.study.availability.ESTIMATES_INPUTS`), no context, no errors
    table: bool = True


class VlpPlugin:
    def __init__(
        self,
        cfg: Config,
        methods: list[Estimator],
        history: PoseHistory,
        seed: int,
        keep: Keep = Keep(),
        pair_filter=None,
        obstacles=None,
    ):
        """``keep``: what the plugin keeps besides :attr:`current` (:class:`Keep`);
        ``pair_filter``: optional (t_s, ego idx, target idx) -> mask of the candidate pairs to
        evaluate in the step ending at t_s (a replay's pairs of interest), None: all; one with a
        ``pairs(t_s)`` method returning (ego idx, target idx) names the vehicle pairs it keeps,
        and the candidates are their face pairs (:func:`vvlp_sumo.geometry.face_pairs_of`: the
        same test, no search; a study's relations, :class:`.relation_rows.RelationPairs`);
        ``obstacles``: static obstacles (:class:`vvlp_sumo.obstacles.Obstacles`: buildings) that
        block the links crossing them (``context["underground"]``, by registry index, marks the
        vehicles in a tunnel, below them), None: none."""
        self.cfg, self.methods, self.history = cfg, methods, history
        #: the SUMO-free pair stage with its per-pair state (running fixes' previous instant,
        #: tracks), carried across steps
        self.stage = pair_stage.PairStage(cfg, methods)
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
        self.pending: list[dict] = []
        self.keep_links, self.keep_unseen, self.keep_rows = keep.links, keep.unseen, keep.rows
        self.keep_table = keep.table
        self._links: list[dict] = []  # with keep.links: the latest step's link rows (take_links)
        #: the latest instant's pairs, measurements, fixes, tracked methods' velocities (vx, vy)
        #: and the true TX 1 in the ego face frame ``tx1_xy_m`` (run-time API)
        self.current: dict = {}
        self.pair_filter = pair_filter
        self.obstacles = obstacles

    # ----------------------------------------------------------------- a step's instants
    def estimate(
        self, times_s: np.ndarray, present_idx: np.ndarray, equipped_mask: np.ndarray, context: dict | None = None
    ) -> list[int]:
        """Run the pipeline at the VLP instants ``times_s`` of one SUMO step, all at once.

        Candidate pairs come from the poses at the last instant (range with a margin for the
        step's motion); each instant then has its own geometry, visibility and occlusion.
        Returns the number of pairs in view per instant."""
        step = self._step_poses(np.atleast_1d(np.asarray(times_s, float)), present_idx)
        # the step's conditions (weather.schedule, daylight.schedule: they change between steps)
        weather, daylight = self.cfg.weather.at(step.times_s[-1]), self.cfg.daylight.at(step.times_s[-1])
        ps, e_pos, g_pos = self._candidates(step, present_idx, equipped_mask, daylight)
        n, k_n = len(ps.ego), step.times_s.size
        self.current = {
            "time_s": float(step.times_s[-1]),
            "pairs": ps,
            "fixes": {},
            "velocity": {},
            "tx1_xy_m": None,
            "measurements": None,
            "unseen": None,
        }
        if n == 0:
            return [0] * k_n
        # the noise of a step depends only on the seed and the step's last instant, so a resumed
        # run (or any subset of steps) draws exactly what the uninterrupted run drew
        step_key = int(round(step.times_s[-1] / self.period_s))
        rng = np.random.default_rng(np.random.SeedSequence(self.seed_seq.entropy, spawn_key=(step_key,)))
        m, tx0, tx1, sep = self._measure(step, ps, e_pos, g_pos, rng, weather, daylight)
        m = blank_links(m, self._blocked(step, ps, e_pos, g_pos, m, tx1, sep, context).reshape(k_n * n, 2, 2))
        return self._fix(step, ps, m, tx0, tx1, sep, rng, context)

    def _step_poses(self, times_s: np.ndarray, present_idx: np.ndarray) -> _StepPoses:
        """The present vehicles at every window edge of the step and the step's motion margin."""
        # the windows' edges; back-to-back windows (the default) share theirs: a window starts
        # where the previous one ended (k + 1 edges, not 2 k)
        if self._windows_abut:
            edges = np.concatenate([[times_s[0] - self.window_s], times_s])
        else:
            edges = np.concatenate([times_s - self.window_s, times_s])
        # the present vehicles at every edge (edge-major rows): the first edge is the step's
        # first window start, the last one its last instant
        n_veh, n_edges = len(present_idx), len(edges)
        v_e = self.history.vehicles_at(np.repeat(edges, n_veh), np.tile(present_idx, n_edges))
        v_last = take_rows(v_e, slice((n_edges - 1) * n_veh, None))
        moved = np.hypot(v_last.x_m - v_e.x_m[:n_veh], v_last.y_m - v_e.y_m[:n_veh])
        span_s = times_s[-1] - (times_s[0] - self.window_s)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(moved) & (moved <= MAX_PLAUSIBLE_SPEED_M_S * span_s + MOTION_SLACK_M)
        # two vehicles' distance changes over the step by at most the sum of their displacements
        margin_m = 2.0 * float(moved[ok].max(initial=0.0)) + MOTION_SLACK_M
        return _StepPoses(times_s, v_e, unit_positions(v_e), n_veh, n_edges, ok, margin_m)

    def _candidates(self, step: _StepPoses, present_idx, equipped_mask, daylight: str):
        """The step's face pairs to evaluate: within range at its last instant, filtered by the
        replay's pairs of interest, egos with receivers and target faces that are lit."""
        at_last = step.at_edge(step.n_edges - 1)
        v_last, units_last = take_rows(step.v_e, at_last), step.units_e[at_last]
        usable = equipped_mask & step.ok
        keep_masks = []
        named = getattr(self.pair_filter, "pairs", None)
        if named is not None:  # a filter naming its vehicle pairs: their face pairs, no search
            ego, target = named(float(step.times_s[-1]))
            pos_of = np.full(len(self.history.registry.ids), -1)
            pos_of[present_idx] = np.arange(len(present_idx))
            e_pos, g_pos = pos_of[ego], pos_of[target]
            both = (e_pos >= 0) & (g_pos >= 0)
            both[both] = usable[e_pos[both]] & usable[g_pos[both]]
            ps, e_pos, g_pos = face_pairs_of(
                v_last, present_idx, e_pos[both], g_pos[both], self.max_range_m, step.margin_m, units_last
            )
        else:
            ps, e_pos, g_pos = candidate_face_pairs(
                v_last, present_idx, usable, self.max_range_m, step.margin_m, units_last
            )
            if self.pair_filter is not None and len(ps.ego):
                keep_masks.append(self.pair_filter(float(step.times_s[-1]), ps.ego, ps.target))
        light_count = self.history.registry.light_counts()
        if len(ps.ego) and (light_count < 2).any():  # receivers only where a face has two lights
            keep_masks.append(light_count[ps.ego] == 2)
        if len(ps.ego):  # a target face whose lights are off sends nothing (the lights policy)
            lit = self.history.registry.lit(daylight == "night")
            if not lit.all():
                keep_masks.append(lit[ps.target, ps.target_face])
        if keep_masks:
            keep = np.flatnonzero(np.logical_and.reduce(keep_masks))
            ps, e_pos, g_pos = take_rows(ps, keep), e_pos[keep], g_pos[keep]
        return ps, e_pos, g_pos

    def _measure(self, step: _StepPoses, ps: PairSet, e_pos, g_pos, rng, weather: str, daylight: str):
        """The pairs' geometry and link budgets at every window edge, and their measurements at
        each instant (instant-major rows); a single-light target's TX 2 is LIGHTS_OFF. Returns
        (measurements, TX positions at the windows' starts and ends, RX separations)."""
        n, k_n = len(ps.ego), step.times_s.size
        m_rows = k_n * n
        # the windows' ends start at row end0
        end0 = n if self._windows_abut else m_rows
        block = np.arange(step.n_edges)[:, None] * step.n_veh
        tx_e, bore_e, sep_e = face_pair_geometry(
            step.units_e,
            face_normals(step.v_e),
            (block + e_pos).ravel(),
            (block + g_pos).ravel(),
            ps.tile(step.n_edges),
            face_pitch_rad(step.v_e),  # the vehicles' own frames, pitched with the road
        )
        g, lb = face_budgets(tx_e, bore_e, sep_e, self.model, weather, daylight)
        start = slice(0, 4 * m_rows)
        end = start if self._frozen_channel else slice(4 * end0, 4 * (end0 + m_rows))
        m = measure_from_budgets(
            take_rows(g, start), take_rows(lb, start), take_rows(g, end), take_rows(lb, end), self.model, rng, daylight
        )
        single = self.history.registry.light_counts()[np.tile(ps.target, k_n)] == 1
        if single.any():  # a single-light target (a motorcycle) has no TX 2
            absent = np.zeros((m_rows, 2, 2), bool)
            absent[single, :, 1] = True
            m = blank_links(m, absent, Reason.LIGHTS_OFF)
        return m, tx_e[:m_rows], tx_e[end0 : end0 + m_rows], sep_e[:m_rows]

    def _blocked(self, step: _StepPoses, ps: PairSet, e_pos, g_pos, m, tx1, sep, context) -> np.ndarray:
        """(k, n, 2, 2) the links with no line of sight at each instant: another vehicle's or a
        person's footprint on their level, a building's outline, or two levels of the network."""
        n, k_n = len(ps.ego), step.times_s.size
        # the instants themselves are the last k edges (window ends)
        at_times = step.at_edge(step.n_edges - k_n)
        # occlusion only matters for pairs with a link in view by its budget at some instant
        visible = np.flatnonzero((m.expected_reason == Reason.OK).reshape(k_n, n, 4).any(axis=(0, 2)))
        blocked = np.zeros((k_n, n, 2, 2), bool)
        if visible.size:
            vis, e_vis, g_vis = take_rows(ps, visible), e_pos[visible], g_pos[visible]
            units = step.units_e[at_times]
            sub = occluded_links(take_rows(step.v_e, at_times), units, k_n, vis, e_vis, g_vis, step.margin_m)
            blocked[:, visible] = sub.reshape(k_n, visible.size, 2, 2)
            if self.obstacles is not None:  # a building's outline between the two faces
                ends = link_ends_xy(units, k_n, e_vis, g_vis, vis.ego_face, vis.target_face)
                walls = self.obstacles.blocked(*ends).reshape(k_n, visible.size, 2, 2)
                underground = (context or {}).get("underground")
                if underground is not None:  # both in a tunnel: below the buildings
                    walls[:, underground[vis.ego] & underground[vis.target]] = False
                blocked[:, visible] |= walls
        if self.history.has_height:  # a deck or a tunnel roof between two levels of the network
            v_e = step.v_e
            base = np.arange(step.n_edges - k_n, step.n_edges)[:, None] * step.n_veh  # the instants' first rows
            re, rg = (base + e_pos).ravel(), (base + g_pos).ravel()
            pitch = face_pitch_rad(v_e)  # (the world's heights: the pitched frames turned back)
            pitch = None if pitch is None else pitch[re, np.tile(ps.ego_face, k_n)]
            blocked |= separated_levels(tx1, sep, pitch).reshape(k_n, n, 2, 2)
            # ... between the lights, or between the vehicles' own points on the network (SUMO's
            # positions: a lane shape steeper than any road joins two levels, docs/real_networks.md)
            dh = np.hypot(v_e.x_m[rg] - v_e.x_m[re], v_e.y_m[rg] - v_e.y_m[re])
            blocked |= different_levels(dh, v_e.ground_z_m[rg] - v_e.ground_z_m[re]).reshape(k_n, n, 1, 1)
        return blocked

    def _fix(self, step: _StepPoses, ps: PairSet, m, tx0, tx1, sep, rng, context) -> list[int]:
        """The pair stage over the rows in view (running inputs, fixes, bounds), the latest
        instant's :attr:`current` and the rows kept for :meth:`finalize`; the pairs in view per
        instant."""
        times_s, n = step.times_s, len(ps.ego)
        k_n = times_s.size
        m_rows = k_n * n
        # rows: instant-major (k, pair); vehicles of row r: its ego and target at its instant
        t_rows, rep = np.repeat(times_s, n), ps.tile(k_n)
        # a fix describes its window's middle: TX positions there (SUMO's motion is linear within a
        # step, so the mean of the window's ends)
        tx_mid = 0.5 * (tx0 + tx1)
        # TX 1's velocity in the ego face frame over the window (SUMO's motion is linear in a step)
        tx1_velocity = (tx1[:, 0, :2] - tx0[:, 0, :2]) / self.window_s
        batch = pair_stage.PairBatch(
            pair_stage.pair_keys(rep.ego, rep.target, rep.ego_face, rep.target_face),
            t_rows,
            m.bearing_rad,
            m.bearing_std_rad,
            m.range_m,
            m.range_std_m,
            sep,
            self._displacement_xy(t_rows, rep, tx_mid),
            tx_mid,
            self._previous_displacement_xy(t_rows, rep, tx_mid, tx1_velocity) if self.stage.bound_only else None,
        )
        # in view: a link the budget carries above the detection threshold (deterministic, the
        # same pairs in every fidelity; this window's noise may still miss its detection)
        seen = (m.expected_reason == Reason.OK).reshape(m_rows, -1).any(-1)
        sel = np.flatnonzero(seen)
        counts = np.bincount(sel // n, minlength=k_n).tolist()
        if self.keep_unseen:
            unseen = (k_n - 1) * n + np.flatnonzero(~seen[(k_n - 1) * n :])
            self.current["unseen"] = (take_rows(rep, unseen), unseen_reason(m.expected_reason[unseen]))
        if sel.size == 0:
            return counts
        fixes, crlb, velocity = self.stage.run(batch, None if self.stage.bound_only else rng, sel)
        rows_ps, m = take_rows(rep, sel), take_rows(m, sel)
        if self.keep_links:
            self._links.append({"time_s": t_rows[sel], "pairs": rows_ps, "m": m})
        last = np.flatnonzero(t_rows[sel] == times_s[-1])
        every = last.size == sel.size
        pick = (lambda c: c) if every else (lambda c: take_rows(c, last))
        tx1_xy = rows(np.ascontiguousarray(tx1[:, 0, :2]), sel)
        self.current.update(
            pairs=pick(rows_ps),
            measurements=pick(m),
            fixes={k: pick(f) for k, f in fixes.items()},
            velocity={k: tuple(v if every else v[last] for v in vxy) for k, vxy in velocity.items()},
            tx1_xy_m=tx1_xy if every else tx1_xy[last],  # the truth a perfect receiver would fix
        )
        if not self.keep_rows:
            return counts
        self.pending.append(
            {
                "time_s": t_rows[sel],
                "pairs": rows_ps,
                "fixes": fixes,
                "crlb": crlb,
                "velocity": velocity,
                "mobility_m": pair_stage.mobility_error_m(self.cfg, rows(tx1_velocity, sel)),
                "ctx": schema.row_context(context or {}, rows_ps) if self.keep_table else {},
            }
        )
        return counts

    def _previous_displacement_xy(
        self, t_rows: np.ndarray, rep: PairSet, tx_mid: np.ndarray, tx1_velocity: np.ndarray
    ) -> np.ndarray:
        """(rows, 2) TX 1 at the displacement instant one period before each row's: for the bound
        fidelity's rows without a previous instant. At the window's middle it is the window's TX
        1 moved back one period along the window's motion (exact while that period lies inside
        the SUMO step, as for a step's last instant at 100 Hz and 0.1 s steps); else from the
        pose history."""
        if self.cfg.positioning.running_fix_displacement == "measurement_instants":
            return tx_mid[:, 0, :2] - tx1_velocity * self.period_s
        return self._displacement_xy(t_rows - self.period_s, rep, tx_mid)

    def _displacement_xy(self, t_rows: np.ndarray, rep: PairSet, tx_mid: np.ndarray) -> np.ndarray:
        """(rows, 2) TX 1 at each row's running-fix displacement instant (pair_stage): the window's
        middle, or under ``survey_interval_ends`` its interval's end, up to one VLP period after the
        instant; a pose beyond the latest SUMO snapshot is extrapolated along the step's motion."""
        if self.cfg.positioning.running_fix_displacement == "measurement_instants":
            return tx_mid[:, 0, :2]
        t = pair_stage.displacement_instant_s(self.cfg, t_rows)
        return self._tx1_face_xy(rep.ego, rep.target, rep.ego_face, rep.target_face, t, extrapolate_s=self.period_s)

    def restore(
        self, times_s: np.ndarray, present_idx: np.ndarray, equipped_mask: np.ndarray, context: dict | None = None
    ) -> None:
        """Recompute a step whose rows are written already (a resumed run's last step): its
        per-pair state (running fixes' previous instant, tracks) is restored, its rows dropped."""
        self.estimate(times_s, present_idx, equipped_mask, context)
        self.pending, self._links = [], []

    def take_links(self, registry_ids: list) -> schema.Block | None:
        """The links table rows gathered since the last call (docs/schema.md, links)."""
        if not self._links:
            return None
        frames = [schema.links_block(item["time_s"], item["pairs"], item["m"], registry_ids) for item in self._links]
        self._links = []
        return concat_blocks(frames)

    def link_reasons(self, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
        """(n,) for vehicle pairs (registry indices) at the latest instant: OK where some face pair
        of theirs is in view, else why not (:func:`unseen_reason` of their candidate face
        pairs), -1 where they were no candidate face pair (faces not toward each other, or out
        of range)."""
        out = np.full(len(ego), -1, np.int8)
        key = pair_stage.vehicle_pair_keys
        want = key(ego, target)
        unseen = self.current.get("unseen")
        if unseen is not None and len(unseen[0].ego):
            # a pair with several unseen face pairs: the smallest reason among them (sorted by
            # pair, then reason: the first row of each pair's run)
            keys, reasons = key(unseen[0].ego, unseen[0].target), np.asarray(unseen[1])
            order = np.lexsort((reasons, keys))
            keys, reasons = keys[order], reasons[order]
            first = np.r_[True, keys[1:] != keys[:-1]]
            keys, reasons = keys[first], reasons[first]
            at = np.clip(np.searchsorted(keys, want), 0, len(keys) - 1)
            hit = keys[at] == want
            out[hit] = reasons[at[hit]]
        seen = self.current.get("pairs")
        if seen is not None and len(seen.ego) and self.current.get("measurements") is not None:
            out[pair_stage.in_sorted(np.sort(key(seen.ego, seen.target)), want)] = 0
        return out

    # ----------------------------------------------------------------- errors
    def finalize(self, up_to_s: float, registry_ids: list, force: bool = False) -> schema.Block | None:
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
        return concat_blocks([self._columns(p, registry_ids) for p in ready])

    def covered_until_s(self) -> float | None:
        """The time the history must reach for every pending estimate's following period (None
        if nothing is pending)."""
        if not self.pending:
            return None
        return (
            float(max(pair_stage.error_reference_s(self.cfg, p["time_s"].max()) for p in self.pending)) + self.period_s
        )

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
        tile = lambda a: np.tile(a, k)
        xy = self._tx1_face_xy(tile(ps.ego), tile(ps.target), tile(ps.ego_face), tile(ps.target_face), t)
        return xy.reshape(k, len(t0), 2).transpose(1, 0, 2), (t.reshape(k, len(t0)) - t0).T

    def _columns(self, p: dict, registry_ids: list) -> schema.Block:
        """The estimates rows of one pending batch (docs/schema.md, estimates): errors against
        the truth over the following period (pair_stage), now that the history covers it; for
        a join (not :attr:`Keep.table`) its columns, with whether the truth is known."""
        sqrt_crlb = np.stack([pair_stage.sqrt_crlb_m(c) for c in p["crlb"].values()])
        # a tracked fix moves on with its track: no lag at constant relative velocity
        mobility = np.stack(
            [np.zeros_like(p["mobility_m"]) if v in p["velocity"] else p["mobility_m"] for v in p["fixes"]]
        )
        ps, t_ref = p["pairs"], pair_stage.error_reference_s(self.cfg, p["time_s"])
        if not self.keep_table:  # the truth at the error reference scores a fix: known or not
            known = self.history.known_at(t_ref, ps.ego) & self.history.known_at(t_ref, ps.target)
            return schema.join_rows_block(p["time_s"], ps, p["fixes"], known, sqrt_crlb, mobility, registry_ids)
        if self.stage.bound_only:  # no fixes, no errors: the truth at the error reference only
            truth = self._tx1_face_xy(ps.ego, ps.target, ps.ego_face, ps.target_face, t_ref)
            nan = np.full(len(t_ref), np.nan)
            errors = [(nan, nan)] * len(p["fixes"])
        else:
            follow, follow_dt = self._follow_truth(p)
            truth = follow[:, 0]
            errors = [
                pair_stage.errors_m(f.x_m, f.y_m, truth, follow, p["velocity"].get(name), follow_dt)
                for name, f in p["fixes"].items()
            ]
        return schema.estimates_block(
            p["time_s"],
            ps,
            p["fixes"],
            truth,
            np.stack([e[0] for e in errors]),
            np.stack([e[1] for e in errors]),
            sqrt_crlb,
            mobility,
            p["ctx"],
            registry_ids,
            p.get("velocity"),
        )
