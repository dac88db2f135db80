"""SUMO inputs of an imported recording: network, vehicle types and routes, a .sumocfg, the replay.

``write_scenario`` writes into ``out_dir`` (NAME = the scenario's name):

- ``NAME.net.xml`` from the Lanelet2 map (one single-lane edge per road lanelet along its centre
  line, its width; lanelets whose ends meet share a junction) or, without a map, a plain network
  covering the trajectories' extent (two overlapping multi-lane edges, one per direction along x,
  so every recorded position lies on a lane: a vehicle first placed off the network can crash
  libsumo, docs/interaction.md). Built with netconvert from the eclipse-sumo wheel from plain XML
  (``NAME.nod.xml``, ``NAME.edg.xml``, kept for reference); coordinates are not shifted (SUMO
  x, y = map metres: ``--offset.disable-normalization``).
- ``NAME.types.add.xml``: one vType per agent with its length and width (pedestrians/bicycles:
  ``vlp.equipped=false``, occluders without lights) and one route per edge.
- ``NAME.rou.xml``: one vehicle per track departing at its first sample on the lane nearest to it,
  so that ``sumo-gui -c NAME.sumocfg`` opens the scenario by itself (SUMO's models then drive:
  close to, not on, the recording).
- ``NAME.replay.parquet``: the recorded motion (schema in :mod:`vvlp_sumo.cosim.replay`), which a
  ``vvlp-sumo run NAME.sumocfg`` replays exactly instead of the routes.
- ``NAME.sumocfg``: step 0.1 s (the dataset's rate), from one step before the first sample,
  collisions ignored and teleports off (recorded gaps of ~1.4 m must not remove vehicles).
- optional ``NAME.pairs.csv`` (pairs of interest) and ``NAME.background.rou.xml`` (SUMO-driven
  background traffic: a flow on every edge where traffic enters the network).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pandas as pd

from vvlp_sumo.cosim.replay import REPLAY_COLUMNS
from vvlp_sumo.errors import VvlpError

from .lanelet_map import Lanelet

#: SUMO step [s]: the dataset's 10 Hz
STEP_S = 0.1
#: node snapping: lanelet ends closer than this share a junction [m]
JOIN_M = 0.5
#: plain network: margin around the trajectories' extent [m] (a 20 m vehicle's front bumper
#: reaches 10 m past its centre; the rest is slack)
PLAIN_MARGIN_M = 20.0
#: plain network: lane width [m] (SUMO's default 3.2 m) and the most lanes per edge
PLAIN_LANE_WIDTH_M = 3.2
PLAIN_MAX_LANES = 40
#: edge speed limit [m/s] for SUMO-driven vehicles (~108 km/h: above the dataset's recorded speeds)
EDGE_SPEED_M_S = 30.0
#: agent_type -> SUMO vClass (the dataset's types; unknown types drive as cars)
VCLASS = {"car": "passenger", "truck": "truck", "bus": "bus", "motorcycle": "motorcycle"}


def netconvert_binary() -> str:
    import sumo

    return os.path.join(sumo.SUMO_HOME, "bin", "netconvert")


def _fmt(v: float) -> str:
    return f"{v:.3f}".rstrip("0").rstrip(".") if np.isfinite(v) else "0"


def _shape(points: np.ndarray) -> str:
    return " ".join(f"{_fmt(x)},{_fmt(y)}" for x, y in points)


def _map_plain_xml(lanelets: list[Lanelet]) -> tuple[list[tuple[str, float, float]], list[dict]]:
    nodes: list[tuple[str, float, float]] = []

    def node_at(p: np.ndarray) -> str:
        for nid, x, y in nodes:
            if np.hypot(p[0] - x, p[1] - y) < JOIN_M:
                return nid
        nodes.append((f"n{len(nodes)}", float(p[0]), float(p[1])))
        return nodes[-1][0]

    edges = []
    for ll in lanelets:
        a, b = node_at(ll.centre_m[0]), node_at(ll.centre_m[-1])
        if a == b:
            continue  # a closed loop shorter than the snap radius: not drivable
        edges.append({"id": f"l{ll.id}", "from": a, "to": b, "shape": ll.centre_m, "width": ll.width_m, "lanes": 1})
    return nodes, edges


def _plain_cover_xml(table: pd.DataFrame) -> tuple[list[tuple[str, float, float]], list[dict]]:
    """Two edges (eastward along the top, westward along the bottom), each with lanes spread to
    its right, so that together and each alone they cover the extent of every sample."""
    x0, x1 = table["x_m"].min() - PLAIN_MARGIN_M, table["x_m"].max() + PLAIN_MARGIN_M
    y0, y1 = table["y_m"].min() - PLAIN_MARGIN_M, table["y_m"].max() + PLAIN_MARGIN_M
    lanes = int(min(PLAIN_MAX_LANES, np.ceil((y1 - y0) / PLAIN_LANE_WIDTH_M)))
    width = max(PLAIN_LANE_WIDTH_M, (y1 - y0) / lanes)
    y1 = y0 + lanes * width
    nodes = [("w_top", x0, y1), ("e_top", x1, y1), ("e_bottom", x1, y0), ("w_bottom", x0, y0)]
    edges = [
        {"id": "east", "from": "w_top", "to": "e_top", "shape": None, "width": width, "lanes": lanes},
        {"id": "west", "from": "e_bottom", "to": "w_bottom", "shape": None, "width": width, "lanes": lanes},
    ]
    return nodes, edges


def write_network(out_dir: Path, name: str, table: pd.DataFrame, lanelets: list[Lanelet] | None) -> Path:
    """NAME.nod.xml, NAME.edg.xml and NAME.net.xml (see module); returns the net file."""
    nodes, edges = _map_plain_xml(lanelets) if lanelets else _plain_cover_xml(table)
    nod, edg, net = (out_dir / f"{name}.{ext}" for ext in ("nod.xml", "edg.xml", "net.xml"))
    nod.write_text(
        "<nodes>\n"
        + "".join(f'    <node id="{n}" x="{_fmt(x)}" y="{_fmt(y)}" type="priority"/>\n' for n, x, y in nodes)
        + "</nodes>\n"
    )
    lines = []
    for e in edges:
        spread = "center" if e["shape"] is not None else "right"
        shape = f' shape="{_shape(e["shape"])}"' if e["shape"] is not None else ""
        lines.append(
            f'    <edge id="{e["id"]}" from="{e["from"]}" to="{e["to"]}" numLanes="{e["lanes"]}" '
            f'width="{_fmt(e["width"])}" speed="{EDGE_SPEED_M_S:g}" spreadType="{spread}"{shape}/>\n'
        )
    edg.write_text("<edges>\n" + "".join(lines) + "</edges>\n")
    cmd = [
        netconvert_binary(),
        "--node-files",
        str(nod),
        "--edge-files",
        str(edg),
        "--output-file",
        str(net),
        "--offset.disable-normalization",
        "true",
        "--no-turnarounds",
        "true",
        "--no-warnings",
        "true",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        msg = " ".join(ln.strip() for ln in (done.stderr + done.stdout).splitlines() if ln.strip())
        raise VvlpError(f"{net}: netconvert failed: {msg}")
    return net


def _read_net(path: Path):
    import sumolib

    return sumolib.net.readNet(str(path))


def _nearest_lanes(net_path: Path, table: pd.DataFrame) -> dict[str, tuple[str, int, float]]:
    """Each agent's (edge id, lane index, lane position [m]) nearest to its first front bumper,
    in its direction of travel where a lane within 10 m has it (for the SUMO-alone routes)."""
    import warnings

    net = _read_net(net_path)
    out = {}
    with warnings.catch_warnings():  # without the optional rtree, sumolib searches all lanes
        warnings.filterwarnings("ignore", "Module .rtree. not available", UserWarning)
        for agent, g in table.groupby("agent", sort=False):
            r = g.iloc[0]
            x = r["x_m"] + 0.5 * r["length_m"] * np.cos(r["psi_rad"])
            y = r["y_m"] + 0.5 * r["length_m"] * np.sin(r["psi_rad"])
            best = None
            for lane, dist in net.getNeighboringLanes(x, y, 10.0):
                pos, _ = lane.getClosestLanePosAndDist((x, y))
                shape = np.asarray(lane.getShape())
                seg = np.diff(shape, axis=0)
                k = int(np.clip(np.searchsorted(np.cumsum(np.hypot(*seg.T)), pos), 0, len(seg) - 1))
                along = seg[k] @ (np.cos(r["psi_rad"]), np.sin(r["psi_rad"])) >= 0
                score = (not along, dist)
                if best is None or score < best[0]:
                    best = (score, lane.getEdge().getID(), lane.getIndex(), pos)
            if best is None:  # off the map's lanes: any edge (the replay places it where recorded)
                edge = net.getEdges()[0]
                best = (None, edge.getID(), 0, 0.0)
            out[str(agent)] = best[1:]
    return out


def write_scenario(
    out_dir: str | Path,
    name: str,
    table: pd.DataFrame,
    lanelets: list[Lanelet] | None = None,
    pairs: pd.DataFrame | None = None,
    background_veh_h: float | None = None,
) -> dict[str, Path]:
    """All files of one imported scenario (see module); returns them by role."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    net = write_network(out_dir, name, table, lanelets)
    place = _nearest_lanes(net, table)
    firsts = table.groupby("agent", sort=False).first()
    edges = sorted({p[0] for p in place.values()})
    types, vehicles = [], []
    for agent, r in firsts.sort_values("t_s", kind="stable").iterrows():
        edge, lane, pos = place[str(agent)]
        vclass = "bicycle" if not r["lights"] else VCLASS.get(str(r["agent_type"]), "passenger")
        param = '><param key="vlp.equipped" value="false"/></vType>' if not r["lights"] else "/>"
        types.append(
            f'    <vType id={quoteattr("t_" + str(agent))} vClass="{vclass}" length="{_fmt(r["length_m"])}" '
            f'width="{_fmt(r["width_m"])}" minGap="0"{param}\n'
        )
        vehicles.append(
            f'    <vehicle id={quoteattr(str(agent))} type={quoteattr("t_" + str(agent))} route="r_{edge}" '
            f'depart="{_fmt(r["t_s"])}" departLane="{lane}" departPos="{_fmt(pos)}" departSpeed="max"/>\n'
        )
    routes = [f'    <route id="r_{e}" edges="{e}"/>\n' for e in edges]
    add = out_dir / f"{name}.types.add.xml"
    add.write_text("<additional>\n" + "".join(types + routes) + "</additional>\n")
    rou = out_dir / f"{name}.rou.xml"
    rou.write_text(
        "<!-- the recorded vehicles as SUMO routes, for opening the scenario in SUMO itself; a vvlp-sumo run\n"
        f"     replays {name}.replay.parquet exactly instead (docs/interaction.md) -->\n"
        "<routes>\n" + "".join(vehicles) + "</routes>\n"
    )
    replay = table.assign(
        vehicle=table["agent"].astype(str),
        type_id="t_" + table["agent"].astype(str),
        route_id=[f"r_{place[str(a)][0]}" for a in table["agent"]],
    )
    replay_file = out_dir / f"{name}.replay.parquet"
    replay[list(REPLAY_COLUMNS) + ["width_m", "agent_type"]].to_parquet(replay_file, index=False)
    files = {"network": net, "types": add, "routes": rou, "replay": replay_file}
    route_files = [rou.name]
    if background_veh_h:
        files["background"] = _write_background(out_dir, name, background_veh_h, table)
        route_files.append(files["background"].name)
    if pairs is not None:
        files["pairs"] = out_dir / f"{name}.pairs.csv"
        pairs[["timestamp_ms", "ego", "target"]].to_csv(files["pairs"], index=False)
    # an earlier import into the same folder must not leave a pairs or background file that this
    # one did not ask for (the replay picks them up by name)
    for role, suffix in (("pairs", ".pairs.csv"), ("background", ".background.rou.xml")):
        if role not in files:
            (out_dir / f"{name}{suffix}").unlink(missing_ok=True)
    begin, end = table["t_s"].min() - STEP_S, table["t_s"].max() + 1.0
    cfg = out_dir / f"{name}.sumocfg"
    cfg.write_text(
        f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- imported by vvlp-sumo import-interaction; the recorded motion is in {name}.replay.parquet -->
<configuration>
    <input>
        <net-file value="{net.name}"/>
        <additional-files value="{add.name}"/>
        <route-files value="{",".join(route_files)}"/>
    </input>
    <time><begin value="{_fmt(max(begin, 0.0))}"/><end value="{_fmt(end)}"/><step-length value="{STEP_S:g}"/></time>
    <processing>
        <collision.action value="none"/>
        <time-to-teleport value="-1"/>
        <ignore-route-errors value="true"/>
    </processing>
</configuration>
"""
    )
    files["sumocfg"] = cfg
    return files


def _write_background(out_dir: Path, name: str, veh_h: float, table: pd.DataFrame) -> Path:
    """A flow of ``veh_h`` vehicles per hour on every edge no other edge leads into."""
    net = _read_net(out_dir / f"{name}.net.xml")
    entries = [e.getID() for e in net.getEdges() if not e.getIncoming() and not e.isSpecial()]
    begin, end = table["t_s"].min(), table["t_s"].max()
    flows = "".join(
        f'    <flow id="bg_{e}" type="background" begin="{_fmt(begin)}" end="{_fmt(end)}" '
        f'vehsPerHour="{veh_h:g}" route="r_bg_{e}" departLane="random" departSpeed="max"/>\n'
        for e in sorted(entries)
    )
    routes = "".join(f'    <route id="r_bg_{e}" edges="{e}"/>\n' for e in sorted(entries))
    path = out_dir / f"{name}.background.rou.xml"
    path.write_text(
        "<!-- SUMO-driven background traffic (vvlp-sumo import-interaction, option background) -->\n"
        f'<routes>\n    <vType id="background" vClass="passenger"/>\n{routes}{flows}</routes>\n'
    )
    return path
