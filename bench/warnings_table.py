"""The measured table of docs/warnings.md: collision warnings on merge_braking per method, at
night and in direct sun, over several seeds (noise realisations of the same SUMO traffic).

    python bench/warnings_table.py [--seeds 5] [--out /tmp/warnings_table]

Runs ``vvlp-sumo run merge_braking --warnings`` per condition and seed, then prints per
threshold, method and relation the true episodes, missed and false warnings summed over the seeds and the
lead-time error's median, as markdown.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pandas as pd

METHODS = "all,hybrid_tracked,fused_tracked"
THRESHOLDS = "ttc<3.0,ttc<2.1,drac>3.0"
CONDITIONS = ("night", "direct_sun")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=Path("/tmp/warnings_table"))
    ap.add_argument("--reuse", action="store_true", help="keep the runs already in --out (their warnings.parquet)")
    a = ap.parse_args()
    rows = []
    for daylight in CONDITIONS:
        for seed in range(a.seeds):
            out = a.out / f"{daylight}_{seed}"
            cmd = [sys.executable, "-m", "vvlp_sumo", "run", "merge_braking", "--duration", "25"]
            cmd += ["--daylight", daylight, "--seed", str(seed), "--methods", METHODS, "--warnings", THRESHOLDS]
            cmd += ["--out", str(out), "--overwrite", "--quiet"]
            if not (a.reuse and (out / "warnings.parquet").is_file()):
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            summary = pd.read_parquet(out / "warnings.parquet")
            rows.append(summary.assign(daylight=daylight, seed=seed))
    table = pd.concat(rows)
    agg = table.groupby(["threshold", "method", "relation", "daylight"], sort=False).agg(
        true=("true_episodes", "sum"),
        missed=("missed", "sum"),
        false=("false_warnings", "sum"),
        lead=("lead_time_median_s", "median"),
    )
    heads = " | ".join(f"{d}: missed / false of true, lead [s]" for d in CONDITIONS)
    print(f"| threshold | method | relation | {heads} |")
    print("|---|---|---|" + "---|" * len(CONDITIONS))
    for (thr, method, relation), g in agg.groupby(level=[0, 1, 2], sort=False):
        cells = []
        for d in CONDITIONS:
            r = g.xs(d, level="daylight").iloc[0]
            lead = f"{r['lead']:+.2f}" if pd.notna(r["lead"]) else "-"
            cells.append(f"{int(r['missed'])} / {int(r['false'])} of {int(r['true'])}, {lead}")
        print(f"| {thr} | {method} | {relation} | {' | '.join(cells)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
