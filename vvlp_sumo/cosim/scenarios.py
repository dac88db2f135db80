"""The shipped SUMO scenarios (ordinary .sumocfg + .net.xml + .rou.xml files).

In a source checkout they are the top-level ``routes/`` and ``networks/`` folders; an installed
package carries the same files as ``vvlp_sumo/scenario_files/``.
"""

from __future__ import annotations

import gzip
import hashlib
import os
import subprocess
import tempfile
import urllib.parse
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path
from typing import NamedTuple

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
    """The ``end`` time of a .sumocfg [s], as SUMO reads it (:func:`sumo_options`; None: not
    set or not readable)."""
    options = sumo_options(sumocfg)
    if options is None:
        return None
    end = next(options.root.iter("end"), None)  # (SUMO reads an option at any depth, sections or not)
    try:
        return float(end.get("value", end.get("v"))) if end is not None else None
    except (TypeError, ValueError):
        return None


#: Files a run reads beside its .sumocfg when they exist (a replay's recording and pairs,
#: docs/interaction.md)
BESIDE_SUFFIXES = (".replay.parquet", ".pairs.csv", ".background.rou.xml")


class SumoOptions(NamedTuple):
    """A configuration's options: ``root`` its XML, relative paths in it relative to ``base``;
    ``normalised``: SUMO's own copy (long option names in their sections, file names URL-encoded
    and comma-separated), else the file as written."""

    root: ET.Element
    base: Path
    normalised: bool


_OPTIONS: dict[tuple, SumoOptions] = {}


def sumo_options(sumocfg: str | Path) -> SumoOptions | None:
    """The options of ``sumocfg`` as SUMO reads them: SUMO's own normalised copy of the file
    (``sumo -c ... --save-configuration``, which writes no output and loads no input), so that
    what SUMO accepts counts as it does (synonyms such as ``n``, ``routes`` or ``a``, options
    outside their sections, the ``v`` attribute); where SUMO rejects the file (an unknown option,
    no SUMO program: the run will say so) the file as written; None where it cannot be read.
    Cached per (path, size, modification time): a study asks for each of its runs."""
    cfg = Path(sumocfg).resolve()
    key = _file_key(cfg)
    if key is None:
        return None
    if key not in _OPTIONS:
        try:
            written = ET.parse(cfg).getroot()
        except (OSError, ET.ParseError):
            return None
        _OPTIONS[key] = _sumos_copy(cfg) or SumoOptions(written, cfg.parent, False)
    return _OPTIONS[key]


def _file_key(path: Path) -> tuple | None:
    """(path, size, modification time) of a file, the key of this module's caches (None: it
    cannot be read)."""
    try:
        st = path.stat()
    except OSError:
        return None
    return str(path), st.st_size, st.st_mtime_ns


def _sumos_copy(cfg: Path) -> SumoOptions | None:
    """SUMO's normalised copy of ``cfg`` (None where SUMO rejects it or cannot be started), by
    the wheel's ``sumo`` (libsumo's version, whatever is on PATH), made in the copy's folder:
    SUMO writes the copy's paths absolute or relative to that folder."""
    from .sumo_programs import wheel_binary

    with tempfile.TemporaryDirectory(prefix="vvlp-sumocfg-") as tmp:
        cmd = [wheel_binary("sumo"), "-c", str(cfg), "--save-configuration", "copy.sumocfg"]
        try:
            done = subprocess.run(cmd, cwd=tmp, capture_output=True, timeout=60)
            root = ET.parse(Path(tmp) / "copy.sumocfg").getroot() if done.returncode == 0 else None
        except (OSError, subprocess.SubprocessError, ET.ParseError):
            root = None
        return SumoOptions(root, Path(tmp).resolve(), True) if root is not None else None


def config_inputs(sumocfg: str | Path) -> dict[str, list[Path]]:
    """The files each input option of a ``.sumocfg`` names (``net-file``, ``route-files``,
    ...), as SUMO reads them (:func:`sumo_options`: comma-separated lists, resolved against the
    configuration's folder); in a file SUMO rejects, the options of its ``<input>`` sections
    (comma- or space-separated); empty where it cannot be read."""
    options = sumo_options(sumocfg)
    if options is None:
        return {}
    out: dict[str, list[Path]] = {}
    for section in options.root.iter("input"):
        for option in section:
            value = option.get("value", option.get("v", ""))
            if options.normalised:
                names = [urllib.parse.unquote(name) for name in value.split(",") if name]
            else:
                names = value.replace(",", " ").split()
            out.setdefault(option.tag, []).extend((options.base / name).resolve() for name in names)
    return out


_INCLUDES: dict[tuple, list[Path]] = {}


def xml_includes(path: Path) -> list[Path]:
    """The files ``path`` (SUMO XML, gzipped or not) includes with ``<include href="..."/>``
    (SUMO reads them in its place; relative to ``path``'s folder); none where it has none or
    cannot be read. Parsed only where its bytes hold ``<include``; cached like :func:`file_digest`."""
    key = _file_key(path)
    if key is None:
        return []
    if key not in _INCLUDES:
        _INCLUDES[key] = []
        try:
            if _holds(path, b"<include"):
                with _open_xml(path) as f:
                    hrefs = [el.get("href") for _, el in ET.iterparse(f) if el.tag == "include"]
                _INCLUDES[key] = [(path.parent / h).resolve() for h in hrefs if h]
        except (OSError, EOFError, ET.ParseError, gzip.BadGzipFile):
            pass
    return _INCLUDES[key]


def _open_xml(path: Path):
    with open(path, "rb") as f:
        gzipped = f.read(2) == b"\x1f\x8b"
    return gzip.open(path, "rb") if gzipped else open(path, "rb")


def _holds(path: Path, needle: bytes, block: int = 1 << 20) -> bool:
    """Whether the (decompressed) bytes of ``path`` hold ``needle``, read a block at a time (a
    city's route file can be larger than memory would like)."""
    tail = b""
    with _open_xml(path) as f:
        for chunk in iter(lambda: f.read(block), b""):
            if needle in tail + chunk:
                return True
            tail = chunk[-(len(needle) - 1) :]
    return False


def scenario_input_files(sumocfg: str | Path) -> list[Path]:
    """Every file a run of ``sumocfg`` reads: the configuration, each file its input options
    name as SUMO reads them (:func:`config_inputs`: net, routes, additionals, a state to load,
    ...; a named .sumocfg followed in turn), each file one of those includes (:func:`xml_includes`,
    in turn) and a replay's files beside it. A file named but missing is listed too (the run
    will say so)."""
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
                    visit_xml(path)

    def visit_xml(path: Path) -> None:
        if path in seen:
            return
        seen[path] = None
        for included in xml_includes(path):
            visit_xml(included)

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
    key = _file_key(path)
    if key is None:
        return "missing"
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
