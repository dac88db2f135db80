"""The shipped SUMO scenarios (ordinary .sumocfg + .net.xml + .rou.xml files).

In a source checkout they are the top-level ``routes/`` and ``networks/`` folders; an installed
package carries the same files as ``vvlp_sumo/scenario_files/``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import VvlpError

SCENARIOS = {
    "lane_change": "a target in the ending right lane passes into the ego's lane ahead of it",
    "merge_braking": "a vehicle merges from an on-ramp in front of the ego and brakes hard (ES5)",
    "platoon": "a leader and 4 CACC followers on a curved road; the leader slows from 30 to 20 m/s",
    "highway": "6 km 3-lane highway with two on-ramps, ~210 vehicles at demand scale 1 (the default main job)",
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
