"""Benchmark: a controlled 8-car platoon (platoon_sine, 100 Hz VLP, step 0.01 s) against SUMO
alone on the same scenario, in CPU time (the machine may be shared).

Each case in its own process, after one untimed SUMO step (the compiled kernels loaded):

* ``sumo``: SUMO alone stepping the scenario (its own car following, no TraCI calls);
* ``truth``: our loop driving on the truth (ACC h = 1.2 s), the VLP pipeline running (fused_tracked);
* ``vlp``: the same driving on vlp:fused_tracked;
* ``vlp+out``: the same writing the run's tables (estimates, control) to a scratch folder.

Prints simulated seconds per CPU second (the real-time factor on one core) and each case's
cost over SUMO alone.

    python bench/bench_control.py [--duration 20] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CASE = r"""
import json, sys, tempfile, time
import libsumo
from vvlp_sumo.cosim.scenarios import resolve_scenario
case, duration = sys.argv[1], float(sys.argv[2])
cfg = resolve_scenario("platoon_sine")
if case == "sumo":
    libsumo.start(["sumo", "-c", str(cfg), "--no-step-log", "true", "--no-warnings", "true"])
    libsumo.simulationStep()
    t0 = time.process_time()
    for _ in range(int(round(duration / 0.01))):
        libsumo.simulationStep()
    cpu = time.process_time() - t0
    libsumo.close()
else:
    from vvlp_sumo.config import preset
    from vvlp_sumo.control.loop import build_loop
    from vvlp_sumo.cosim.runner import SumoRun
    from vvlp_sumo.positioning import get_methods
    source = "truth" if case == "truth" else "vlp:fused_tracked"
    loop = build_loop("acc:h=1.2", ["fused_tracked"], 0, source=source)
    out = tempfile.mkdtemp() if case == "vlp+out" else None
    with SumoRun(cfg, preset("physics"), get_methods("fused_tracked"), duration_s=duration + 0.01, out_dir=out,
                 control=loop) as run:
        run.step()
        t0 = time.process_time()
        run.run()
    cpu = time.process_time() - t0  # the run's end (tables written) included
print(json.dumps({"case": case, "cpu_s": cpu}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    cases = ("sumo", "truth", "vlp", "vlp+out")
    best = {}
    for _ in range(a.repeats):  # interleaved: the machine's load hits every case alike
        for case in cases:
            r = subprocess.run([sys.executable, "-c", CASE, case, str(a.duration)], capture_output=True, text=True)
            if r.returncode:
                raise SystemExit(r.stderr[-2000:])
            cpu = json.loads(r.stdout.strip().splitlines()[-1])["cpu_s"]
            best[case] = min(best.get(case, float("inf")), cpu)
    print(f"platoon_sine, 8 cars, {a.duration:g} simulated s, best of {a.repeats} (CPU s)")
    print("| case | CPU s | simulated s per CPU s | over SUMO alone |")
    print("|---|---|---|---|")
    for case in cases:
        print(f"| {case} | {best[case]:.2f} | {a.duration / best[case]:.1f} | {best[case] / best['sumo']:.0f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
