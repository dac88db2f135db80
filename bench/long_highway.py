"""A longer copy of the shipped ``highway`` scenario holding a chosen number of vehicles.

The shipped highway (6 km, ~210 vehicles at demand scale 1) cannot hold 1000 or 3000 vehicles
without jamming. For the scaling benchmark the shipped files are read and the road is extended
downstream in 1 km edges (same lanes and speed as its last edge) until, at the shipped
highway's own traffic density, it holds the requested number of vehicles (fewer than the shipped
~210: the shipped road, sparser, its fill and flows scaled down); every shipped route continues
over the extension, vehicle types and flows are the shipped ones. So pairs per vehicle stay
comparable and cost growth with vehicle count shows the pipeline's complexity, not congestion.
The main line ("through" route) is filled at t = 0 (vehicles inserted at random free positions
on every edge, cars and trucks in the shares of the shipped through flows) and fed by the
shipped flows, so after a short warm-up the count stays near the target.

    python bench/long_highway.py --vehicles 1000 --out /tmp/hw1000   # writes highway.sumocfg
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

#: Vehicles per km of the shipped highway at demand scale 1 (measured there: 200-212 vehicles on
#: its 6 km between 250 s and 350 s; docs/performance.md).
DENSITY_VEH_PER_KM = 35.0
#: Length of each added edge [m].
EXTENSION_EDGE_M = 1000.0
#: Long enough for any benchmark [s].
END_S = 36000

SHIPPED = Path(__file__).resolve().parent.parent


def _netconvert() -> str:
    found = shutil.which("netconvert")
    if found:
        return found
    import sumo  # the eclipse-sumo wheel

    return os.path.join(sumo.SUMO_HOME, "bin", "netconvert")


def write_scenario(vehicles: int, out_dir: str | Path) -> Path:
    """Write nodes, edges, net, routes and a .sumocfg for ~``vehicles`` vehicles; return the cfg."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    nodes = ET.parse(SHIPPED / "networks" / "highway.nod.xml").getroot()
    edges = ET.parse(SHIPPED / "networks" / "highway.edg.xml").getroot()
    routes = ET.parse(SHIPPED / "routes" / "highway.rou.xml").getroot()
    xy = {n.get("id"): (float(n.get("x")), float(n.get("y"))) for n in nodes}
    length_m = {e.get("id"): math.dist(xy[e.get("from")], xy[e.get("to")]) for e in edges}
    through = routes.find("route[@id='through']").get("edges").split()
    shipped_km = sum(length_m[e] for e in through) / 1000
    length_km = max(shipped_km, math.ceil(vehicles / DENSITY_VEH_PER_KM))
    # fewer vehicles than the shipped road holds: the same road, sparser (fill and flows scaled)
    density = min(DENSITY_VEH_PER_KM, vehicles / length_km)

    last = edges.find(f"edge[@id='{through[-1]}']")
    prev, (x, y) = last.get("to"), xy[last.get("to")]
    added = []
    for k in range(math.ceil((length_km - shipped_km) * 1000 / EXTENSION_EDGE_M)):
        x += EXTENSION_EDGE_M
        ET.SubElement(nodes, "node", id=f"e{k}", x=f"{x:g}", y=f"{y:g}")
        ET.SubElement(
            edges,
            "edge",
            id=f"x{k}",
            attrib={"from": prev, "to": f"e{k}"},
            numLanes=last.get("numLanes"),
            speed=last.get("speed"),
        )
        length_m[f"x{k}"], prev = EXTENSION_EDGE_M, f"e{k}"
        added.append(f"x{k}")
    ET.ElementTree(nodes).write(out / "hw.nod.xml")
    ET.ElementTree(edges).write(out / "hw.edg.xml")
    subprocess.run(
        [
            _netconvert(),
            "--node-files",
            "hw.nod.xml",
            "--edge-files",
            "hw.edg.xml",
            "--output-file",
            "hw.net.xml",
            "--no-turnarounds",
            "true",
            "--output.street-names",
            "false",
        ],
        cwd=out,
        check=True,
        capture_output=True,
    )

    _extend_routes(routes, through + added, length_m, density)
    ET.ElementTree(routes).write(out / "hw.rou.xml")

    cfg = ET.parse(SHIPPED / "routes" / "highway.sumocfg").getroot()
    cfg.find("input/net-file").set("value", "hw.net.xml")
    cfg.find("input/route-files").set("value", "hw.rou.xml")
    cfg.find("time/end").set("value", str(END_S))
    path = out / "highway.sumocfg"
    ET.ElementTree(cfg).write(path)
    return path


def _extend_routes(routes, main: list[str], length_m: dict, density: float) -> None:
    """The shipped routes along the extended main line, flows over END_S scaled to ``density``
    [veh/km], and the main line filled at t = 0 (vehicle types in the through flows' shares)."""
    scale = density / DENSITY_VEH_PER_KM
    added = main[len(routes.find("route[@id='through']").get("edges").split()) :]
    for route in routes.iter("route"):
        route.set("edges", " ".join(route.get("edges").split() + added))
    flows = list(routes.iter("flow"))
    for flow in flows:
        flow.set("end", str(END_S))
        flow.set("vehsPerHour", f"{float(flow.get('vehsPerHour')) * scale:g}")
    # fill the main line at t = 0, vehicle types in the shares of the shipped through flows
    per_type: dict[str, float] = {}
    for flow in flows:
        if flow.get("route") == "through":
            per_type[flow.get("type")] = per_type.get(flow.get("type"), 0.0) + float(flow.get("vehsPerHour"))
    for i, edge in enumerate(main):
        ET.SubElement(routes, "route", id=f"from_{edge}", edges=" ".join(main[i:]))
        total = density * length_m[edge] / 1000
        for vtype, rate in per_type.items():
            count = round(total * rate / sum(per_type.values()))
            if count:
                ET.SubElement(
                    routes,
                    "flow",
                    id=f"fill_{edge}_{vtype}",
                    type=vtype,
                    route=f"from_{edge}",
                    begin="0",
                    end="1",
                    number=str(count),
                    departPos="random_free",
                    departLane="random",
                    departSpeed="max",
                )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    print(write_scenario(a.vehicles, a.out))


if __name__ == "__main__":
    main()
