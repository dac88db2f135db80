"""Where the time of a SUMO step with VLP goes: a table by pipeline stage (cProfile).

The 1000-vehicle highway of bench_cosim (bench/long_highway.py), after the same warm-up, one
SUMO step untimed (kernels loaded), then ``--steps`` steps under cProfile with output files (as
a user's run: estimates finished and written). Each row is a stage's cumulative time per step
and its share of the step; rows can overlap only where one stage calls another (marked).

    python bench/bench_profile.py [--vehicles 1000] [--steps 10] [--fidelity analytic] [--methods all]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
from pathlib import Path

from long_highway import write_scenario

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.positioning import get_methods

#: (label, file suffix, function name): the stages, in the pipeline's order
STAGES = (
    ("SUMO step (libsumo)", "runner.py", "_sumo_step"),
    ("snapshot: poses, lanes, leaders (TraCI reads)", "runner.py", "_snapshot"),
    ("candidate face pairs (k-d tree)", "geometry.py", "candidate_face_pairs"),
    ("poses at the window edges (history)", "history.py", "vehicles_at"),
    ("face-pair geometry", "geometry.py", "face_pair_geometry"),
    ("link budgets (channel)", "face_pairs.py", "face_budgets"),
    ("measurements (signals, lock-in, QRX)", "face_pairs.py", "measure_from_budgets"),
    ("occlusion", "geometry.py", "occluded_links"),
    ("running-fix inputs", "pair_stage.py", "running_inputs"),
    ("estimators and CRLBs", "pair_stage.py", "fixes"),
    ("errors over the following period and rows", "plugin.py", "finalize"),
    ("parquet parts", "recorder.py", "add"),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--begin", type=float, default=20.0)
    ap.add_argument("--fidelity", default="analytic")
    ap.add_argument("--methods", default="all")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = write_scenario(a.vehicles, Path(tmp) / "scenario")
        cfg = preset("physics").replace({"measure.fidelity": a.fidelity})
        run = SumoRun(
            path, cfg, get_methods(a.methods), seed=0, duration_s=(a.steps + 1) * 0.1, begin_s=a.begin - 0.1,
            out_dir=Path(tmp) / "out",
        )  # fmt: skip
        run.start()
        run.step()
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(a.steps):
            run.step()
        prof.disable()
        pairs = sum(run.pairs_per_instant[-a.steps * 10 :]) / (a.steps * 10)
        run.close()
    stats = pstats.Stats(prof).stats
    total = sum(v[3] for (f, _, name), v in stats.items() if f.endswith("runner.py") and name == "step")
    print(f"{a.fidelity}, {a.vehicles} vehicles, {pairs:.0f} face pairs per instant, {a.steps} steps under cProfile")
    print("| stage | ms per step | share of the step |\n|---|---|---|")
    for label, suffix, fn in STAGES:
        cum = sum(v[3] for (f, _, name), v in stats.items() if f.endswith(suffix) and name == fn)
        print(f"| {label} | {1000 * cum / a.steps:.1f} | {cum / total:.0%} |")
    print(f"| whole step | {1000 * total / a.steps:.1f} | 100% |")


if __name__ == "__main__":
    main()
