"""The measured table of docs/control.md: each controller on each measurement source, VLP at
clear night and in direct sun, on a scenario (default platoon_sine, 30 s: four whole periods of
the leader's sinusoid after the first).

    python bench/control_table.py [--scenario platoon_sine] [--duration 30] [--processes 2]
        [--controllers acc:h=0.6,acc:h=1.2]

Per run (one process each, no output files): the largest gamma over the followers (braking: the
largest infinity-norm ratio of successive spacing errors; a constant leader, as in
platoon_merge: the smallest TTC), the largest
spacing-error RMS, the smallest true gap, SUMO's collisions and the outage share (steps without
a fresh measurement, over the followers), printed as markdown.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys

CONTROLLERS = ("acc:h=0.6", "acc:h=1.2", "ploeg", "path")
SOURCES = ("truth", "radar", "v2v", "vlp:hybrid", "vlp:fused", "vlp:fused_tracked")
DAYLIGHTS = ("night", "direct_sun")
METHODS = ["hybrid", "fused", "fused_tracked"]


def one(job: tuple) -> dict:
    scenario, duration, control, source, daylight = job
    from vvlp_sumo.config import resolve
    from vvlp_sumo.control.loop import build_loop
    from vvlp_sumo.control.metrics import car_metrics
    from vvlp_sumo.control.profiles import Profile
    from vvlp_sumo.cosim.runner import SumoRun
    from vvlp_sumo.cosim.scenarios import resolve_scenario
    from vvlp_sumo.positioning import get_methods

    cfg = resolve("physics", None, {"daylight.condition": daylight})
    loop = build_loop(control, METHODS, 0, source=source)
    with SumoRun(resolve_scenario(scenario), cfg, get_methods(",".join(METHODS)), duration_s=duration,
                 control=loop) as run:  # fmt: skip
        run.run()
    p: Profile = loop.profile
    f0 = p.frequency_hz if p.kind == "sine" else 0.0
    cars = car_metrics(loop.table(), loop.controller.spacing_m, loop.begin_s, loop.dt_s, f0, p.start_s,
                       loop.collisions_table())  # fmt: skip
    f = cars[cars["position"] > 0]
    return {
        "control": control, "source": source, "daylight": daylight,
        "first": (f["gamma"].max() if f0 > 0 else f["error_inf_ratio"].max() if p.kind == "brake"
                  else f["min_ttc_s"].min()),
        "first_name": "max gamma" if f0 > 0 else "max infinity-norm ratio" if p.kind == "brake" else "min TTC [s]",
        "error_rms_max_m": f["spacing_error_rms_m"].max(),
        "min_gap_m": f["min_gap_m"].min(), "collisions": len({(c[1], c[2]) for c in loop.collisions}),
        "outage_share": f["outage_share"].mean(),
    }  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="platoon_sine")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    a = ap.parse_args()
    controllers = a.controllers.split(",")
    jobs = []
    for control in controllers:
        for source in SOURCES:
            for daylight in DAYLIGHTS if source.startswith("vlp") else DAYLIGHTS[:1]:
                jobs.append((a.scenario, a.duration, control, source, daylight))
    with mp.get_context("spawn").Pool(a.processes, maxtasksperchild=1) as pool:
        rows = pool.map(one, jobs, chunksize=1)
    print(
        f"{a.scenario}, {a.duration:g} s: {rows[0]['first_name']} / max spacing-error RMS [m] / min gap [m] / "
        "collisions / outage share"
    )
    print("| controller | source | " + " | ".join(DAYLIGHTS) + " |")
    print("|---|---|" + "---|" * len(DAYLIGHTS))
    first = lambda x: "> 60" if "TTC" in rows[0]["first_name"] and not x <= 60 else f"{x:.3f}"  # (no threat)
    f = lambda r: (f"{first(r['first'])} / {r['error_rms_max_m']:.2f} / {r['min_gap_m']:.2f} / "
                   f"{r['collisions']} / {r['outage_share']:.3f}")  # fmt: skip
    for control in controllers:
        for source in SOURCES:
            mine = {r["daylight"]: r for r in rows if r["control"] == control and r["source"] == source}
            cells = [f(mine[d]) if d in mine else "(as night: no VLP)" for d in DAYLIGHTS]
            print(f"| {control} | {source} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
