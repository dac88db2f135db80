"""A/B benchmark of the waveform fidelity on ES2's work: this checkout against another one.

One ES2 iteration (one pair over 1 s, every method, survey2023 timing: 1 ms windows, the
survey's mean-of-angles phase) with ``measure.fidelity = "waveform"``, each in a fresh process
(one thread), the two trees interleaved ``--repeat`` times; CPU seconds of the ES2 call (imports
and kernel loading excluded, kernels loaded by a warm-up call) and the process's peak RSS.
``--phase ml`` uses the ML phase instead (the physics preset's estimator, same 1 ms windows).

    git worktree add /tmp/old <commit>
    python bench/bench_waveform_ab.py --old /tmp/old [--repeat 3] [--phase moa|ml]

Prints both trees' medians and the ratio old / new.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]
CHILD = """
import resource, sys, time
from vvlp_sumo.config import preset
from vvlp_sumo.paper.es2 import run_es2
over = {"measure.fidelity": "waveform"}
if sys.argv[1] == "ml":
    over["measure.phase_estimator"] = "ml"
cfg = preset("survey2023").replace(over)
run_es2(cfg.replace({"timing.window_s": 1e-4}), iterations=1)  # warm-up: load the kernels
t0 = time.process_time()
run_es2(cfg, iterations=1)
cpu = time.process_time() - t0
print(cpu, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def one(tree: Path, phase: str) -> tuple[float, float]:
    env = {"PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    import os

    out = subprocess.run(
        [sys.executable, "-c", CHILD, phase],
        capture_output=True,
        text=True,
        check=True,
        cwd="/",
        env={**os.environ, **env},
    )
    cpu, rss = out.stdout.split()[-2:]
    return float(cpu), float(rss)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, type=Path, help="the other checkout (e.g. a git worktree)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--phase", default="moa", choices=("moa", "ml"))
    a = ap.parse_args()
    runs: dict[str, list[tuple[float, float]]] = {"old": [], "new": []}
    for _ in range(a.repeat):
        for name, tree in (("old", a.old), ("new", NEW)):
            runs[name].append(one(tree, a.phase))
            print(f"{name}: {runs[name][-1][0]:.2f} CPU-s, peak {runs[name][-1][1]:.0f} MiB", flush=True)
    med = {k: (statistics.median(c for c, _ in v), max(r for _, r in v)) for k, v in runs.items()}
    print(f"| tree | ES2 iteration [CPU-s] (median of {a.repeat}) | peak RSS [MiB] |")
    print("|---|---|---|")
    for k in ("old", "new"):
        print(f"| {k} | {med[k][0]:.2f} | {med[k][1]:.0f} |")
    print(f"ratio old / new: {med['old'][0] / med['new'][0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
