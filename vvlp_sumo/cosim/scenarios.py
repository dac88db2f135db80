"""The shipped SUMO scenarios (ordinary .sumocfg + .net.xml + .rou.xml files).

In a source checkout they are the top-level ``routes/`` and ``networks/`` folders; an installed
package carries the same files as ``vvlp_sumo/scenario_files/``.
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

from ..errors import VvlpError

SCENARIOS = {
    "lane_change": "a target in the ending right lane passes into the ego's lane ahead of it",
    "merge_braking": "a vehicle merges from an on-ramp in front of the ego and brakes hard (ES5)",
    "platoon": "a leader and 4 CACC followers on a curved road; the leader slows from 30 to 20 m/s",
    "highway": "6 km 3-lane highway with two on-ramps, ~210 vehicles at demand scale 1 (the default main job)",
    "platoon_sine": "8 controlled cars at 100 km/h, the leader +-10 km/h at 0.2 Hz (Plexe's case; run with --control)",
    "platoon_brake": "8 controlled cars at 100 km/h, the leader brakes at 8 m/s^2 to a stop (run with --control)",
    "platoon_urban": "8 controlled cars at 50 km/h +-5 km/h at 0.2 Hz: CACC gaps, VLP's range (run with --control)",
    "platoon_merge": "an ACC follower at 72 km/h; a car from the on-ramp cuts in ahead of it (run with --control)",
}


def routes_dir() -> Path:
    installed = resources.files("vvlp_sumo") / "scenario_files" / "routes"
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parents[2] / "routes"


def resolve_scenario(name_or_path: str) -> Path:
    """A shipped scenario's .sumocfg, or a user's .sumocfg path (one-line error otherwise)."""
    if name_or_path in SCENARIOS:
        return routes_dir() / f"{name_or_path}.sumocfg"
    path = Path(name_or_path)
    if path.suffix == ".sumocfg":
        if not path.is_file():
            raise VvlpError(f"{path}: no such SUMO configuration file")
        return path
    raise VvlpError(
        f"unknown scenario '{name_or_path}'; expected one of {', '.join(SCENARIOS)} or a path to a .sumocfg file"
    )


def config_end_s(sumocfg: str | Path) -> float | None:
    """The ``<time><end>`` of a .sumocfg [s] (None: not set or not readable)."""
    try:
        end = ET.parse(sumocfg).getroot().find("time/end")
        return float(end.get("value")) if end is not None else None
    except (OSError, ET.ParseError, TypeError, ValueError):
        return None


#: Files a run reads beside its .sumocfg when they exist (a replay's recording and pairs,
#: docs/interaction.md)
BESIDE_SUFFIXES = (".replay.parquet", ".pairs.csv", ".background.rou.xml")


def config_inputs(sumocfg: str | Path) -> dict[str, list[Path]]:
    """The files each ``<input>`` option of a ``.sumocfg`` names (``net-file``, ``route-files``,
    ...: comma- or space-separated, resolved against the configuration's folder); empty where it
    cannot be read."""
    cfg = Path(sumocfg)
    try:
        root = ET.parse(cfg).getroot()
    except (OSError, ET.ParseError):
        return {}
    out: dict[str, list[Path]] = {}
    for section in root.iter("input"):
        for option in section:
            names = option.get("value", "").replace(",", " ").split()
            out.setdefault(option.tag, []).extend((cfg.parent / name).resolve() for name in names)
    return out


def scenario_input_files(sumocfg: str | Path) -> list[Path]:
    """Every file a run of ``sumocfg`` reads: the configuration, each file its ``<input>``
    options name (net, routes, additionals, a state to load, ...; comma- or space-separated lists,
    relative to the configuration's folder, a named .sumocfg followed in turn) and a replay's
    files beside it. A file named but missing is listed too (the run will say so)."""
    seen: dict[Path, None] = {}

    def visit(cfg: Path) -> None:
        cfg = cfg.resolve()
        if cfg in seen:
            return
        seen[cfg] = None
        for paths in config_inputs(cfg).values():
            for path in paths:
                if path.suffix == ".sumocfg":
                    visit(path)
                else:
                    seen.setdefault(path, None)

    visit(Path(sumocfg))
    first = Path(sumocfg).resolve()
    for suffix in BESIDE_SUFFIXES:
        beside = first.with_name(first.name.removesuffix(".sumocfg") + suffix)
        if beside.is_file():
            seen.setdefault(beside, None)
    return list(seen)


_DIGESTS: dict[tuple, str] = {}


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes ("missing" where it cannot be read), cached per (path, size,
    modification time): a study computes its runs' ids often."""
    try:
        st = path.stat()
    except OSError:
        return "missing"
    key = (str(path), st.st_size, st.st_mtime_ns)
    if key not in _DIGESTS:
        digest = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
        _DIGESTS[key] = digest.hexdigest()
    return _DIGESTS[key]


def inputs_digest(sumocfg: str | Path) -> dict[str, str]:
    """{file name relative to the configuration's folder: digest} of :func:`scenario_input_files`
    (relative, so a copied scenario folder is the same content)."""
    base = Path(sumocfg).resolve().parent
    return {Path(os.path.relpath(path, base)).as_posix(): file_digest(path) for path in scenario_input_files(sumocfg)}
