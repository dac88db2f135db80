"""Drive SUMO through libsumo (sumo-gui through TraCI) and run the VLP plugin at its own rate.

libsumo holds global state: one simulation per process (never two at once, never in threads).
The runner owns ``simulationStep``: after each SUMO step it snapshots every vehicle's pose, then
runs the plugin at every VLP instant inside the step (SUMO step length and VLP rate are
independent), and writes finished estimates in chunks. What it reads of SUMO's vehicles
(equipment, lights, poses, persons) is :mod:`.fleet_reader`'s; the lanes and road classes
:mod:`.network`'s.
"""

from __future__ import annotations

import contextlib
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__
from ..allocator import keep_freed_memory
from ..config import Config
from ..errors import VvlpError, interrupted
from ..obstacles import Obstacles
from ..positioning import Estimator
from ..recorder import Recorder
from .fleet_reader import INVALID_POSITION_M, FleetReader
from .gui import GuiOptions, GuiView, close_gui, launch
from .history import PoseHistory, Registry, Snapshot
from .network import LaneCodes, RoadNetwork, obstacle_polygons
from .plugin import VlpPlugin
from .relation_rows import relation_rows
from .replay import Replay
from .sumo_output import redirected
from .sumo_programs import sumo_binary


class _Captured:
    text = ""


@contextlib.contextmanager
def _captured_stderr():
    """Capture what SUMO's C++ core writes to file descriptor 2 (it bypasses sys.stderr), so its
    messages can become part of our one-line error."""
    result = _Captured()
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            with redirected((2,), tmp):
                yield result
        finally:
            tmp.seek(0)
            result.text = tmp.read().decode(errors="replace")


def _check_arguments(penetration: float, duration_s, chunk_rows: int, begin_s) -> None:
    """One-line errors for run arguments out of range (named by their command-line flags)."""
    if not 0.0 <= penetration <= 1.0:
        raise VvlpError(f"--penetration {penetration:g}: expected a share in [0, 1]")
    if duration_s is not None and not (duration_s > 0 and math.isfinite(duration_s)):
        raise VvlpError(f"--duration {duration_s:g}: expected a positive, finite number of seconds")
    if not chunk_rows >= 1:
        raise VvlpError(f"--chunk-rows {chunk_rows}: expected at least 1 row per part")
    if begin_s is not None and not begin_s >= 0:
        raise VvlpError(f"--begin {begin_s:g}: expected a non-negative time in seconds")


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

    Run-time API: after :meth:`step`, ``plugin.current`` holds the latest instant's pairs
    (registry indices; names in ``registry.ids``), measurements and fixes per method.
    """

    def __init__(
        self,
        sumocfg: str | Path,
        cfg: Config,
        methods: list[Estimator],
        seed: int = 0,
        penetration: float = 1.0,
        duration_s: float | None = None,
        out_dir: str | Path | None = None,
        sumo_args: tuple[str, ...] = (),
        gui: "bool | GuiOptions" = False,
        manifest_extra: dict | None = None,
        begin_s: float | None = None,
        overwrite: bool = False,
        chunk_rows: int = 200_000,
        measurements: bool = False,
        availability: bool = False,
    ):
        self.sumocfg = Path(sumocfg)
        _check_arguments(penetration, duration_s, chunk_rows, begin_s)
        #: recorded trajectories replayed exactly (a .replay.parquet beside the .sumocfg), or None
        self.replay = Replay.beside(self.sumocfg)
        #: "recorded" when the VLP span is a replay's recorded span (neither begin nor duration given)
        begin_s, duration_s, self.span = vlp_span(self.replay, begin_s, duration_s)
        self.begin_s = begin_s
        self.vlp_begin_s = begin_s  # (SUMO's time at the end of the warm-up, set by start)
        self.cfg, self.methods, self.seed = cfg, methods, seed
        self.penetration, self.duration_s = penetration, duration_s
        self.sumo_args = tuple(sumo_args)
        #: how sumo-gui shows the run (None: no GUI; ``gui=True``: the defaults)
        self.gui = GuiOptions() if gui is True else (gui or None)
        self._view: GuiView | None = None
        self.registry = Registry()
        period = cfg.timing.period_s()
        self.history = PoseHistory(self.registry, keep=64)
        self.plugin = VlpPlugin(cfg, methods, self.history, seed, keep_links=measurements and out_dir is not None)
        self.period_s = period
        if self.replay is not None:
            replay = self.replay
            self.plugin.pair_filter = lambda t, ego, target: replay.allowed(
                t, [self.registry.ids[i] for i in ego], [self.registry.ids[i] for i in target]
            )
        self.recorder = None
        if out_dir is not None:
            manifest = self._manifest(measurements, availability)
            self.recorder = Recorder(
                out_dir, {**manifest, **(manifest_extra or {})}, overwrite=overwrite, chunk_rows=chunk_rows
            )
        self._sumo = None
        self._pois: set[str] = set()
        #: the road classes of the network SUMO loaded and the lanes seen (set by start)
        self.network = RoadNetwork({})
        self.lanes = LaneCodes(self.network)
        #: SUMO's vehicles and persons read into the registry (set by start)
        self.reader: FleetReader | None = None
        #: with availability (and out_dir): a relations table at every step's last VLP instant
        self.availability = availability and out_dir is not None
        self.plugin.keep_unseen = self.availability
        #: teleports SUMO reported while VLP ran (each breaks off a vehicle's motion)
        self.teleports = 0
        #: which registered vehicles are parked at the latest snapshot
        self._parked = np.zeros(0, bool)
        #: SUMO persons among the latest snapshot's present "vehicles" (occluders)
        self.persons_present = 0
        self._next_k = 0
        self.t_s = 0.0
        self.pairs_per_instant: list[int] = []
        self.wall_s = {"sumo": 0.0, "vlp": 0.0}
        #: simulated vehicle-seconds with VLP (vehicles present x step length, summed)
        self.vehicle_s = 0.0
        #: when resuming: the last VLP instant already written; earlier steps only move SUMO
        self.replay_until_s: float | None = None

    def _manifest(self, measurements: bool, availability: bool) -> dict:
        """What a run folder's manifest records of the run's arguments (resume reads them)."""
        replay = self.replay
        return {
            "vvlp_sumo_version": __version__,
            "sumocfg": str(self.sumocfg),
            "seed": self.seed,
            "penetration": self.penetration,
            "duration_s": self.duration_s,
            "methods": [m.name for m in self.methods],
            "config": self.cfg.to_dict(),
            "numpy_version": np.__version__,
            "begin_s": self.begin_s,
            "span": self.span,
            "sumocfg_resolved": str(self.sumocfg.resolve()),
            "sumo_args": list(self.sumo_args),
            "measurements": bool(measurements),
            "availability": bool(availability),
            "replay": str(replay.source) if replay else None,
            "pairs_file": str(replay.pairs_file) if replay and replay.pairs_file else None,
        }

    @classmethod
    def resume(cls, out_dir: str | Path) -> "SumoRun":
        """Continue an unfinished run in ``out_dir`` (killed, interrupted or failed) with the
        arguments its manifest records. SUMO is restarted with the same seed and moved on without
        VLP up to the last estimate written; the step that wrote it is recomputed (and not written
        again) to restore the running fixes' previous measurements; output continues from there.
        Noise depends only on the seed and the step, so the result equals an uninterrupted run."""
        from ..positioning import get_methods
        from ..recorder import read_run

        data = read_run(out_dir)  # schema version and configuration checked
        recorder = Recorder.reopen(out_dir)
        man = recorder.manifest
        where = f"{Path(out_dir) / 'manifest.json'}"
        try:
            run = cls(
                man["sumocfg_resolved"],
                data.config,
                get_methods(",".join(man["methods"])),
                seed=int(man["seed"]),
                penetration=float(man["penetration"]),
                duration_s=man["duration_s"],
                sumo_args=tuple(man["sumo_args"]),
                begin_s=float(man["begin_s"]),
                measurements=bool(man["measurements"]),
                availability=bool(man.get("availability", False)),
            )
        except KeyError as exc:
            raise VvlpError(f"{where}: no field {exc} (written by an older vvlp-sumo?); cannot resume") from None
        run.recorder = recorder
        run.plugin.keep_links = bool(man["measurements"])
        run.availability = run.plugin.keep_unseen = bool(man.get("availability", False))
        # continue after the last instant every table has (each is written in whole SUMO steps)
        tables = ["estimates"] + (["links"] if run.plugin.keep_links else [])
        tables += ["relations"] if run.availability else []
        lasts = [recorder.last_time_s(t) for t in tables]
        last = None if None in lasts else min(lasts)
        for table in list(recorder.parts):
            recorder.truncate_after(table, -np.inf if last is None else last)
        run.replay_until_s = last
        return run

    @property
    def sumo(self):
        """The SUMO API the run drives (the ``libsumo`` module, or ``traci`` with ``gui``): for
        queries of one's own between steps, e.g. ``run.sumo.vehicle.getSpeed(vid)``."""
        return self._sumo

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        keep_freed_memory()  # the steps' arrays reused instead of faulted in afresh
        self.plugin.keep_rows = self.recorder is not None  # rows only for the output files
        if not self.sumocfg.is_file():
            raise VvlpError(f"{self.sumocfg}: no such SUMO configuration file")
        args = [
            sumo_binary("sumo-gui") if self.gui else "sumo",
            "-c",
            str(self.sumocfg),
            "--seed",
            str(self.seed),
            "--no-step-log",
            "true",
            "--duration-log.disable",
            "true",
            *self.sumo_args,
        ]
        if self.replay is not None:  # the recorded vehicles come from the replay, not as routes
            args += ["--route-files", self.replay.route_files]
        if self.gui:
            # sumo-gui inside the process through libsumo is "highly experimental" (SUMO's Libsumo
            # page) and closing it hung here; TraCI runs sumo-gui as its own process instead
            api, self._gui_proc = launch(args, self.gui)
        else:
            import libsumo as api

            with _captured_stderr() as captured:
                try:
                    api.start(args)
                    failure = None
                except Exception as exc:  # libsumo raises its own exception types with SUMO's message
                    failure = str(exc).strip() or type(exc).__name__
            sumo_errors = [ln.strip() for ln in captured.text.splitlines() if ln.strip()]
            if failure is not None:
                details = " ".join(ln for ln in sumo_errors if ln.startswith("Error")) or failure
                raise VvlpError(f"{self.sumocfg}: SUMO failed to start: {details} ({failure})")
            if sumo_errors:  # warnings while loading: pass them on
                print("\n".join(sumo_errors), file=sys.stderr)
        self._sumo = api
        if self.gui:
            self._view = GuiView(api, self.gui, [m.name for m in self.methods], self.cfg)
        # poses are needed from a window before the earliest pending estimate to one period after
        # it; three more snapshots cover the estimates waiting for their follow period
        step_s = api.simulation.getDeltaT()
        self.history.resize(math.ceil((self.plugin.window_s + self.period_s) / step_s) + 3)
        self.sumo_version = api.getVersion()[1]
        if self.recorder:
            self.recorder.manifest["sumo_version"] = self.sumo_version
            self.recorder.manifest["step_length_s"] = step_s
        self.network = RoadNetwork.from_sumo(api)
        self.lanes = LaneCodes(self.network)
        self.reader = FleetReader(api, self.registry, self.cfg, self.seed, self.penetration, self.replay, self.gui)
        shapes = obstacle_polygons(api.polygon, self.cfg.obstacles.polygon_types)
        self.plugin.obstacles = Obstacles.from_polygons(shapes) if shapes else None
        if self.recorder:
            self.recorder.manifest["net_file"] = self.network.net_file
            self.recorder.manifest["obstacle_polygons"] = len(shapes)
        self.t_s = api.simulation.getTime()
        while self.t_s < self.begin_s - 1e-9:  # warm-up: SUMO alone, no VLP
            self._sumo_step()
        # VLP starts here: at --begin, or later where the scenario starts later (a loaded state)
        self.vlp_begin_s = self.t_s
        if self.recorder:
            self.recorder.manifest["vlp_begin_s"] = self.t_s
        self._snapshot()
        self._next_k = int(math.floor(self.t_s / self.period_s + 1e-9)) + 1

    def close(self, status: str = "complete", error: str | None = None) -> None:
        """End the run: ``complete`` (the last estimates finished and written), ``interrupted``
        or ``failed`` (with ``error``: why), the manifest saying so."""
        vlp_end_s = self.t_s
        if self._sumo is not None:
            if self.recorder and status == "complete":
                # the run's end: SUMO steps on without VLP until the last estimates' following
                # period is covered (while it has vehicles; else that period is cut to what is
                # known). Interrupted or failed: those rows are left out; a resume recomputes them.
                self._cover_pending()
                self.recorder.add("estimates", self.plugin.finalize(self.t_s, self.registry.ids, force=True))
            if self._view is None:
                self._sumo.close()
            else:
                keep = status == "complete" and not self.gui.quit_at_end
                close_gui(self._sumo, self._gui_proc, keep_open=keep, quits=self.gui.quit_at_end)
            self._sumo = None
        if self.recorder:
            self.recorder.close(
                status,
                sim_time_s=self.t_s,
                vlp_end_s=vlp_end_s,
                wall_s=self.wall_s,
                mean_pairs_per_instant=float(np.mean(self.pairs_per_instant)) if self.pairs_per_instant else 0.0,
                vehicles_seen=sum(not vid.startswith("person:") for vid in self.registry.ids),
                persons_seen=sum(vid.startswith("person:") for vid in self.registry.ids),
                teleports=self.teleports,
                vehicle_s=self.vehicle_s,
                equipped_vehicles=int(np.sum(self.registry.equipped)),
                **({"error": error} if error else {}),
            )

    def _cover_pending(self) -> None:
        """Step SUMO (no VLP) until the history covers the pending estimates' following period."""
        need = self.plugin.covered_until_s()
        while need is not None and self.t_s < need - 1e-9 and self._traffic_left():
            try:
                self._sumo_step()
            except VvlpError:  # SUMO could not go on: the period stays cut
                return
            self._snapshot()

    def __enter__(self) -> "SumoRun":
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
        return over or not self._traffic_left()

    def _traffic_left(self) -> bool:
        """Vehicles running or still to come (SUMO's own, and recorded ones of a replay)."""
        pending = self.replay is not None and self.replay.pending(self.t_s)
        return pending or self._sumo.simulation.getMinExpectedNumber() > 0

    def _sumo_step(self, finish: bool = True) -> None:
        """One SUMO step (the replay's vehicles moved to their poses at its end first). With the
        GUI and ``finish=False`` only up to the vehicles' move (``simulation.executeMove``), so
        that markers drawn now show with these poses (gui.py); :meth:`_finish_step` ends it."""
        api = self._sumo
        try:
            if self.replay is not None:
                self.replay.before_step(api, api.simulation.getTime() + api.simulation.getDeltaT())
            if self.gui and not finish:
                # SUMO counts time in ms: the step's end time exactly as getTime() will return it
                end_ms = round(1000 * (api.simulation.getTime() + api.simulation.getDeltaT()))
                api.simulation.executeMove()
                self.t_s = end_ms / 1000.0
                return
            api.simulationStep()
        except Exception as exc:
            raise VvlpError(f"SUMO: {str(exc).strip()}") from None
        self.t_s = api.simulation.getTime()

    def _finish_step(self) -> None:
        """End a step begun with ``_sumo_step(finish=False)``."""
        try:
            self._sumo.simulationStep()
        except Exception as exc:
            raise VvlpError(f"SUMO: {str(exc).strip()}") from None

    def step(self) -> int:
        """One SUMO step and the VLP instants inside it; returns the pairs evaluated."""
        t0 = time.perf_counter()
        t_before = self.t_s
        self._sumo_step(finish=False)
        present, equipped, ctx = self._snapshot()
        self.vehicle_s += (len(present) - self.persons_present) * (self.t_s - t_before)
        t1 = time.perf_counter()
        times = []
        while self._next_k * self.period_s <= self.t_s + 1e-9:
            t_k = self._next_k * self.period_s
            self._next_k += 1
            if t_k - self.plugin.window_s >= self.history.span_s[0] - 1e-9:
                times.append(t_k)  # (a window starting before the first pose is skipped)
        if times and self.replay_until_s is not None and times[-1] <= self.replay_until_s + 1e-9:
            # resuming: these instants are written already
            if times[-1] >= self.replay_until_s - 1e-9:  # the last step written: restore the state
                self.plugin.estimate(np.array(times), present, equipped, ctx)
                self.plugin.pending, self.plugin._links = [], []
            times = []
        m = self.cfg.measure
        if m.fidelity == "bound" and m.bound_instants == "sampled":
            times = times[-1:]  # the instant availability samples
        counts = self.plugin.estimate(np.array(times), present, equipped, ctx) if times else []
        self.pairs_per_instant += counts
        n_pairs = int(sum(counts))
        gui_s = 0.0
        if self._view is not None:  # draw, then finish the step: markers and vehicles of one instant
            t_gui = time.perf_counter()
            self._view.draw(self.plugin.current if times else {}, self.history, self.registry)
            self._view.pace(self.t_s)
            self._finish_step()
            gui_s = time.perf_counter() - t_gui  # drawing, pacing and the step's end: not VLP's time
            self.wall_s["gui"] = self.wall_s.get("gui", 0.0) + gui_s
        if self.recorder:
            self.recorder.add("estimates", self.plugin.finalize(self.t_s, self.registry.ids))
            self.recorder.add("links", self.plugin.take_links(self.registry.ids))
            if self.availability and times:
                self.recorder.add("relations", self._relations(times[-1], ctx))
        self.wall_s["sumo"] += t1 - t0
        self.wall_s["vlp"] += time.perf_counter() - t1 - gui_s
        return n_pairs

    def _snapshot(self):
        """Read SUMO's vehicles now into the history; returns (registry indices present, their
        equipment, the SUMO context of the rows: speeds, lanes, edges, leaders and gaps, by
        registry index). The context is read only when a table takes it (output files or the
        relations table); without, it is empty."""
        ids = self._sumo.vehicle.getIDList()
        reader = self.reader
        reader.register(ids)
        idx, state, height = reader.poses(ids)
        placed = state[:, 0] != INVALID_POSITION_M
        if not placed.all():  # added in this step, placed at its end (GUI, mid-step): next step
            ids = [v for v, ok in zip(ids, placed) if ok]
            idx, state = idx[placed], state[placed]
            height = None if height is None else height[placed]
        # pedestrians (SUMO's person domain) occlude: present like vehicles without lights
        p_idx, p_state, p_height = reader.persons()
        self._parked = reader.parked_now(ids, idx, state[:, 3])
        self.persons_present = p_idx.size
        if p_idx.size:
            if height is not None:  # (the vehicles' heights are read on any network with z)
                height = np.concatenate([height, p_height])
            idx, state = np.concatenate([idx, p_idx]), np.concatenate([state, p_state])
        self.history.push(Snapshot(self.t_s, idx, *state.T, *(() if height is None else height.T)))
        self._break_off_teleports()
        equipped = np.asarray(self.registry.equipped, bool)[idx] & ~self._parked[idx]
        # buildings block no link between two vehicles in a tunnel: which vehicles are in one
        underground = self.plugin.obstacles is not None and self.network.has_tunnels
        if not (self.plugin.keep_rows or self.availability or underground):
            return idx, equipped, {}  # no table takes the SUMO context: lanes and leaders not read
        ctx = reader.context(ids, idx, state[:, 3], self.lanes)
        if underground:
            ctx["underground"] = self.lanes.in_tunnel(np.asarray(ctx["edge"].codes))
        return idx, equipped, ctx

    def _break_off_teleports(self) -> None:
        """Vehicles SUMO teleported in the latest step (its own lists: a jam's teleport moves a
        vehicle along its route in one step) have no motion across it: their poses before the
        latest snapshot are dropped (no link, fix or relation interpolated over the jump) and
        their pairs' running-fix inputs and tracks restart."""
        sim = self._sumo.simulation
        moved = set(sim.getStartingTeleportIDList()) | set(sim.getEndingTeleportIDList())
        index = self.registry.index
        idx = np.array(sorted(index[v] for v in moved if v in index), int)
        if idx.size:
            self.teleports += idx.size
            self.history.forget_before_latest(idx)
            self.plugin.stage.forget(idx)

    def _relations(self, t_s: float, ctx: dict) -> pd.DataFrame:
        """The relations rows of the latest snapshot at ``t_s`` (:func:`.relation_rows.relation_rows`)."""
        return relation_rows(t_s, self.history, ctx, self.plugin, self.cfg, self.lanes, self._parked)

    def run(self, progress=None) -> None:
        """Step to the end (or ``duration_s``); ``progress(sim_seconds)`` after each step."""
        last = self.t_s
        while not self.finished:
            self.step()
            if progress:
                progress(self.t_s - last)
                last = self.t_s
