"""A SUMO run's folder: the manifest (what was asked, what SUMO loaded, how the run ended) and
the tables written after each SUMO step (estimates; links with measurements; relations with
availability); reopened to resume an unfinished run."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..config import Config
from ..errors import VvlpError
from ..recorder import Recorder, read_run
from ..schema import Block
from .replay import Replay
from .run_options import RunOptions


def run_manifest(sumocfg: Path, cfg: Config, methods: list[str], options: RunOptions, vlp_span, replay: Replay | None):
    """What a run folder's manifest records of the run's arguments (resume reads them);
    ``vlp_span``: (begin [s], duration [s] or None, label) as resolved (:func:`.runner.vlp_span`)."""
    begin_s, duration_s, span = vlp_span
    return {
        "vvlp_sumo_version": __version__,
        "sumocfg": str(sumocfg),
        "seed": options.seed,
        "penetration": options.penetration,
        "duration_s": duration_s,
        "methods": list(methods),
        "config": cfg.to_dict(),
        "numpy_version": np.__version__,
        "begin_s": begin_s,
        "span": span,
        "sumocfg_resolved": str(Path(sumocfg).resolve()),
        "sumo_args": list(options.sumo_args),
        "measurements": bool(options.measurements),
        "availability": bool(options.availability),
        "replay": str(replay.source) if replay else None,
        "pairs_file": str(replay.pairs_file) if replay and replay.pairs_file else None,
    }


@dataclass
class RunStats:
    """What a run counts while it steps (the manifest's summary at its end)."""

    #: wall seconds in SUMO, in VLP (and in the GUI: drawing, pacing)
    wall_s: dict = field(default_factory=lambda: {"sumo": 0.0, "vlp": 0.0})
    #: simulated vehicle-seconds with VLP (vehicles present x step length, summed)
    vehicle_s: float = 0.0
    #: face pairs in view at each VLP instant
    pairs_per_instant: list = field(default_factory=list)

    def summary(self, registry, teleports: int) -> dict:
        """The manifest's summary of the run (``registry``: the vehicles and persons seen)."""
        ids, pairs = registry.ids, self.pairs_per_instant
        return {
            "wall_s": self.wall_s,
            "mean_pairs_per_instant": float(np.mean(pairs)) if pairs else 0.0,
            "vehicles_seen": sum(not vid.startswith("person:") for vid in ids),
            "persons_seen": sum(vid.startswith("person:") for vid in ids),
            "teleports": teleports,
            "vehicle_s": self.vehicle_s,
            "equipped_vehicles": int(np.sum(registry.equipped)),
        }


class RunOutputs:
    """The tables of one run folder (``recorder``): ``links`` and ``relations`` say which tables
    besides the estimates the run writes; ``written_until_s``: when resuming, the last VLP
    instant every table holds (None: a fresh run, or nothing written yet).

    ``sink``: an object whose ``write(estimates, relations)`` takes the estimates and relations
    instead of the folder (a study's run joins them as they come,
    :class:`vvlp_sumo.study.availability.StepJoin`: its folder is scratch, its parts would be
    written once and read back once)."""

    def __init__(
        self, recorder: Recorder, links: bool, relations: bool, written_until_s: float | None = None, sink=None
    ):
        self.recorder, self.links, self.relations = recorder, links, relations
        self.written_until_s = written_until_s
        self.sink = sink

    @classmethod
    def create(cls, out_dir, manifest: dict, options: RunOptions, overwrite: bool = False, sink=None) -> RunOutputs:
        recorder = Recorder(out_dir, manifest, overwrite=overwrite, chunk_rows=options.chunk_rows)
        return cls(recorder, options.measurements, options.availability, sink=sink)

    @classmethod
    def reopen(cls, out_dir) -> tuple[RunOutputs, RunOptions, Config]:
        """An unfinished run's folder (killed, interrupted or failed) with the options and the
        configuration its manifest records; each table is cut back to the last instant every
        table has (each is written in whole SUMO steps)."""
        data = read_run(out_dir)  # schema version and configuration checked
        recorder = Recorder.reopen(out_dir)
        man = recorder.manifest
        try:
            for name in ("sumocfg_resolved", "methods"):  # what resume reads besides the options
                if name not in man:
                    raise KeyError(name)
            options = RunOptions(
                seed=int(man["seed"]),
                penetration=float(man["penetration"]),
                duration_s=man["duration_s"],
                sumo_args=tuple(man["sumo_args"]),
                begin_s=float(man["begin_s"]),
                measurements=bool(man["measurements"]),
                availability=bool(man.get("availability", False)),
                chunk_rows=recorder.chunk_rows,
            )
        except KeyError as exc:
            where = Path(out_dir) / "manifest.json"
            raise VvlpError(f"{where}: no field {exc} (written by an older vvlp-sumo?); cannot resume") from None
        tables = ["estimates"] + ["links"] * options.measurements + ["relations"] * options.availability
        lasts = [recorder.last_time_s(t) for t in tables]
        last = None if None in lasts else min(lasts)
        for table in list(recorder.parts):
            recorder.truncate_after(table, -np.inf if last is None else last)
        return cls(recorder, options.measurements, options.availability, last), options, data.config

    @property
    def manifest(self) -> dict:
        return self.recorder.manifest

    def note(self, **facts) -> None:
        """Facts learnt while the run starts (SUMO's version, the step length, the network)."""
        self.recorder.manifest.update(facts)

    def write(self, estimates: Block | None, links: Block | None = None, relations: Block | None = None) -> None:
        """A step's finished rows of each table (None or empty: none)."""
        if self.sink is not None:
            self.sink.write(estimates, relations if self.relations else None)
        else:
            self.recorder.add("estimates", estimates)
            if self.relations:
                self.recorder.add("relations", relations)
        if self.links:
            self.recorder.add("links", links)

    def close(self, status: str, **summary) -> None:
        """The run's end: the tables flushed, the manifest saying ``status`` with ``summary``."""
        self.recorder.close(status, **summary)
