"""Drive SUMO through libsumo (sumo-gui through TraCI) and run the VLP plugin at its own rate.

The runner owns ``simulationStep``: after each SUMO step it snapshots every vehicle's pose, then
runs the plugin at every VLP instant inside the step (SUMO step length and VLP rate are
independent), and writes finished estimates in chunks. Its parts: the SUMO process
(:mod:`.session`), each step's snapshot (:mod:`.step_snapshot`, reading SUMO through
:mod:`.fleet_reader`), the run folder and resume (:mod:`.run_outputs`), the lanes and road classes
(:mod:`.network`), the relations rows (:mod:`.relation_rows`) and the GUI (:mod:`.gui`).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from ..allocator import keep_freed_memory
from ..config import Config
from ..errors import VvlpError, interrupted
from ..obstacles import Obstacles
from ..positioning import Estimator
from .fleet_reader import FleetReader
from .gui import GuiOptions, GuiView
from .history import PoseHistory, Registry
from .network import LaneCodes, RoadNetwork, obstacle_polygons
from .plugin import Keep, VlpPlugin
from .relation_rows import RelationPairs, relation_rows, step_relations
from .replay import Replay
from .run_options import RunOptions
from .run_outputs import RunOutputs, RunStats, run_manifest
from .session import SumoSession
from .step_snapshot import StepSnapshots
from .vlp_clock import VlpClock


def _controlled(manifest: Path) -> bool:
    """Whether a run folder's manifest says it was a controlled run (False where it cannot be
    read: resuming then says what is wrong with it)."""
    try:
        return bool(json.loads(manifest.read_text()).get("control"))
    except (OSError, ValueError, AttributeError):  # (UnicodeDecodeError is a ValueError)
        return False


def vlp_span(replay: Replay | None, begin_s: float | None, duration_s: float | None):
    """(begin [s], duration [s] or None, span label) of a run: as given, or for a replay without
    them its recorded span ("recorded"), with a duration but no begin from its first sample (a
    recording starts at any time); else from 0."""
    if replay is not None and begin_s is None and duration_s is None:
        return replay.first_s, max(replay.end_s - replay.first_s, 0.0) or None, "recorded"
    if replay is not None and begin_s is None:
        begin_s = replay.first_s
    return (0.0 if begin_s is None else begin_s), duration_s, None


class SumoRun:
    """A SUMO run with the VLP plugin. Use as a context manager, or call start/step/close.

    ``options`` (:class:`.run_options.RunOptions`, or its fields as keywords); ``out_dir``: the run
    folder (None: nothing written), or ``outputs`` an open one (:meth:`resume`); ``gui``: watch in
    sumo-gui (``True``: the defaults, or :class:`.gui.GuiOptions`).

    Run-time API: after :meth:`start`, ``plugin.current`` holds the latest instant's pairs
    (registry indices; names in ``registry.ids``), measurements and fixes per method; :attr:`sumo`
    the SUMO API for queries of one's own between steps.

    ``availability_sink``: takes the estimates and relations instead of the folder
    (:class:`.run_outputs.RunOutputs`' ``sink``: a study's run,
    :func:`vvlp_sumo.study.execute.execute_run`). ``relation_pairs_only``: evaluate only the
    face pairs of each step's relations where that leaves their results as they are (a run whose
    estimates serve its availability alone, docs/availability.md): with the relations table,
    uncontrolled, the ``bound`` fidelity sampling instants more than a VLP period apart (no
    pair's result then depends on another instant's); else every pair. The manifest's
    ``evaluated_pairs`` says which (``relations`` or ``all``).
    """

    def __init__(
        self,
        sumocfg: str | Path,
        cfg: Config,
        methods: list[Estimator],
        options: RunOptions | None = None,
        *,
        out_dir: str | Path | None = None,
        outputs: RunOutputs | None = None,
        gui: bool | GuiOptions = False,
        manifest_extra: dict | None = None,
        overwrite: bool = False,
        control=None,
        availability_sink=None,
        relation_pairs_only: bool = False,
        **option_fields,
    ):
        options = options or RunOptions(**option_fields)
        self.sumocfg, self.cfg, self.methods, self.options = Path(sumocfg), cfg, methods, options
        #: recorded trajectories replayed exactly (a .replay.parquet beside the .sumocfg), or None
        self.replay = Replay.beside(self.sumocfg)
        #: "recorded" when the VLP span is a replay's recorded span (neither begin nor duration given)
        span = vlp_span(self.replay, options.begin_s, options.duration_s)
        self.begin_s, self.duration_s, self.span = span
        self.vlp_begin_s = self.begin_s  # (SUMO's time at the end of the warm-up, set by start)
        self.gui = GuiOptions() if gui is True else (gui or None)
        self.session = SumoSession(self.sumocfg, options.seed, options.sumo_args, self.replay, self.gui)
        self.registry = Registry()
        self.history = PoseHistory(self.registry, keep=64)
        self.clock = VlpClock(cfg)
        if outputs is None and out_dir is not None:
            manifest = run_manifest(self.sumocfg, cfg, [m.name for m in methods], options, span, self.replay)
            manifest = {**manifest, **(manifest_extra or {})}
            outputs = RunOutputs.create(out_dir, manifest, options, overwrite, sink=availability_sink)
        self.outputs = outputs
        #: when resuming: the last VLP instant already written; earlier steps only move SUMO
        self.replay_until_s = outputs.written_until_s if outputs else None
        #: set by start: the plugin, the road network, the lanes seen, the step snapshots
        self.plugin: VlpPlugin | None = None
        self.network = RoadNetwork({})
        self.snapshots: StepSnapshots | None = None
        self._view: GuiView | None = None
        self.t_s = 0.0
        self.stats = RunStats()
        #: a per-step hook driving vehicles (:class:`vvlp_sumo.control.loop.ControlLoop`): its
        #: ``before_step(run)`` before SUMO moves, ``after_step(run)`` after the step's VLP
        self.control = control
        self.relation_pairs_only = relation_pairs_only
        self._relation_pairs: RelationPairs | None = None  # set by start where relation_pairs_only

    @classmethod
    def resume(cls, out_dir: str | Path) -> SumoRun:
        """Continue an unfinished run in ``out_dir`` (killed, interrupted or failed) with the
        arguments its manifest records. SUMO is restarted with the same seed and moved on without
        VLP up to the last estimate written; the step that wrote it is recomputed (and not written
        again) to restore the running fixes' previous measurements; output continues from there.
        Noise depends only on the seed and the step, so the result equals an uninterrupted run."""
        from ..positioning import get_methods

        if _controlled(Path(out_dir) / "manifest.json"):
            raise VvlpError(
                f"{out_dir}: a controlled run does not resume (its controllers' state is not saved); "
                "run it again with --overwrite: the same seed drives the same way"
            )
        outputs, options, config = RunOutputs.reopen(out_dir)
        man = outputs.manifest
        only = man.get("evaluated_pairs") == "relations"  # (as the run began)
        methods = get_methods(",".join(man["methods"]))
        return cls(man["sumocfg_resolved"], config, methods, options, outputs=outputs, relation_pairs_only=only)

    @property
    def sumo(self):
        """The SUMO API the run drives (the ``libsumo`` module, or ``traci`` with ``gui``): for
        queries of one's own between steps, e.g. ``run.sumo.vehicle.getSpeed(vid)``."""
        return self.session.api

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        keep_freed_memory()  # the steps' arrays reused instead of faulted in afresh
        api = self.session.open()
        if self.gui:
            self._view = GuiView(api, self.gui, [m.name for m in self.methods], self.cfg)
        # poses are needed from a window before the earliest pending estimate to one period after
        # it; three more snapshots cover the estimates waiting for their follow period
        step_s = api.simulation.getDeltaT()
        self.clock.check_step(step_s)
        only_relations = self.relation_pairs_only and self._relation_pairs_suffice(step_s)
        self.history.resize(math.ceil((self.clock.window_s + self.clock.period_s) / step_s) + 3)
        self.network = RoadNetwork.from_sumo(api)
        shapes = obstacle_polygons(api.polygon, self.cfg.obstacles.polygon_types)
        self._build_stages(api, Obstacles.from_polygons(shapes) if shapes else None, only_relations)
        if self.outputs:
            facts = {"sumo_version": api.getVersion()[1], "step_length_s": step_s, "net_file": self.network.net_file}
            facts["availability_sample_s"] = self.clock.sample_interval_s or step_s  # (the relations' instants apart)
            facts["evaluated_pairs"] = "relations" if only_relations else "all"
            self.outputs.note(**facts, obstacle_polygons=len(shapes))
        self.t_s = t_open = self.session.t_s
        while self.t_s < self.begin_s - 1e-9:  # warm-up: SUMO alone, no VLP
            self.t_s = self.session.step()
        while self.control is not None and not self.control.prepare(self):  # until its vehicles are in
            self.t_s = self.session.step()
        if self.session.loaded_state and self.t_s == t_open:
            # SUMO derives a restored vehicle's pose again in its first step (the angle of one
            # whose body reaches back onto another lane: standing cars turn by up to 37 deg on
            # MoST); VLP begins after that step, not across a turn that never happened
            self.t_s = self.session.step()
        # VLP starts here: at --begin, or later where the scenario starts later (after a loaded state's first step)
        self.vlp_begin_s = self.t_s
        if self.outputs:
            self.outputs.note(vlp_begin_s=self.t_s)
        self.snapshots.take(self.t_s)
        self.clock.start(self.t_s)

    def _build_stages(self, api, obstacles: Obstacles | None, only_relations: bool) -> None:
        """The plugin (keeping what the outputs write; ``only_relations``: evaluating the face
        pairs of the step's relations only) and the step snapshots over SUMO's API."""
        out = self.outputs
        # a run whose estimates go to an availability join (a study's) writes no estimates table
        to_table = out is not None and out.sink is None
        keep = Keep(out is not None, bool(out and out.links), bool(out and out.relations), table=to_table)
        seed = self.options.seed
        pairs = self.replay.pair_filter(self.registry.ids) if self.replay else None
        if only_relations:
            self._relation_pairs = RelationPairs()
            pairs = self._relation_pairs if pairs is None else _both(pairs, self._relation_pairs)
        self.plugin = VlpPlugin(self.cfg, self.methods, self.history, seed, keep, pairs, obstacles)
        reader = FleetReader(api, self.registry, self.cfg, seed, self.options.penetration, self.replay, self.gui)
        underground = obstacles is not None and self.network.has_tunnels
        lanes, forget = LaneCodes(self.network), self.plugin.stage.forget
        context = keep.rows or keep.unseen
        self.snapshots = StepSnapshots(api, reader, self.history, lanes, forget, context, underground, to_table)

    def _relation_pairs_suffice(self, step_s: float) -> bool:
        """Whether evaluating the relations' face pairs only leaves their results as they are: no
        other pair's estimate is read (a relations table; no controller reading its predecessor's
        fixes) and no pair's result depends on another instant or pair (the bound fidelity at one
        sampled instant per step, more than a VLP period apart: analytic noise is drawn over all
        the step's links, a running fix reads the instant one period back)."""
        if not (self.outputs and self.outputs.relations) or self.control is not None:
            return False
        return self.clock.last_only and (self.clock.sample_interval_s or step_s) > self.clock.period_s + 1e-9

    def close(self, status: str = "complete", error: str | None = None) -> None:
        """End the run: ``complete`` (the last estimates finished and written), ``interrupted``
        or ``failed`` (with ``error``: why), the manifest saying so."""
        vlp_end_s = self.t_s
        if self.session.api is not None:
            if self.outputs and status == "complete":
                # the run's end: SUMO steps on without VLP until the last estimates' following
                # period is covered (while it has vehicles; else that period is cut to what is
                # known). Interrupted or failed: those rows are left out; a resume recomputes them.
                self._cover_pending()
                self.outputs.write(self.plugin.finalize(self.t_s, self.registry.ids, force=True))
            self.session.close(complete=status == "complete")
        if self.outputs and self.control is not None:  # what the loop drove, also when cut short
            self.control.write(self.outputs.recorder.out)
        if self.outputs:
            summary = self.stats.summary(self.registry, self.snapshots.teleports if self.snapshots else 0)
            self.outputs.close(
                status, sim_time_s=self.t_s, vlp_end_s=vlp_end_s, **summary, **({"error": error} if error else {})
            )

    def _cover_pending(self) -> None:
        """Step SUMO (no VLP) until the history covers the pending estimates' following period."""
        need = self.plugin.covered_until_s()
        while need is not None and self.t_s < need - 1e-9 and self.session.traffic_left():
            try:
                self.t_s = self.session.step()
            except VvlpError:  # SUMO could not go on: the period stays cut
                return
            self.snapshots.take(self.t_s)

    def __enter__(self) -> SumoRun:
        try:
            self.start()
        except BaseException as exc:  # a failed or interrupted start still ends the manifest
            self.__exit__(type(exc), exc, None)
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None and interrupted(exc):
            self.close("interrupted")
        elif exc_type is not None:
            self.close("failed", error=str(exc).strip() or exc_type.__name__)
        else:
            self.close("complete")

    # ------------------------------------------------------------------ stepping
    @property
    def finished(self) -> bool:
        over = self.duration_s is not None and self.t_s >= self.vlp_begin_s + self.duration_s - 1e-9
        return over or not self.session.traffic_left()

    def step(self) -> int:
        """One SUMO step and the VLP instants inside it; returns the pairs evaluated."""
        t0 = time.perf_counter()
        t_before = self.t_s
        if self.control is not None:
            self.control.before_step(self)
        self.t_s = self.session.step(finish=False)
        present, equipped, ctx = self.snapshots.take(self.t_s)
        self.stats.vehicle_s += (len(present) - self.snapshots.persons_present) * (self.t_s - t_before)
        t1 = time.perf_counter()
        times = self.clock.instants(self.t_s, self.history.span_s[0])
        rels = None
        if self.outputs and self.outputs.relations and times:  # the relations of the latest snapshot
            rels = step_relations(times[-1], self.history, ctx, self.cfg, self.snapshots.lanes, self.snapshots.parked)
            if self._relation_pairs is not None:
                self._relation_pairs.set(rels)
        if times and self.replay_until_s is not None and times[-1] <= self.replay_until_s + 1e-9:
            # resuming: these instants are written already; the last step written restores the state
            if times[-1] >= self.replay_until_s - 1e-9:
                self.plugin.restore(np.array(times), present, equipped, ctx)
            times, rels = [], None
        counts = self.plugin.estimate(np.array(times), present, equipped, ctx) if times else []
        self.stats.pairs_per_instant += counts
        gui_s = 0.0
        if self._view is not None:  # draw, then finish the step: markers and vehicles of one instant
            gui_s = self._view.show(
                self.plugin.current if times else {}, self.history, self.t_s, self.session.finish_step
            )
            self.stats.wall_s["gui"] = self.stats.wall_s.get("gui", 0.0) + gui_s
        if self.outputs:
            ids = self.registry.ids
            relations = None
            if rels is not None:
                relations = relation_rows(rels, self.history, ctx, self.plugin, self.cfg, self.snapshots.lanes)
            self.outputs.write(self.plugin.finalize(self.t_s, ids), self.plugin.take_links(ids), relations)
        if self.control is not None:
            self.control.after_step(self)
        wall = self.stats.wall_s
        wall["sumo"] += t1 - t0
        wall["vlp"] += time.perf_counter() - t1 - gui_s
        return int(sum(counts))

    def run(self, progress=None) -> None:
        """Step to the end (or ``duration_s``); ``progress(sim_seconds)`` after each step."""
        last = self.t_s
        while not self.finished:
            self.step()
            if progress:
                progress(self.t_s - last)
                last = self.t_s


def _both(first, second):
    """A pair filter keeping the pairs both filters keep."""
    return lambda t_s, ego, target: first(t_s, ego, target) & second(t_s, ego, target)
