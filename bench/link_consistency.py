"""The table of docs/real_networks.md, "Reading a city run's error over bound": how far each
method's error runs beyond its bound, overall and where the measurements agree with the 2-D
truth the methods assume.

    vvlp-sumo run most/most_from_state.sumocfg --duration 1 --measurements --out RUN
    python bench/link_consistency.py RUN [--sigmas 3] [--over 10]

A pair-instant's TX 1-RX 1 link "agrees" where its measured bearing and range lie within
``--sigmas`` predicted standard deviations of the bearing atan2(x, y) and the distance
hypot(x, y) of the truth (target TX 1 in the ego face's frame, RX 1 at its origin: docs/schema.md)
at the error reference. Only rows whose pair-instant has both of these measurements count.
Prints per method the OK rows, the median error over bound, the share above ``--over`` bounds,
the same among the agreeing rows, and their median; and the share of pair-instants that do not
agree.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from vvlp_sumo.recorder import read_table

KEYS = ["time_ms", "ego", "target", "ego_face", "target_face"]


def keyed(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with its pair-instant keys as plain values (integer ms, strings) to join on."""
    out = frame.assign(time_ms=(frame["time_s"] * 1000).round().astype(np.int64))
    for c in KEYS[1:]:
        out[c] = out[c].astype(str)
    return out


def consistency_table(run_dir, sigmas: float, over: float) -> tuple[pd.DataFrame, float]:
    est = keyed(read_table(run_dir, "estimates"))
    links = read_table(run_dir, "links")
    link = keyed(links[(links["rx"] == 1) & (links["tx"] == 1)])  # (1-based: RX 1, TX 1)
    link = link[(link["bearing_reason"] == 0) & (link["range_reason"] == 0)]
    cols = ["bearing_rad", "bearing_std_rad", "range_m", "range_std_m"]
    rows = est[est["reason"] == 0].merge(link[KEYS + cols], on=KEYS)
    z_bearing = (rows["bearing_rad"] - np.arctan2(rows["x_true_m"], rows["y_true_m"])) / rows["bearing_std_rad"]
    z_range = (rows["range_m"] - np.hypot(rows["x_true_m"], rows["y_true_m"])) / rows["range_std_m"]
    rows = rows.assign(
        ratio=rows["error_m"] / rows["sqrt_crlb_m"], agrees=(z_bearing.abs() <= sigmas) & (z_range.abs() <= sigmas)
    )
    table = rows.groupby("method", observed=True).apply(
        lambda g: pd.Series(
            {
                "OK rows": len(g),
                "median error / bound": g["ratio"].median(),
                f"> {over:g} bounds": (g["ratio"] > over).mean(),
                f"> {over:g} bounds where the link agrees": (g["ratio"][g["agrees"]] > over).mean(),
                "median where it agrees": g["ratio"][g["agrees"]].median(),
            }
        ),
        include_groups=False,
    )
    pair_instants = rows.drop_duplicates(KEYS)
    return table, 1.0 - pair_instants["agrees"].mean()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", help="a run folder written with --measurements")
    ap.add_argument("--sigmas", type=float, default=3.0)
    ap.add_argument("--over", type=float, default=10.0)
    a = ap.parse_args()
    table, disagree = consistency_table(a.run_dir, a.sigmas, a.over)
    print("| method | " + " | ".join(table.columns) + " |")
    print("|---" * (len(table.columns) + 1) + "|")
    for method, row in table.iterrows():
        print(f"| {method} | {int(row.iloc[0])} | " + " | ".join(f"{v:.4g}" for v in row.iloc[1:]) + " |")
    print(f"\npair-instants whose TX 1-RX 1 link misses the 2-D truth by > {a.sigmas:g} std: {disagree:.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
