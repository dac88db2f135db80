"""Drive SUMO through libsumo (sumo-gui through TraCI) and run the VLP plugin at its own rate.

libsumo holds global state: one simulation per process (never two at once, never in threads).
The runner owns ``simulationStep``: after each SUMO step it snapshots every vehicle's pose, then
runs the plugin at every VLP instant inside the step (SUMO step length and VLP rate are
independent), and writes finished estimates in chunks.

Equipment and light geometry come from SUMO ``<param>`` of the vehicle or its vType:
``vlp.equipped`` (true/false), ``vlp.lightHeight`` [m], ``vlp.lightInset`` [m]; vehicles without
``vlp.equipped`` are equipped with probability ``penetration`` (deterministic per vehicle id and
seed). Lights follow the configuration's lights policy (:class:`vvlp_sumo.config.LightsConfig`)
unless ``vlp.lights`` (on, off, front, rear) says otherwise.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import sys
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__, relations, schema
from ..allocator import keep_freed_memory
from ..config import Config
from ..errors import VvlpError
from ..geometry import different_levels
from ..obstacles import Obstacles
from ..positioning import Estimator
from ..reasons import Reason
from ..recorder import Recorder
from .gui import GuiOptions, GuiView, close_gui, launch
from .history import PoseHistory, Registry, Snapshot
from .network import RoadNetwork, obstacle_polygons
from .plugin import VlpPlugin
from .replay import Replay
from .sumo_programs import sumo_binary
from .vehicle_classes import lights_per_face

#: What SUMO reports as the position of a vehicle not placed yet (TraCI INVALID_DOUBLE_VALUE)
INVALID_POSITION_M = -1073741824.0
#: Default light height [m] (paper Table: ego lights at 1.1 m; same for targets: no height offset).
DEFAULT_LIGHT_HEIGHT_M = 1.1
#: Default inset of the lights from the vehicle's side [m]: a 1.8 m wide SUMO car then has a
#: 1.5 m light separation (paper Table: target width L = 1.5 m).
DEFAULT_LIGHT_INSET_M = 0.15


#: ``vlp.lights`` values: (front lights on, rear lights on)
LIGHTS_PARAM = {"on": (True, True), "off": (False, False), "front": (True, False), "rear": (False, True)}


class _Captured:
    text = ""


@contextlib.contextmanager
def _captured_stderr():
    """Capture what SUMO's C++ core writes to file descriptor 2 (it bypasses sys.stderr), so its
    messages can become part of our one-line error."""
    sys.stderr.flush()
    saved = os.dup(2)
    result = _Captured()
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield result
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            result.text = tmp.read().decode(errors="replace")


def _param(api, vid: str, type_id: str, key: str) -> str:
    value = api.vehicle.getParameter(vid, key)
    return value if value != "" else api.vehicletype.getParameter(type_id, key)


def _float_param(text: str, default: float, what: str, vid: str) -> float:
    if text == "":
        return default
    try:
        value = float(text)
    except ValueError:
        raise VvlpError(f"vehicle {vid}: param {what}={text!r}: expected a number in metres") from None
    if not math.isfinite(value) or value < 0:
        raise VvlpError(f"vehicle {vid}: param {what}={text!r}: expected a non-negative number")
    return value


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
        if not 0.0 <= penetration <= 1.0:
            raise VvlpError(f"--penetration {penetration:g}: expected a share in [0, 1]")
        if duration_s is not None and not (duration_s > 0 and math.isfinite(duration_s)):
            raise VvlpError(f"--duration {duration_s:g}: expected a positive, finite number of seconds")
        if not chunk_rows >= 1:
            raise VvlpError(f"--chunk-rows {chunk_rows}: expected at least 1 row per part")
        if begin_s is not None and not begin_s >= 0:
            raise VvlpError(f"--begin {begin_s:g}: expected a non-negative time in seconds")
        #: recorded trajectories replayed exactly (a .replay.parquet beside the .sumocfg), or None
        self.replay = Replay.beside(self.sumocfg)
        #: "recorded" when the VLP span is a replay's recorded span (neither begin nor duration given)
        self.span = None
        if self.replay is not None and begin_s is None and duration_s is None:
            self.span = "recorded"
            begin_s, duration_s = self.replay.first_s, max(self.replay.end_s - self.replay.first_s, 0.0) or None
        elif self.replay is not None and begin_s is None:
            begin_s = self.replay.first_s  # a recording starts at any time: its first sample
        begin_s = 0.0 if begin_s is None else begin_s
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
            self.recorder = Recorder(
                out_dir,
                {
                    "vvlp_sumo_version": __version__,
                    "sumocfg": str(self.sumocfg),
                    "seed": seed,
                    "penetration": penetration,
                    "duration_s": duration_s,
                    "methods": [m.name for m in methods],
                    "config": cfg.to_dict(),
                    "numpy_version": np.__version__,
                    "begin_s": begin_s,
                    "span": self.span,
                    "sumocfg_resolved": str(self.sumocfg.resolve()),
                    "sumo_args": list(self.sumo_args),
                    "measurements": bool(measurements),
                    "availability": bool(availability),
                    "replay": str(self.replay.source) if self.replay else None,
                    "pairs_file": str(self.replay.pairs_file) if self.replay and self.replay.pairs_file else None,
                    **(manifest_extra or {}),
                },
                overwrite=overwrite,
                chunk_rows=chunk_rows,
            )
        self._sumo = None
        self._pois: set[str] = set()
        self._lanes: dict[str, int] = {}  # lane id -> code (the lane columns are categorical)
        self._edges: dict[str, int] = {}  # edge id -> code
        self._lane_edge: list[int] = []  # edge code of each lane code
        self._edge_class: list[int] = []  # road class code of each edge code
        #: the road classes of the network SUMO loaded (set by start)
        self.network = RoadNetwork({})
        self._lane_index: list[int] = []  # SUMO lane index of each lane code (-1: not a number)
        self._lane_cache: tuple | None = None  # _lane_tables()
        #: with availability (and out_dir): a relations table at every step's last VLP instant
        self.availability = availability and out_dir is not None
        self.plugin.keep_unseen = self.availability
        self._min_gap_m: list[float] = []  # SUMO's minGap of each registered vehicle [m]
        #: whether a vehicle has been seen above or below z = 0: the network has heights
        self._network_has_height = False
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
        if exc_type is KeyboardInterrupt:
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

    def _equipped(self, vid: str, type_id: str) -> bool:
        text = _param(self._sumo, vid, type_id, "vlp.equipped").strip().lower()
        if text in ("true", "1", "yes"):
            return True
        if text in ("false", "0", "no"):
            return False
        if text:
            raise VvlpError(f"vehicle {vid}: param vlp.equipped={text!r}: expected true or false")
        u = np.random.default_rng([self.seed, zlib.crc32(vid.encode())]).random()
        return bool(u < self.penetration)

    def _lights(self, vid: str, type_id: str) -> tuple[tuple[bool, bool], bool]:
        """((front on, rear on) by day, set by ``vlp.lights``): that param if set (day and night),
        else the lights policy (config.LightsConfig; at night every light is on): on with
        probability ``day_on_share`` (deterministic per vehicle id and seed, independent of
        the equipment draw), else the daytime running lights."""
        text = _param(self._sumo, vid, type_id, "vlp.lights").strip().lower()
        if text:
            if text not in LIGHTS_PARAM:
                raise VvlpError(f"vehicle {vid}: param vlp.lights={text!r}: expected one of {', '.join(LIGHTS_PARAM)}")
            return LIGHTS_PARAM[text], True
        policy = self.cfg.lights
        u = np.random.default_rng([self.seed, zlib.crc32(vid.encode()), 1]).random()
        if u < policy.day_on_share:
            return (True, True), False
        return (policy.daytime_running_lights == "front", False), False

    def _lane_code(self, lane_id: str) -> int:
        """Code of a lane id (and of its edge: SUMO lane ids are "<edge id>_<lane index>",
        internal lanes too), registered on first sight."""
        code = self._lanes.get(lane_id)
        if code is not None:
            return code
        code = self._lanes[lane_id] = len(self._lanes)
        edge_id, _, suffix = lane_id.rpartition("_")
        edge_id = edge_id or lane_id
        if edge_id not in self._edges:
            self._edges[edge_id] = len(self._edges)
            self._edge_class.append(self.network.class_code(edge_id))
        self._lane_edge.append(self._edges[edge_id])
        self._lane_index.append(int(suffix) if suffix.isdigit() else -1)
        return code

    def _lane_tables(self) -> tuple[pd.CategoricalDtype, pd.CategoricalDtype, np.ndarray]:
        """The lane and edge categories and each lane code's edge code (index -1, no lane: -1),
        rebuilt only after new lanes were seen (a dtype's categories are validated once)."""
        if self._lane_cache is None or len(self._lane_cache[0].categories) != len(self._lanes):
            edge_of_lane = np.asarray(self._lane_edge + [-1])
            self._lane_cache = (
                pd.CategoricalDtype(list(self._lanes)),
                pd.CategoricalDtype(list(self._edges)),
                edge_of_lane,
            )
        return self._lane_cache

    def _register(self, ids) -> None:
        """Registry entries (sizes, lights, equipment) of vehicles seen for the first time."""
        ls = self._sumo
        veh = ls.vehicle
        index = self.registry.index
        for vid in ids:
            if vid not in index:
                type_id = veh.getTypeID(vid)
                width = veh.getWidth(vid)
                count = lights_per_face(veh.getVehicleClass(vid), _param(ls, vid, type_id, "vlp.lightCount"), vid)
                # a single light sits on the centre line (inset half the width)
                inset = 0.5 * width if count == 1 else DEFAULT_LIGHT_INSET_M
                self.registry.add(
                    vid,
                    veh.getLength(vid),
                    width,
                    _float_param(
                        _param(ls, vid, type_id, "vlp.lightHeight"), DEFAULT_LIGHT_HEIGHT_M, "vlp.lightHeight", vid
                    ),
                    _float_param(_param(ls, vid, type_id, "vlp.lightInset"), inset, "vlp.lightInset", vid),
                    self._equipped(vid, type_id) and count > 0,
                    *self._lights(vid, type_id),
                    count,
                )
                self._min_gap_m.append(veh.getMinGap(vid))  # a vType constant: read once

    def _poses(self, ids) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(registry indices, (n, 4) x, y, angle [rad], speed, and (n, 2) z [m] and slope [rad]
        or None on a flat network) of vehicles ``ids`` now."""
        veh = self._sumo.vehicle
        # map() over the ids: the per-vehicle reads without a Python frame per vehicle
        idx = np.fromiter(map(self.registry.index.__getitem__, ids), int, len(ids))
        xyz = np.fromiter(itertools.chain.from_iterable(map(veh.getPosition3D, ids)), float, 3 * len(ids))
        xyz = xyz.reshape(-1, 3)
        xy = xyz[:, :2]
        height = None
        if self._network_has_height or np.any(xyz[:, 2] != 0.0):
            # a network with z (tunnels, bridges, ramps): the heights and the road's slope,
            # read from the first vehicle above z = 0 on
            self._network_has_height = True
            slope = np.radians(np.fromiter(map(veh.getSlope, ids), float, len(ids)))
            height = np.column_stack([xyz[:, 2], slope])
        angle = np.radians(np.fromiter(map(veh.getAngle, ids), float, len(ids)))
        speeds = np.fromiter(map(veh.getSpeed, ids), float, len(ids))
        if self.replay is not None:  # moved vehicles: the recorded speed (SUMO's is from displacement)
            recorded = self.replay.speed_m_s
            speeds = np.array([recorded.get(vid, s) for vid, s in zip(ids, speeds)], float)
            if self.gui:
                # mid-step (after executeMove) SUMO has not applied moveToXY's exact pose yet (it
                # does at the step's end, where the GUI draws it): take the pose it was given
                for j, vid in enumerate(ids):
                    if vid in self.replay.pose:
                        xf, yf, angle_deg = self.replay.pose[vid]
                        xy[j], angle[j] = (xf, yf), math.radians(angle_deg)
        return idx, np.column_stack([xy, angle, speeds]), height

    def _snapshot(self):
        """Read SUMO's vehicles now into the history; returns (registry indices present, their
        equipment, the SUMO context of the rows: speeds, lanes, edges, leaders and gaps, by
        registry index). The context is read only when a table takes it (output files or the
        relations table); without, it is empty."""
        veh = self._sumo.vehicle
        ids = veh.getIDList()
        index = self.registry.index
        self._register(ids)
        idx, state, height = self._poses(ids)
        placed = state[:, 0] != INVALID_POSITION_M
        if not placed.all():  # added in this step, placed at its end (GUI, mid-step): next step
            ids = [v for v, ok in zip(ids, placed) if ok]
            idx, state = idx[placed], state[placed]
            height = None if height is None else height[placed]
        # pedestrians (SUMO's person domain) occlude: present like vehicles without lights
        p_idx, p_state, p_height = self._persons()
        self._parked = self._parked_now(ids, idx, state[:, 3])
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
        n = len(self.registry.ids)
        v_idx = idx[: len(ids)]  # the vehicles (persons follow them): the context is theirs
        speed = np.full(n, np.nan)
        speed[idx] = state[:, 3]
        lane_codes = np.full(n, -1)
        lane_codes[v_idx] = list(map(self._lane_code, map(veh.getLaneID, ids)))
        lane_dtype, edge_dtype, edge_of_lane = self._lane_tables()
        lane = pd.Categorical.from_codes(lane_codes, dtype=lane_dtype)
        edge = pd.Categorical.from_codes(edge_of_lane[lane_codes], dtype=edge_dtype)
        # SUMO's leader on the lane ahead and the bumper-to-bumper gap to it (getLeader's distance
        # excludes the follower's minGap: SUMO's TraCI vehicle reference)
        leader, leader_gap = np.full(n, -1), np.full(n, np.nan)
        found = list(map(veh.getLeader, ids, itertools.repeat(self.cfg.qrx.max_range_m)))
        lead = np.fromiter((index.get(f[0], -1) if f else -1 for f in found), int, len(found))
        has = np.flatnonzero(lead >= 0)
        leader[v_idx[has]] = lead[has]
        distance_m = np.fromiter((found[j][1] for j in has.tolist()), float, has.size)
        leader_gap[v_idx[has]] = distance_m + np.asarray(self._min_gap_m)[v_idx[has]]
        ctx = {"speed_m_s": speed, "lane": lane, "edge": edge, "leader": leader, "leader_gap_m": leader_gap}
        if underground:
            edge_codes = np.asarray(edge.codes)
            tunnel = np.asarray(self._edge_class + [-1]) == self.network.classes.index("tunnel")
            ctx["underground"] = tunnel[edge_codes]
        return idx, equipped, ctx

    def _persons(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(registry indices, (k, 4) x, y, angle [rad], speed, (k, 2) z and slope 0) of SUMO's
        persons now: registered as ``person:<id>`` with their SUMO length and width, no lights
        (occluders only)."""
        api = self._sumo.person
        if api.getIDCount() == 0:
            return np.zeros(0, int), np.zeros((0, 4)), np.zeros((0, 2))
        pids = api.getIDList()
        reg = self.registry
        for pid in pids:
            key = f"person:{pid}"
            if key not in reg.index:
                reg.add(key, api.getLength(pid), api.getWidth(pid), 0.0, 0.0, False, (False, False), True, 0)
                self._min_gap_m.append(0.0)
        idx = np.fromiter((reg.index[f"person:{pid}"] for pid in pids), int, len(pids))
        xyz = np.fromiter(itertools.chain.from_iterable(map(api.getPosition3D, pids)), float, 3 * len(pids))
        xyz = xyz.reshape(-1, 3)
        angle = np.radians(np.fromiter(map(api.getAngle, pids), float, len(pids)))
        speed = np.fromiter(map(api.getSpeed, pids), float, len(pids))
        placed = xyz[:, 0] != INVALID_POSITION_M
        state = np.column_stack([xyz[:, :2], angle, speed])[placed]
        return idx[placed], state, np.column_stack([xyz[:, 2], np.zeros(len(pids))])[placed]

    def _parked_now(self, ids, idx: np.ndarray, speed_m_s: np.ndarray) -> np.ndarray:
        """(registered vehicles,) bool: parked now (SUMO's parking stop: off the lane), asked of
        SUMO for the vehicles standing still only, and only where parked vehicles are left out
        (``lights.parked = "off"``; else none counts as parked)."""
        parked = np.zeros(len(self.registry.ids), bool)
        still = np.flatnonzero(speed_m_s == 0.0) if self.cfg.lights.parked == "off" else np.zeros(0, int)
        if still.size:
            veh = self._sumo.vehicle
            parked[idx[still]] = np.fromiter(map(veh.isStoppedParking, (ids[j] for j in still)), bool, still.size)
        return parked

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
        """The relations rows (docs/availability.md) of the latest snapshot's vehicles, sampled
        at the step's last VLP instant ``t_s``: SUMO's leader relation, adjacent lanes and
        oncoming traffic (:mod:`vvlp_sumo.relations`), and why a pair has no link in view."""
        snap, reg = self.history.snaps[-1], self.registry
        # vehicles present over the whole window only (one inserted in this step has no
        # measurement yet: not a relation VLP could have served)
        whole = np.isfinite(self.history.vehicles_at(np.full(len(snap.idx), t_s - self.plugin.window_s), snap.idx).x_m)
        whole &= ~self._parked[snap.idx]  # a parked vehicle is no traffic VLP serves
        light_count = reg.light_counts()
        whole &= light_count[snap.idx] > 0  # bicycles, pedestrians: occluders, no relation
        idx, angle = snap.idx[whole], snap.angle_rad[whole]
        length = np.asarray(reg.length_m)[idx]
        x, y = snap.x_m[whole], snap.y_m[whole]
        centre = np.column_stack([x - np.sin(angle) * length / 2, y - np.cos(angle) * length / 2])
        pos_of = np.full(len(reg.ids), -1)
        pos_of[idx] = np.arange(len(idx))
        # SUMO's leader within the receivers' range (getLeader may return one farther ahead)
        leader_reg = ctx["leader"][idx]
        near = ctx["leader_gap_m"][idx] <= self.cfg.qrx.max_range_m
        leader_pos = np.where((leader_reg >= 0) & near, pos_of[leader_reg], -1)
        lane_codes = np.asarray(ctx["lane"].codes)[idx]
        lane_index = np.asarray(self._lane_index + [-1])[lane_codes]
        edge = np.asarray(ctx["edge"].codes)[idx]
        e, g, rel = relations.relation_pairs(centre, angle, edge, lane_index, leader_pos, self.cfg.qrx.max_range_m)
        if snap.has_height:  # a vehicle on a deck above or in a tunnel below is no relation of the ego
            z = snap.z_m[whole] - 0.5 * length * np.sin(snap.slope_rad[whole])  # at the vehicle's centre
            level = ~different_levels(np.hypot(*(centre[e] - centre[g]).T), z[e] - z[g])
            e, g, rel = e[level], g[level], rel[level]
        receives = light_count[idx[e]] == 2  # an ego needs two receivers (a motorcycle is a target only)
        e, g, rel = e[receives], g[receives], rel[receives]
        ego, target = idx[e], idx[g]
        gap = ctx["leader_gap_m"]
        gap_m = np.where(rel == relations.LEADER, gap[ego], np.where(rel == relations.FOLLOWER, gap[target], np.nan))
        dxy = relations.relative_xy(centre, angle, e, g)
        equipped = np.asarray(reg.equipped, bool)
        reason = self.plugin.link_reasons(ego, target)
        # no candidate face pair: out of range (the nearer bumpers farther apart than the range)
        # or faces not toward each other
        apart = np.hypot(dxy[:, 0], dxy[:, 1]) - 0.5 * (length[e] + length[g]) > self.cfg.qrx.max_range_m
        reason = np.where(reason >= 0, reason, np.where(apart, Reason.OUT_OF_RANGE, Reason.OUT_OF_FOV))
        weather, daylight = self.cfg.weather.at(t_s), self.cfg.daylight.at(t_s)
        dark = ~reg.lit(daylight == "night")[target, relations.facing_face(centre, angle, e, g)]
        reason = np.where(dark, Reason.LIGHTS_OFF, reason)
        reason = np.where(equipped[ego] & equipped[target], reason, Reason.NOT_EQUIPPED)
        unknown = len(self.network.classes) - 1
        road_class = np.asarray(self._edge_class + [unknown])[edge[e]]  # the ego's edge's (-1: no edge)
        return schema.relations_frame(
            t_s,
            ego,
            target,
            rel,
            gap_m,
            dxy,
            equipped,
            reason,
            reg.ids,
            weather,
            daylight,
            road_class,
            self.network.classes,
            centre[e],
        )

    def run(self, progress=None) -> None:
        """Step to the end (or ``duration_s``); ``progress(sim_seconds)`` after each step."""
        last = self.t_s
        while not self.finished:
            self.step()
            if progress:
                progress(self.t_s - last)
                last = self.t_s
