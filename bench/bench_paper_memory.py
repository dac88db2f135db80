"""Peak memory of the paper commands versus ``--iterations`` (each run in a fresh process).

    python bench/bench_paper_memory.py                      # es1 20/200, es2 100/5000, es4 100/1000
    python bench/bench_paper_memory.py --runs es2:100,5000

Prints peak RSS [MiB] and wall time per run and the ratio of the larger run's peak to the
smaller one's (1.0: memory independent of the iterations). Results: docs/performance.md.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time

WRAPPER = (
    "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
)


def peak_mib(args: list[str]) -> tuple[float, float]:
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", WRAPPER, *args], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1]) / 1024.0, time.perf_counter() - t0  # ru_maxrss is in KiB on Linux


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", default=["es1:20,200", "es2:100,5000", "es4:100,1000"])
    args = ap.parse_args()
    print("| experiment | iterations | peak RSS [MiB] | wall [s] | peak / smallest run's |")
    print("|---|---|---|---|---|")
    for spec in args.runs:
        name, counts = spec.split(":")
        base = None
        for n in counts.split(","):
            with tempfile.TemporaryDirectory() as out:
                mib, wall = peak_mib(
                    [sys.executable, "-m", "vvlp_sumo", "paper", name, "--iterations", n, "--out", out, "--quiet"]
                )
            base = base or mib
            print(f"| {name} | {n} | {mib:.0f} | {wall:.1f} | {mib / base:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
