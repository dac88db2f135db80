"""Benchmark: the SUMO plugin's cost against the same SUMO run without it, in one process.

For each vehicle count: the highway scenario lengthened to hold that many vehicles at the
shipped highway's density (bench/long_highway.py), SUMO alone over [begin, begin + duration]
after the same warm-up (measured again before each fidelity), then the same span with the VLP
plugin (analytic fidelity, 100 Hz, all
methods, no output files; VLP starts one SUMO step earlier, untimed, to load the compiled
kernels). Prints wall times, their ratio, vehicles and pairs per instant, the
plugin's cost per face-pair instant and the real-time factor, for each fidelity asked for
(``--fidelities analytic,bound:every,bound:sampled``: the same span, one after the other, in the
same process; ``bound:X`` sets ``measure.bound_instants``). The cost per face-pair instant is
always the plugin's wall time over the face-pair instants of the 100 Hz stream, also where
``bound:sampled`` evaluates only the last of each step's instants (the column "evaluated").

    python bench/bench_cosim.py [--vehicles 100,1000,3000] [--begin 20] [--duration 2] [--methods all]
        [--fidelities analytic]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import libsumo
from long_highway import write_scenario

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.positioning import get_methods


def sumo_alone_s(cfg_path, begin: float, duration: float) -> float:
    libsumo.start(
        ["sumo", "-c", str(cfg_path), "--no-step-log", "true", "--duration-log.disable", "true", "--seed", "0"]
    )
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


def step_length_s(cfg_path) -> float:
    """The scenario's SUMO step length [s]."""
    libsumo.start(["sumo", "-c", str(cfg_path), "--no-step-log", "true", "--duration-log.disable", "true"])
    dt = libsumo.simulation.getDeltaT()
    libsumo.close()
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", default="100,1000,3000")
    ap.add_argument("--begin", type=float, default=20.0)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--methods", default="all", help="estimators to run (comma-separated names or all)")
    ap.add_argument("--fidelities", default="analytic", help="measurement fidelities to time (comma-separated)")
    a = ap.parse_args()
    print(
        f"{'fidelity':>9s} {'target':>7s} {'vehicles':>9s} {'pairs/instant':>14s} {'SUMO alone [s]':>15s} "
        f"{'with plugin [s]':>16s} {'ratio':>7s} {'us/pair-instant':>16s} {'sim s per wall s':>17s} {'evaluated':>10s}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for target in (int(s) for s in a.vehicles.split(",")):
            path = write_scenario(target, Path(tmp) / str(target))
            for fidelity in a.fidelities.split(","):
                # the baseline right before each timed span: this machine's speed drifts by up
                # to 1.4x within minutes, and the plugin's cost is the difference of the two
                alone = sumo_alone_s(path, a.begin, a.duration)
                time_plugin(path, target, alone, fidelity, a)


def time_plugin(path, target: int, alone: float, fidelity: str, a) -> None:
    """One timed span with the plugin at ``fidelity`` (a printed row)."""
    # one SUMO step with VLP before the timed span loads the compiled kernels (numba's
    # cache; a first run on a machine also compiles them, a few seconds)
    dt = step_length_s(path)
    fid, _, instants = fidelity.partition(":")
    over = {"measure.fidelity": fid} | ({"measure.bound_instants": instants} if instants else {})
    run = SumoRun(
        path,
        preset("physics").replace(over),
        get_methods(a.methods),
        seed=0,
        duration_s=a.duration + dt,
        begin_s=a.begin - dt,
    )
    run.start()
    run.step()
    untimed = len(run.stats.pairs_per_instant)
    vehicles = len(libsumo.vehicle.getIDList())
    t0 = time.perf_counter()
    run.run()
    wall = time.perf_counter() - t0
    timed = run.stats.pairs_per_instant[untimed:]
    pairs = sum(timed) / max(1, len(timed))
    stream = pairs * a.duration * run.cfg.timing.vlp_rate_hz  # face-pair instants of the 100 Hz stream
    per_pair_us = (wall - alone) / max(1.0, stream) * 1e6
    evaluated = len(timed) / (a.duration * run.cfg.timing.vlp_rate_hz)
    run.close()
    print(
        f"{fidelity:>9s} {target:7d} {vehicles:9d} {pairs:14.1f} {alone:15.3f} {wall:16.2f} {wall / alone:7.3g} "
        f"{per_pair_us:16.2f} {a.duration / wall:17.3g} {evaluated:10.0%}",
        flush=True,
    )


if __name__ == "__main__":
    main()
