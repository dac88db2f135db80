"""A real city to run on: the Monaco SUMO Traffic (MoST) scenario's network built from its own
OSM extract, with a per-class demand, by SUMO's own tools (``vvlp-sumo build-most``;
docs/real_networks.md).

The input is a folder laid out like MoST's repository (``network.osm``, ``most.netcfg``,
``typemap/*.typ.xml``, ``basic.vType.xml``): a user's MoST checkout or ``../shared/data/most``.
Nothing of MoST is shipped with vvlp-sumo (its files are GPL-3.0); this module only calls
netconvert, SUMO's ``randomTrips.py`` and SUMO itself on the user's copy, and writes the
results into the output folder:

- ``most.net.xml``: ``netconvert -c most.netcfg`` on ``network.osm`` (MoST's own options:
  traffic-light guessing, ramps, roundabouts, joined junctions, ``osm.elevation``: lanes carry z);
- ``<class>.rou.xml``: one random demand per vehicle class, SUMO's ``randomTrips.py --validate
  --fringe-factor 5`` with MoST's vType distributions (:data:`DEMAND`), departures over
  [0, ``end_s``);
- ``most.sumocfg``: the network and the demand (each route file with the MoST vTypes it uses),
  step 0.25 s and the sub-lane model (``lateral-resolution`` 0.3 m) as MoST's own configuration
  has them;
- with ``state_s``: ``most.state.xml.gz``, SUMO alone run to that time and its state saved
  (``--save-state.times``), and ``most_from_state.sumocfg``, which loads it and begins there (a
  warm start: a run of it needs no warm-up).
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from ..errors import VvlpError
from .sumo_programs import sumo_binary, sumo_tool

#: the files a MoST-like folder must have
INPUTS = ("network.osm", "most.netcfg", "typemap", "basic.vType.xml")
#: SUMO's step [s] and sub-lane resolution [m] in MoST's own configuration
STEP_S, LATERAL_RESOLUTION_M = 0.25, 0.3


@dataclass(frozen=True)
class ClassDemand:
    """One vehicle class's random demand: SUMO vClass (for the routing), the MoST vType or vType
    distribution the vehicles take, and the mean time between departures [s]."""

    name: str
    vclass: str
    vtype: str
    period_s: float
    pedestrians: bool = False


#: The per-class demand (ours, sized to MoST's mix: ~1600 vehicles on the road at its peak around
#: 1150 s with departures over 0-2400 s: passenger cars dominate, then powered two-wheelers).
DEMAND = (
    ClassDemand("passenger", "passenger", "passenger", 0.5),
    ClassDemand("motorcycle", "motorcycle", "ptw", 4.0),
    ClassDemand("truck", "truck", "commercial", 10.0),
    ClassDemand("bus", "bus", "bus", 30.0),
    ClassDemand("bicycle", "bicycle", "bicycle", 8.0),
    ClassDemand("pedestrian", "pedestrian", "pedestrian", 10.0, pedestrians=True),
)


def _run(args: list[str], what: str, log: Path, cwd: Path) -> None:
    """Run a SUMO program; its output to ``log``; a one-line error naming ``what`` and the log."""
    import os

    import sumo

    env = dict(os.environ, SUMO_HOME=sumo.SUMO_HOME)
    with log.open("w") as fh:
        r = subprocess.run(args, cwd=cwd, stdout=fh, stderr=subprocess.STDOUT, env=env)
    if r.returncode != 0:
        lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
        last = next((ln for ln in reversed(lines) if "rror" in ln), lines[-1] if lines else "no output")
        raise VvlpError(f"{what} failed ({last.strip()}); see {log}")


def check_inputs(source: Path) -> None:
    missing = [name for name in INPUTS if not (source / name).exists()]
    if missing:
        raise VvlpError(
            f"{source}: not a MoST folder (missing {', '.join(missing)}; expected {', '.join(INPUTS)}, "
            "as in MoST's repository or ../shared/data/most)"
        )


def build_most(
    source_dir: str | Path,
    out_dir: str | Path,
    end_s: float = 2400.0,
    seed: int = 0,
    state_s: float | None = None,
    classes: tuple[str, ...] | None = None,
    progress=None,
) -> dict[str, Path]:
    """Build MoST's network, demand and configuration into ``out_dir`` (see module doc); returns
    the files written by role. ``classes``: a subset of :data:`DEMAND` by name (default all);
    ``progress(message)`` is told each stage."""
    source, out = Path(source_dir).resolve(), Path(out_dir).resolve()
    check_inputs(source)
    chosen = _check_build(end_s, state_s, classes)
    say = progress or (lambda msg: None)
    out.mkdir(parents=True, exist_ok=True)
    files = {"net": out / "most.net.xml", "vtypes": out / "basic.vType.xml"}
    shutil.copyfile(source / "basic.vType.xml", files["vtypes"])
    say("netconvert: MoST's network from network.osm")
    _netconvert(source, out, files["net"])
    for i, d in enumerate(chosen):
        say(f"randomTrips: {d.name} demand, one every {d.period_s:g} s over 0-{end_s:g} s")
        files[d.name] = _random_trips(d, files, out, end_s, seed + i)
    # (each route file carries the vTypes its vehicles use: duarouter writes them with the routes)
    route_files = ",".join(files[d.name].name for d in chosen)
    files["sumocfg"] = out / "most.sumocfg"
    _write_cfg(files["sumocfg"], files["net"].name, route_files, 0.0, end_s)
    if state_s is not None:
        say(f"SUMO alone to {state_s:g} s, its state saved (a warm start)")
        files["state"] = _save_state(files["sumocfg"], state_s, out)
        files["sumocfg_from_state"] = out / "most_from_state.sumocfg"
        _write_cfg(files["sumocfg_from_state"], files["net"].name, route_files, state_s, end_s, files["state"].name)
    return files


def _check_build(end_s: float, state_s: float | None, classes: tuple[str, ...] | None) -> list:
    """The demand classes chosen (:data:`DEMAND`'s entries); one-line errors for bad arguments."""
    if not (end_s > 0 and math.isfinite(end_s)):
        raise VvlpError(f"--end {end_s:g}: expected a positive, finite time in seconds")
    if state_s is not None and not 0 < state_s <= end_s:
        raise VvlpError(f"--state-at {state_s:g}: expected a time in (0, --end]")
    known = {d.name: d for d in DEMAND}
    chosen = list(DEMAND) if classes is None else [known.get(c) for c in classes]
    if None in chosen:
        bad = [c for c in classes if c not in known]
        raise VvlpError(f"--classes {','.join(bad)}: expected some of {', '.join(known)}")
    return chosen


def _netconvert(source: Path, out: Path, net: Path) -> None:
    """MoST's network from its OSM extract with its own netconvert configuration."""
    args = [sumo_binary("netconvert"), "-c", str(source / "most.netcfg"), "--osm-files", str(source / "network.osm")]
    args += ["--output-prefix", "", "--output-file", str(net), "--log", str(out / "netconvert.log")]
    _run(args, "netconvert", out / "netconvert.stdout.log", source)


def _random_trips(d, files: dict, out: Path, end_s: float, seed: int) -> Path:
    """One demand class's routes (randomTrips, validated by duarouter); returns the route file."""
    route = out / f"{d.name}.rou.xml"
    args = [sys.executable, str(sumo_tool("randomTrips.py")), "-n", str(files["net"])]
    args += ["-o", str(out / f"{d.name}.trips.xml"), "-b", "0", "-e", f"{end_s:g}", "-p", f"{d.period_s:g}"]
    args += ["--seed", str(seed), "--fringe-factor", "5", "--prefix", f"{d.name}_", "--validate"]
    args += ["--additional-files", str(files["vtypes"])]
    if d.pedestrians:
        args += ["--pedestrians", "-r", str(route)]
    else:
        args += ["--vclass", d.vclass, "--trip-attributes", f'type="{d.vtype}"', "-r", str(route)]
    _run(args, f"randomTrips ({d.name})", out / f"{d.name}.log", out)
    return route


def _save_state(sumocfg: Path, state_s: float, out: Path) -> Path:
    """SUMO alone on ``sumocfg`` up to ``state_s``, its state saved there; returns the state file."""
    state = out / "most.state.xml.gz"
    args = [sumo_binary("sumo"), "-c", str(sumocfg), "--end", f"{state_s + STEP_S:g}"]  # saved before the end only
    args += ["--save-state.times", f"{state_s:g}", "--save-state.files", str(state), "--no-step-log", "true"]
    _run(args, "SUMO (warm-up)", out / "warmup.log", out)
    if not state.is_file():
        raise VvlpError(f"SUMO saved no state at {state_s:g} s (its traffic ended before?); see {out / 'warmup.log'}")
    return state


def _write_cfg(path: Path, net: str, routes: str, begin_s: float, end_s: float, state: str | None = None) -> None:
    load = f'\n        <load-state value="{state}"/>' if state else ""
    path.write_text(
        f"""<configuration>
    <input>
        <net-file value="{net}"/>
        <route-files value="{routes}"/>{load}
    </input>
    <time>
        <begin value="{begin_s:g}"/>
        <end value="{end_s:g}"/>
        <step-length value="{STEP_S:g}"/>
    </time>
    <processing>
        <lateral-resolution value="{LATERAL_RESOLUTION_M:g}"/>
    </processing>
</configuration>
"""
    )
