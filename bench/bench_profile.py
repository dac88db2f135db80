"""Where the time of a SUMO step with VLP goes: a table by pipeline stage (cProfile).

The 1000-vehicle highway of bench_cosim (bench/long_highway.py), after the same warm-up, one
SUMO step untimed (kernels loaded), then ``--steps`` steps under cProfile with output files (as
a user's run: estimates finished and written). Each row is a stage's cumulative time per step
and its share of the step; rows can overlap only where one stage calls another (marked).

    python bench/bench_profile.py [--vehicles 1000] [--steps 10] [--fidelity analytic] [--methods all]
        [--no-out] [--lines [--min-share 2]] [--timers]

``--fidelity bound:sampled`` sets ``measure.bound_instants`` as bench_cosim does. ``--no-out``
runs without output files (as bench_cosim). ``--lines`` gives a line profile instead
(line_profiler: ``pip install -e ".[bench]"``) of the pipeline's main functions (LINE_TARGETS):
every line taking at least ``--min-share`` percent of the profiled steps, in ms per step.
``--timers`` times the stages with a clock around each stage function instead of cProfile
(no per-call overhead inside the stages: their true wall time, nested stages not subtracted).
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
    ("SUMO step (libsumo)", "session.py", "step"),
    ("snapshot: poses, lanes, leaders (libsumo reads)", "step_snapshot.py", "take"),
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


#: functions of the line profile (module, qualified name): the step, each stage, their hot helpers
LINE_TARGETS = (
    ("vvlp_sumo.cosim.runner", "SumoRun.step"),
    ("vvlp_sumo.cosim.step_snapshot", "StepSnapshots.take"),
    ("vvlp_sumo.cosim.plugin", "VlpPlugin.estimate"),
    ("vvlp_sumo.channel", "link_budget"),
    ("vvlp_sumo.face_pairs", "measure_from_budgets"),
    ("vvlp_sumo.measure.signals", "signals_from_budgets"),
    ("vvlp_sumo.measure.techniques", "measure_links"),
    ("vvlp_sumo.geometry", "candidate_face_pairs"),
    ("vvlp_sumo.geometry", "occluded_links"),
    ("vvlp_sumo.pair_stage", "fixes_and_bounds"),
    ("vvlp_sumo.positioning.fused", "Fused.estimate_full"),
)


def line_profile(run, steps: int, min_share: float) -> None:
    """Print the lines of LINE_TARGETS that take at least ``min_share`` % of ``steps`` steps."""
    import importlib

    from line_profiler import LineProfiler

    lp = LineProfiler()
    for module, qualname in LINE_TARGETS:
        obj = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
        lp.add_function(obj)
    lp.enable_by_count()
    for _ in range(steps):
        run.step()
    lp.disable_by_count()
    stats = lp.get_stats()
    is_step = lambda f, name: f.endswith("runner.py") and name.split(".")[-1] == "step"
    total = sum(t for (f, _, name), lines in stats.timings.items() if is_step(f, name) for _, _, t in lines)
    print("| function | line | ms per step | share of the step | code |\n|---|---|---|---|---|")
    for (filename, _, name), lines in sorted(stats.timings.items(), key=lambda kv: kv[0][1]):
        source = Path(filename).read_text().splitlines()
        for lineno, _, t in lines:
            if not is_step(filename, name) and t >= min_share / 100 * total:
                code = source[lineno - 1].strip().replace("|", "\\|")[:70]
                ms = 1000 * t * stats.unit / steps
                name = name.split(".")[-1]
                print(f"| {Path(filename).stem}.{name} | {lineno} | {ms:.1f} | {t / total:.0%} | `{code}` |")
    print(f"| whole step | | {1000 * total * stats.unit / steps:.1f} | 100% | |")


def stage_timers() -> dict[tuple[str, str], float]:
    """Wrap every STAGES function and the runner's step (wherever vvlp_sumo imported them) with a
    wall clock; returns the {(file suffix, function name): seconds} the wrappers add up (keyed by
    file too: the session's SUMO step and the runner's whole step share a name)."""
    import functools
    import sys
    import time

    spent: dict[str, float] = {}

    def timed(fn, key):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[key] = spent.get(key, 0.0) + time.perf_counter() - t0

        return wrapper

    wanted = {(suffix, fn) for _, suffix, fn in STAGES} | {("runner.py", "step")}
    wrapped = {}
    for module in [m for name, m in sys.modules.items() if name.startswith("vvlp_sumo")]:
        holders = [module] + [c for c in vars(module).values() if isinstance(c, type)]
        for holder in holders:
            for name, obj in list(vars(holder).items()):
                code = getattr(obj, "__code__", None)
                key = next((k for k in wanted if k[1] == name and code and code.co_filename.endswith(k[0])), None)
                if key is not None:
                    wrapped.setdefault(obj, timed(obj, key))
                    setattr(holder, name, wrapped[obj])
    return spent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--begin", type=float, default=20.0)
    ap.add_argument("--fidelity", default="analytic")
    ap.add_argument("--methods", default="all")
    ap.add_argument("--no-out", action="store_true", help="no output files (as bench_cosim)")
    ap.add_argument("--lines", action="store_true", help="a line profile (line_profiler) instead of stages")
    ap.add_argument("--min-share", type=float, default=2.0, help="--lines: smallest share shown [%%]")
    ap.add_argument("--timers", action="store_true", help="stage clocks instead of cProfile")
    a = ap.parse_args()
    fid, _, instants = a.fidelity.partition(":")
    over = {"measure.fidelity": fid} | ({"measure.bound_instants": instants} if instants else {})
    with tempfile.TemporaryDirectory() as tmp:
        path = write_scenario(a.vehicles, Path(tmp) / "scenario")
        run = SumoRun(
            path, preset("physics").replace(over), get_methods(a.methods), seed=0,
            duration_s=(a.steps + 1) * 0.1, begin_s=a.begin - 0.1, out_dir=None if a.no_out else Path(tmp) / "out",
        )  # fmt: skip
        run.start()
        run.step()
        if a.lines:
            print(f"{a.fidelity}, {a.vehicles} vehicles, {a.steps} steps under line_profiler")
            line_profile(run, a.steps, a.min_share)
            run.close()
            return
        if a.timers:
            spent = stage_timers()
            for _ in range(a.steps):
                run.step()
            pairs = sum(run.stats.pairs_per_instant[-a.steps * 10 :]) / (a.steps * 10)
            run.close()
            print(f"{a.fidelity}, {a.vehicles} vehicles, {pairs:.0f} face pairs per instant, {a.steps} steps, clocks")
            seconds = {fn: spent.get((sfx, fn), 0.0) for _, sfx, fn in STAGES}
            stage_table(seconds, spent[("runner.py", "step")], a.steps)
            return
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(a.steps):
            run.step()
        prof.disable()
        pairs = sum(run.stats.pairs_per_instant[-a.steps * 10 :]) / (a.steps * 10)
        run.close()
    stats = pstats.Stats(prof).stats
    total = sum(v[3] for (f, _, name), v in stats.items() if f.endswith("runner.py") and name == "step")
    print(f"{a.fidelity}, {a.vehicles} vehicles, {pairs:.0f} face pairs per instant, {a.steps} steps under cProfile")
    cum = {fn: sum(v[3] for (f, _, n), v in stats.items() if f.endswith(sfx) and n == fn) for _, sfx, fn in STAGES}
    stage_table(cum, total, a.steps)


def stage_table(seconds: dict[str, float], total_s: float, steps: int) -> None:
    """Print the STAGES table: each stage's seconds (by function name) per step and share."""
    print("| stage | ms per step | share of the step |\n|---|---|---|")
    for label, _, fn in STAGES:
        print(f"| {label} | {1000 * seconds[fn] / steps:.1f} | {seconds[fn] / total_s:.0%} |")
    print(f"| whole step | {1000 * total_s / steps:.1f} | 100% |")


if __name__ == "__main__":
    main()
