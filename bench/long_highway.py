"""A longer copy of the shipped ``highway`` scenario holding a chosen number of vehicles.

The shipped highway (6 km, ~210 vehicles at demand scale 1) cannot hold 1000 or 3000 vehicles
without jamming. For the scaling benchmark the road keeps the shipped layout (3 lanes, the two
on-ramps with their 250 m acceleration lanes at x = 1000 m and 4000 m), flows and vehicle types,
and is extended in 1 km edges until, at the shipped highway's own traffic density, it holds the
requested number of vehicles (fewer than the shipped ~210: the shipped road, sparser, its fill
and flows scaled down); so pairs per vehicle stay comparable and cost growth with vehicle count shows the
pipeline's complexity, not congestion. The road is filled at t = 0 (vehicles inserted at random
free positions on every edge) and fed at its upstream end by the shipped flows, so after a
short warm-up the count stays near the target.

    python bench/long_highway.py --vehicles 1000 --out /tmp/hw1000   # writes highway.sumocfg
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
from pathlib import Path

#: Vehicles per km of the shipped highway at demand scale 1 (measured there: 200-212 vehicles on
#: its 6 km between 250 s and 350 s; docs/performance.md).
DENSITY_VEH_PER_KM = 35.0
#: Car share of the shipped upstream flows (highway.rou.xml: 2700 cars, 300 trucks per hour).
CAR_SHARE = 0.9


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
    length_km = max(6, math.ceil(vehicles / DENSITY_VEH_PER_KM))
    # fewer vehicles than the shipped 6 km hold: the same road, sparser (fill and flows scaled)
    density = min(DENSITY_VEH_PER_KM, vehicles / length_km)
    scale = density / DENSITY_VEH_PER_KM
    ext = length_km - 6  # 1 km edges after the shipped 6 km
    nodes = ['<node id="h0" x="0" y="0"/>', '<node id="h1" x="1000" y="0"/>',
             '<node id="h2" x="1250" y="0"/>', '<node id="h3" x="4000" y="0"/>',
             '<node id="h4" x="4250" y="0"/>', '<node id="h5" x="6000" y="0"/>',
             '<node id="hr" x="700" y="-80"/>', '<node id="hr2" x="3700" y="-80"/>']
    nodes += [f'<node id="e{k}" x="{6000 + 1000 * (k + 1)}" y="0"/>' for k in range(ext)]
    edges = ['<edge id="hw_in" from="h0" to="h1" numLanes="3" speed="33.33"/>',
             '<edge id="onramp" from="hr" to="h1" numLanes="1" speed="25"/>',
             '<edge id="hw_merge" from="h1" to="h2" numLanes="4" speed="33.33"/>',
             '<edge id="hw_mid" from="h2" to="h3" numLanes="3" speed="33.33"/>',
             '<edge id="onramp2" from="hr2" to="h3" numLanes="1" speed="25"/>',
             '<edge id="hw_merge2" from="h3" to="h4" numLanes="4" speed="33.33"/>',
             '<edge id="hw_out" from="h4" to="h5" numLanes="3" speed="33.33"/>']
    prev = "h5"
    for k in range(ext):
        edges.append(f'<edge id="x{k}" from="{prev}" to="e{k}" numLanes="3" speed="33.33"/>')
        prev = f"e{k}"
    main = ["hw_in", "hw_merge", "hw_mid", "hw_merge2", "hw_out"] + [f"x{k}" for k in range(ext)]
    (out / "hw.nod.xml").write_text("<nodes>\n" + "\n".join(nodes) + "\n</nodes>\n")
    (out / "hw.edg.xml").write_text("<edges>\n" + "\n".join(edges) + "\n</edges>\n")
    subprocess.run([_netconvert(), "--node-files", "hw.nod.xml", "--edge-files", "hw.edg.xml",
                    "--output-file", "hw.net.xml", "--no-turnarounds", "true",
                    "--output.street-names", "false"], cwd=out, check=True, capture_output=True)
    edge_km = ({"hw_in": 1.0, "hw_merge": 0.25, "hw_mid": 2.75, "hw_merge2": 0.25, "hw_out": 1.75}
               | {f"x{k}": 1.0 for k in range(ext)})
    routes = [f'<route id="from_{e}" edges="{" ".join(main[i:])}"/>' for i, e in enumerate(main)]
    routes.append(f'<route id="ramp" edges="onramp {" ".join(main[1:])}"/>')
    routes.append(f'<route id="ramp2" edges="onramp2 {" ".join(main[3:])}"/>')
    fills = []
    for e in main:  # the road filled at the shipped density at t = 0
        n = round(density * edge_km[e])
        n_car = round(CAR_SHARE * n)
        for vtype, count in (("car", n_car), ("truck", n - n_car)):
            if count:
                fills.append(f'<flow id="fill_{e}_{vtype}" type="{vtype}" route="from_{e}" begin="0" end="1" '
                             f'number="{count}" departPos="random_free" departLane="random" departSpeed="max"/>')
    (out / "hw.rou.xml").write_text(f"""<routes>
    <vType id="car" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0.5" speedDev="0.1" lcCooperative="0.8"/>
    <vType id="truck" length="12" width="2.5" accel="1.2" decel="4.0" sigma="0.5" vClass="truck" speedDev="0.05" maxSpeed="25">
        <param key="vlp.lightHeight" value="1.3"/>
        <param key="vlp.lightInset" value="0.2"/>
    </vType>
    {chr(10).join(routes)}
    {chr(10).join(fills)}
    <flow id="cars" type="car" route="from_hw_in" begin="0" end="36000" vehsPerHour="{2700 * scale:g}" departLane="best" departSpeed="max"/>
    <flow id="trucks" type="truck" route="from_hw_in" begin="0" end="36000" vehsPerHour="{300 * scale:g}" departLane="best" departSpeed="max"/>
    <flow id="ramp_cars" type="car" route="ramp" begin="0" end="36000" vehsPerHour="{600 * scale:g}" departLane="best" departSpeed="max"/>
    <flow id="ramp2_cars" type="car" route="ramp2" begin="0" end="36000" vehsPerHour="{600 * scale:g}" departLane="best" departSpeed="max"/>
</routes>
""")
    cfg = out / "highway.sumocfg"
    cfg.write_text("""<configuration>
    <input><net-file value="hw.net.xml"/><route-files value="hw.rou.xml"/></input>
    <time><begin value="0"/><end value="36000"/><step-length value="0.1"/></time>
    <processing><lanechange.duration value="2"/></processing>
</configuration>
""")
    return cfg


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    print(write_scenario(a.vehicles, a.out))


if __name__ == "__main__":
    main()
