"""Benchmark: the SUMO plugin's cost against the same SUMO run without it, in one process.

For each demand scale: SUMO alone over [begin, begin + duration] (after the same warm-up), then
the same with the VLP plugin (analytic fidelity, 100 Hz, all methods, no output files). Prints
wall times, their ratio, vehicles and pairs per instant, and the real-time factor.

    python bench/bench_cosim.py [--scales 0.5,1] [--begin 150] [--duration 5]
"""

from __future__ import annotations

import argparse
import time

import libsumo

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.positioning import get_methods


def sumo_alone_s(cfg_path, scale: float, begin: float, duration: float) -> float:
    libsumo.start(["sumo", "-c", str(cfg_path), "--scale", str(scale), "--no-step-log", "true",
                   "--duration-log.disable", "true", "--seed", "0"])
    while libsumo.simulation.getTime() < begin - 1e-9:
        libsumo.simulationStep()
    t0 = time.perf_counter()
    while libsumo.simulation.getTime() < begin + duration - 1e-9:
        libsumo.simulationStep()
        for vid in libsumo.vehicle.getIDList():  # the poses any plugin must read
            libsumo.vehicle.getPosition(vid)
    wall = time.perf_counter() - t0
    libsumo.close()
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scales", default="0.5,1")
    ap.add_argument("--begin", type=float, default=150.0)
    ap.add_argument("--duration", type=float, default=5.0)
    a = ap.parse_args()
    path = resolve_scenario("highway")
    print(f"{'scale':>6s} {'vehicles':>9s} {'pairs/instant':>14s} {'SUMO alone [s]':>15s} "
          f"{'with plugin [s]':>16s} {'ratio':>7s} {'sim s per wall s':>17s}")
    for scale in (float(s) for s in a.scales.split(",")):
        alone = sumo_alone_s(path, scale, a.begin, a.duration)
        run = SumoRun(path, preset("physics"), get_methods("all"), seed=0, duration_s=a.duration,
                      begin_s=a.begin, sumo_args=("--scale", str(scale)))
        run.start()
        vehicles = len(libsumo.vehicle.getIDList())
        t0 = time.perf_counter()
        run.run()
        wall = time.perf_counter() - t0
        pairs = sum(run.pairs_per_instant) / max(1, len(run.pairs_per_instant))
        run.close()
        print(f"{scale:6.2f} {vehicles:9d} {pairs:14.1f} {alone:15.3f} {wall:16.2f} {wall / alone:7.3g} "
              f"{a.duration / wall:17.3g}")


if __name__ == "__main__":
    main()
