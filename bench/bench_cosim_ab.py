"""A/B benchmark of the SUMO plugin: this checkout against another one (bench_cosim in both).

Runs each tree's own ``bench/bench_cosim.py`` (1000 vehicles by default) in a fresh process
with that tree first on the path, the two trees interleaved ``--repeat`` times (old, new, old,
new, ...: the machine's speed drifts, so each pair of runs gives one ratio). Prints, per
fidelity, both trees' cost per face-pair instant (median and range over the repeats) and the
median of the pairwise ratios old / new.

    git worktree add /tmp/old <commit>
    python bench/bench_cosim_ab.py --old /tmp/old [--repeat 3] [--vehicles 1000]
        [--fidelities analytic,bound:sampled] [--methods all]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]


def one(tree: Path, a) -> dict[str, float]:
    """{fidelity: us per face-pair instant} of one bench_cosim run of ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    script = tree / "bench" / "bench_cosim.py"
    cmd = [sys.executable, str(script), "--vehicles", str(a.vehicles), "--duration", str(a.duration)]
    cmd += ["--methods", a.methods]
    # bench_cosim before the bound fidelity had no --fidelities and ran analytic only, its
    # rows starting with the vehicle target (us per face-pair instant in column 6, not 7)
    legacy = "--fidelities" not in script.read_text()
    if not legacy:
        cmd += ["--fidelities", a.fidelities]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=tree / "bench", env=env).stdout
    rows = [line.split() for line in out.splitlines()[1:] if line.strip()]
    if legacy:
        return {"analytic": float(rows[0][6])}
    return {r[0]: float(r[7]) for r in rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", type=Path, required=True, help="the other checkout (a git worktree)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--methods", default="all")
    ap.add_argument("--fidelities", default="analytic,bound:sampled")
    a = ap.parse_args()
    runs = {"old": [], "new": []}
    for i in range(a.repeat):
        for name, tree in (("old", a.old.resolve()), ("new", NEW)):
            runs[name].append(one(tree, a))
            print(f"repeat {i + 1} {name}: {runs[name][-1]}", file=sys.stderr, flush=True)
    print("| fidelity | old [us per face-pair instant] | new [us] | old / new (median of pairs) |")
    print("|---|---|---|---|")
    for fid in a.fidelities.split(","):
        if fid not in runs["old"][0]:
            continue  # a fidelity the old tree does not have
        old, new = [r[fid] for r in runs["old"]], [r[fid] for r in runs["new"]]
        ratio = statistics.median(o / n for o, n in zip(old, new))

        def fmt(v):
            return f"{statistics.median(v):.2f} ({min(v):.2f}-{max(v):.2f})"

        print(f"| {fid} | {fmt(old)} | {fmt(new)} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
