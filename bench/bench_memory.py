"""Benchmark: peak memory (RSS) and wall time of the main job and of its report, by simulated
duration, to show that neither grows with the run's length.

For each duration D: ``vvlp-sumo run highway --begin 250 --duration D`` in a fresh process, then
``vvlp-sumo report`` on its folder in another; peak RSS of each process from the operating
system's accounting of that child (``os.wait4``), the report's share of the run's wall time from
the run's own summary. Prints a table with ratios against the first duration.

    python bench/bench_memory.py [--durations 5,20,60] [--begin 250]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def measure(args: list[str]) -> tuple[float, float, str]:
    """(wall s, peak RSS MiB, stdout) of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "vvlp_sumo", *args], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"{' '.join(args)}: exit {proc.returncode}")
    return time.perf_counter() - t0, usage.ru_maxrss / 1024.0, out  # ru_maxrss in KiB on Linux


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", default="5,20,60")
    ap.add_argument("--begin", type=float, default=250.0)
    a = ap.parse_args()
    print(
        f"{'duration [s]':>12s} {'run wall [s]':>12s} {'run peak [MiB]':>15s} {'x first':>8s} "
        f"{'report in run [s]':>18s} {'share':>6s} {'report alone [s]':>17s} {'report peak [MiB]':>18s} {'x first':>8s}"
    )
    first = None
    with tempfile.TemporaryDirectory() as tmp:
        for d in (float(x) for x in a.durations.split(",")):
            out = Path(tmp) / f"d{d:g}"
            wall, peak, text = measure(
                ["run", "highway", "--begin", f"{a.begin:g}", "--duration", f"{d:g}", "--out", str(out), "--quiet"]
            )
            found = re.search(r"report ([0-9.]+) s", text)
            report_in_run = float(found.group(1)) if found else float("nan")
            r_wall, r_peak, _ = measure(["report", str(out)])
            first = first or (peak, r_peak)
            print(
                f"{d:12g} {wall:12.1f} {peak:15.0f} {peak / first[0]:8.2f} {report_in_run:18.1f} "
                f"{report_in_run / wall:6.0%} {r_wall:17.1f} {r_peak:18.0f} {r_peak / first[1]:8.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
