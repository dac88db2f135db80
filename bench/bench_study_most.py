"""A fleet study on a real city against SUMO alone: simulated vehicle-hours per CPU-hour.

Runs, one after the other, each as its own process tree (CPU time of every descendant counted,
orphans included: this process adopts and waits for them):

1. SUMO alone (libsumo, no VLP) over ``--duration`` seconds from the city's saved state, summing
   vehicle-seconds (vehicles on the road x step length);
2. ``vvlp-sumo study run`` of ``--runs`` runs (seeds 0, 1, ...) of the same span with
   ``--fidelity`` (default bound) on ``--processes`` local processes, its vehicle-seconds from
   the study's runs.csv;
3. SUMO alone again (its rate is the mean of 1 and 3: the machine's speed drifts over minutes).

``--repeats`` rounds of the three; the median ratio closes. ``--sample-interval`` sets the
study's ``measure.bound_sample_interval_s`` (default 0: every SUMO step).

    vvlp-sumo build-most ../shared/data/most --out /tmp/most --state-at 1150
    python bench/bench_study_most.py --config /tmp/most/most_from_state.sumocfg [--duration 60] [--repeats 3]

Prints both rates and their ratio (the study's share of SUMO alone's throughput).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

SUMO_ALONE = """
import sys, libsumo
cfg, duration = sys.argv[1], float(sys.argv[2])
libsumo.start(["sumo", "-c", cfg, "--no-step-log", "true", "--duration-log.disable", "true", "--no-warnings", "true"])
t0 = libsumo.simulation.getTime(); dt = libsumo.simulation.getDeltaT(); vs = 0.0
while libsumo.simulation.getTime() < t0 + duration - 1e-9:
    libsumo.simulationStep()
    vs += libsumo.vehicle.getIDCount() * dt
libsumo.close()
print(vs)
"""


def adopt_orphans() -> None:
    """Make this process the reaper of its descendants' orphans (Linux PR_SET_CHILD_SUBREAPER):
    a process a command leaves behind (a server its driver started) is waited for here, so
    that its CPU time counts too."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(36, 1)  # 36: PR_SET_CHILD_SUBREAPER


def reap_orphans() -> None:
    while True:
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            return


def children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def measured(cmd: list[str]) -> tuple[str, float, float]:
    """(stdout, CPU seconds of the command's process tree, wall seconds)."""
    cpu0, wall0 = children_cpu_s(), time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    reap_orphans()  # (the command's processes that outlived it: their CPU time is the command's)
    return out, children_cpu_s() - cpu0, time.perf_counter() - wall0


def sumo_alone(cfg: str, duration_s: float) -> tuple[float, float]:
    """(vehicle-hours, CPU seconds) of SUMO alone over ``duration_s`` from ``cfg``'s state."""
    out, cpu, _ = measured([sys.executable, "-c", SUMO_ALONE, cfg, str(duration_s)])
    return float(out.strip().splitlines()[-1]) / 3600, cpu


def study(cfg: str, a) -> tuple[float, float, float, float]:
    """(vehicle-hours, CPU seconds, wall seconds) of the whole study command, and its runs' own
    CPU seconds (runs.csv's cpu_s)."""
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        path = Path(tmp) / "study.toml"
        seeds = ", ".join(str(s) for s in range(a.runs))
        path.write_text(
            f'[study]\nscenario = "{cfg}"\nduration_s = {a.duration}\nmethods = "all"\n'
            f'[config]\nmeasure.fidelity = "{a.fidelity}"\n'
            f"measure.bound_sample_interval_s = {a.sample_interval}\n[grid]\nseed = [{seeds}]\n"
        )
        cmd = [sys.executable, "-m", "vvlp_sumo", "study", "run", str(path), "--out", f"{tmp}/out"]
        _, cpu_s, wall_s = measured([*cmd, "--processes", str(a.processes), "--quiet"])
        runs = pd.read_csv(f"{tmp}/out/runs.csv")
        return runs["vehicle_s"].sum() / 3600, cpu_s, wall_s, runs["cpu_s"].sum()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True, help="a .sumocfg that loads the city's saved state")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--fidelity", default="bound")
    ap.add_argument("--repeats", type=int, default=1, help="rounds of SUMO alone, study, SUMO alone")
    ap.add_argument(
        "--sample-interval", type=float, default=0.0, help="measure.bound_sample_interval_s [s] (0: every SUMO step)"
    )
    a = ap.parse_args()
    adopt_orphans()
    cfg = str(Path(a.config).resolve())

    ratios = []
    for r in range(a.repeats):
        # SUMO alone before and after the study: the machine's speed drifts over minutes, and the
        # mean of the two brackets the study's moment
        before = sumo_alone(cfg, a.duration)
        veh_h, cpu_s, wall_s, runs_cpu_s = study(cfg, a)
        after = sumo_alone(cfg, a.duration)
        sumo_rate = (before[0] + after[0]) / ((before[1] + after[1]) / 3600)
        study_rate = veh_h / (cpu_s / 3600)
        ratios.append(study_rate / sumo_rate)
        print(
            f"round {r + 1}: SUMO alone {before[0]:.2f} vehicle-h in {before[1]:.1f} / {after[1]:.1f} CPU-s "
            f"(before / after); study ({a.runs} runs, {a.fidelity}) {veh_h:.2f} vehicle-h in {cpu_s:.1f} CPU-s "
            f"({wall_s:.1f} s, sampled every {a.sample_interval or 'step'}; the runs' own {runs_cpu_s:.1f}, "
            f"the rest {cpu_s - runs_cpu_s:.1f}: driver, forkserver, the workers' starts and ends); "
            f"vehicle-hours per CPU-hour: SUMO alone {sumo_rate:.0f}, study {study_rate:.0f} "
            f"(study / SUMO alone {ratios[-1]:.2f})"
        )
    print(f"study / SUMO alone: median {statistics.median(ratios):.2f} of {len(ratios)} rounds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
