"""Track files (+ map) -> one SUMO scenario per case (what ``vvlp-sumo import-interaction`` does)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from vvlp_sumo.cosim.replay import read_pairs_file
from vvlp_sumo.errors import VvlpError
from vvlp_sumo.interaction_tracks import Tracks, read_tracks

from .lanelet_map import read_lanelet_map
from .sumo_files import write_scenario
from .threats import threat_pairs


@dataclass
class ImportedScenario:
    name: str
    files: dict[str, Path]
    agents: int
    light_less: int
    samples: int
    t_s: tuple[float, float]
    pairs: int | None

    def describe(self) -> str:
        lines = [
            f"{self.name}: {self.agents} agents ({self.light_less} pedestrians/bicycles as occluders without lights), "
            f"{self.samples} samples, t = {self.t_s[0]:.1f} .. {self.t_s[1]:.1f} s"
            + (f", {self.pairs} pair-frames of interest" if self.pairs is not None else "")
        ]
        lines += [f"  {role:10s} {path}" for role, path in self.files.items()]
        lines.append(f"  run it:    vvlp-sumo run {self.files['sumocfg']} --out RUN")
        return "\n".join(lines)


def parse_pairs(text: str):
    """``ttc:SECONDS`` or a path to a ``timestamp_ms,ego,target`` CSV."""
    if text.startswith("ttc:"):
        try:
            value = float(text[4:])
        except ValueError:
            value = math.nan
        if not (value > 0 and math.isfinite(value)):
            raise VvlpError(f"--pairs {text}: expected ttc:SECONDS with a positive, finite number of seconds")
        return value
    path = Path(text)
    if not path.is_file():
        raise VvlpError(f"--pairs {text}: expected ttc:SECONDS or an existing timestamp_ms,ego,target CSV file")
    read_pairs_file(path)  # validated now, not at run time
    return path


def import_interaction(
    track_files: list[str | Path],
    out_dir: str | Path,
    map_file: str | Path | None = None,
    case: float | None = None,
    start_ms: int | None = None,
    end_ms: int | None = None,
    pairs: str | None = None,
    background_veh_h: float | None = None,
) -> tuple[list[ImportedScenario], list[str]]:
    """Write the scenario(s) of ``track_files`` into ``out_dir``: one per case of a v1.2 file
    (or only ``case``), else one. Returns them and the reader's warnings."""
    if background_veh_h is not None and not (background_veh_h > 0 and math.isfinite(background_veh_h)):
        raise VvlpError(f"--background {background_veh_h:g}: expected a positive demand in vehicles per hour")
    for name, value in (("--start-ms", start_ms), ("--end-ms", end_ms)):
        if value is not None and value < 0:
            raise VvlpError(f"{name} {value}: expected a non-negative time in ms")
    if start_ms is not None and end_ms is not None and end_ms < start_ms:
        raise VvlpError(f"--end-ms {end_ms} is before --start-ms {start_ms}")
    pairs_spec = parse_pairs(pairs) if pairs is not None else None
    tracks = read_tracks(list(track_files))
    lanelets = read_lanelet_map(map_file) if map_file is not None else None
    warnings = list(tracks.warnings)
    if lanelets is not None:
        warnings += check_map_covers(tracks.table, lanelets, map_file)
    out_dir = Path(out_dir)
    stem = Path(track_files[0]).stem
    cases = [case] if case is not None else (tracks.cases or [None])
    done = []
    for c in cases:
        part = tracks.select(c, start_ms, end_ms)
        name = stem if c is None else f"{stem}_case{c:g}"
        done.append(_write_one(part, out_dir, name, lanelets, pairs_spec, background_veh_h))
    return done, warnings


#: A vehicle sample farther than this from every lanelet's centre line is off the map [m]: half
#: of the widest lane a Lanelet2 map draws (~5 m) plus half a bus length (~6 m), rounded up.
OFF_MAP_M = 12.0


def check_map_covers(table: pd.DataFrame, lanelets, map_file) -> list[str]:
    """The vehicles' samples against the map: an error when none is on it (a map of another
    place or frame), a warning with the share off it otherwise (pedestrians are not checked:
    walkways are not road lanelets)."""
    import numpy as np
    from scipy.spatial import cKDTree

    vehicles = table[table["lights"].to_numpy(bool)]
    if vehicles.empty:
        return []
    centres = np.concatenate([lane.centre_m for lane in lanelets])
    xy = vehicles[["x_m", "y_m"]].to_numpy(float)
    dist, _ = cKDTree(centres).query(xy, distance_upper_bound=OFF_MAP_M)
    off = ~np.isfinite(dist)
    if not off.any():
        return []
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    where = (
        f"(tracks at x {xy[:, 0].min():.0f}..{xy[:, 0].max():.0f} m, y {xy[:, 1].min():.0f}..{xy[:, 1].max():.0f} m; "
        f"map at x {lo[0]:.0f}..{hi[0]:.0f} m, y {lo[1]:.0f}..{hi[1]:.0f} m)"
    )
    if off.all():
        raise VvlpError(
            f"{map_file}: no vehicle sample lies within {OFF_MAP_M:g} m of its lanelets {where}: "
            "a map of another recording or frame?"
        )
    tracks_off = vehicles["agent"][off].nunique()
    return [
        f"{map_file}: {100 * off.mean():.1f} % of the vehicle samples ({int(off.sum())} of {off.size}, "
        f"{tracks_off} of {vehicles['agent'].nunique()} tracks) lie more than {OFF_MAP_M:g} m from every lanelet "
        f"{where}; SUMO places them off the network"
    ]


def _write_one(tracks: Tracks, out_dir: Path, name: str, lanelets, pairs_spec, background_veh_h) -> ImportedScenario:
    table = tracks.table
    rows = None
    if isinstance(pairs_spec, float):
        rows = threat_pairs(table, pairs_spec)
    elif pairs_spec is not None:
        listed = read_pairs_file(pairs_spec)
        rows = pd.DataFrame(
            [(int(ts), ego, target) for (ego, target), frames in listed.items() for ts in frames],
            columns=["timestamp_ms", "ego", "target"],
        ).sort_values(["timestamp_ms", "ego", "target"])
        unknown = sorted(set(rows["ego"]).union(rows["target"]) - set(table["agent"]))
        if unknown:
            raise VvlpError(f"{pairs_spec}: vehicle id(s) {', '.join(unknown[:5])} are not in the imported tracks")
    files = write_scenario(out_dir, name, table, lanelets, rows, background_veh_h)
    agents = table.drop_duplicates("agent")
    return ImportedScenario(
        name,
        files,
        len(agents),
        int((~agents["lights"]).sum()),
        len(table),
        (float(table["t_s"].min()), float(table["t_s"].max())),
        None if rows is None else len(rows),
    )
