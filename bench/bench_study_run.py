"""Where one study run's CPU time goes: a table by stage, a process clock around each stage.

Executes one run as a study worker does (``execute_run``: SUMO with VLP, the availability
joined instant by instant, the run tables counted) on ``--config`` for ``--duration`` simulated seconds, all
methods, ``--fidelity`` (default bound), and prints each stage's CPU seconds and share of the
run's. Stages nest only where marked; the rest of the run (imports of lazily loaded modules,
manifest, teardown) is the difference to the total.

    vvlp-sumo build-most ../shared/data/most --out /tmp/most --state-at 1150
    python bench/bench_study_run.py --config /tmp/most/most_from_state.sumocfg [--duration 20]
"""

from __future__ import annotations

import argparse
import collections
import functools
import sys
import tempfile
import time
from pathlib import Path

from vvlp_sumo.cosim import plugin, runner, session, step_snapshot
from vvlp_sumo.study import availability, execute
from vvlp_sumo.study.spec import RunSpec

#: (label, owner, attribute): the stages, in the run's order
STAGES = (
    ("SUMO start (load, state)", session.SumoSession, "open"),
    ("run start (network, first snapshot; includes SUMO start)", runner.SumoRun, "start"),
    ("SUMO steps", session.SumoSession, "step"),
    ("snapshots (SUMO reads)", step_snapshot.StepSnapshots, "take"),
    ("relations (the step's pairs, before the plugin)", runner, "step_relations"),
    ("plugin: poses over the step", plugin.VlpPlugin, "_step_poses"),
    ("plugin: candidate pairs (the relations' face pairs)", plugin.VlpPlugin, "_candidates"),
    ("plugin: link budgets, measurements", plugin.VlpPlugin, "_measure"),
    ("plugin: occlusion, levels", plugin.VlpPlugin, "_blocked"),
    ("plugin: pair stage (fixes, bounds)", plugin.VlpPlugin, "_fix"),
    ("plugin: finished rows", plugin.VlpPlugin, "finalize"),
    ("relations rows (reasons, columns)", runner, "relation_rows"),
    ("availability joined per instant", availability.StepJoin, "write"),
    ("run end (pending period)", runner.SumoRun, "close"),
    ("availability gathered", availability.StepJoin, "result"),
    ("run tables (shares, outages)", execute, "count_tables"),
)


def clocked(spent: dict) -> None:
    """Wrap each stage with a process-time clock adding to ``spent[label]``."""
    for label, owner, name in STAGES:
        fn = getattr(owner, name)

        @functools.wraps(fn)
        def timed(*args, _fn=fn, _label=label, **kwargs):
            t0 = time.process_time()
            try:
                return _fn(*args, **kwargs)
            finally:
                spent[_label] += time.process_time() - t0

        setattr(owner, name, timed)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True, help="a .sumocfg (e.g. one that loads a city's saved state)")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--fidelity", default="bound")
    a = ap.parse_args()
    spec = RunSpec(
        scenario=str(Path(a.config).resolve()),
        begin_s=0.0,
        duration_s=a.duration,
        seed=0,
        penetration=1.0,
        demand=None,
        methods="all",
        preset="physics",
        overrides={"measure.fidelity": a.fidelity},
    )
    spent: dict[str, float] = collections.defaultdict(float)
    clocked(spent)
    with tempfile.TemporaryDirectory(prefix="bench-study-run-") as scratch:
        t0 = time.process_time()
        result = execute.execute_run(spec, scratch)
        total = time.process_time() - t0
    if result["status"] != "complete":
        print(f"run failed: {result['error']}", file=sys.stderr)
        return 1
    print(f"{a.duration:g} s, {result['vehicle_s'] / 3600:.2f} vehicle-h, {a.fidelity}: {total:.2f} CPU-s in all")
    print("| stage | CPU s | share |\n|---|---|---|")
    for label, _, _ in STAGES:
        print(f"| {label} | {spent[label]:.2f} | {100 * spent[label] / total:.0f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
