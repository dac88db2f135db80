"""Small, seeded tables of every pipeline, for the regression test (test_regression.py).

A refactor proves itself by giving the same tables for the same seed as before. The cases below
are ES1-ES4 with few iterations under both presets and a short SUMO run of every shipped
scenario (all methods, the links table included); their tables are stored in tests/golden/ and
compared by test_regression.py. After a change that is *meant* to alter results, regenerate
them and say why in the commit:

    python tests/regression_tables.py            # rewrites tests/golden/*.parquet
    python tests/regression_tables.py --compare  # or first: how far the new tables moved

``--compare`` prints, per table and column that differs, the largest relative change of the
finite values, how many values moved by more than 1e-12, and any change in NaN pattern or in
discrete columns (reasons, methods, ids): round-off from a rewritten formula shows as the
former only.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import pandas as pd

GOLDEN = Path(__file__).resolve().parent / "golden"

#: (name, scenario, begin [s], duration [s]) of the SUMO cases: a few simulated seconds where
#: pairs are in view (the highway after a short warm-up, 0.1 s: ~170 face pairs per instant).
SUMO_CASES = (
    ("lane_change", "lane_change", 0.0, 1.0),
    ("merge_braking", "merge_braking", 4.0, 1.0),
    ("platoon", "platoon", 0.0, 1.0),
    ("highway", "highway", 60.0, 0.1),
)


def paper_tables() -> dict[str, pd.DataFrame]:
    from vvlp_sumo.config import preset
    from vvlp_sumo.paper.es1 import run_es1
    from vvlp_sumo.paper.es2 import run_es2
    from vvlp_sumo.paper.es3 import run_es3
    from vvlp_sumo.paper.es4 import run_es4

    out = {}
    for name in ("physics", "survey2023"):
        cfg = preset(name)
        out[f"es1_{name}"] = run_es1(cfg, iterations=10, seed=3)
        out[f"es2_{name}"] = run_es2(cfg, iterations=20, seed=3)
        out[f"es3_{name}"] = run_es3(cfg, iterations=20, seed=3)
        out[f"es4_{name}"] = run_es4(cfg, iterations=2, seed=3)
    return out


def sumo_tables() -> dict[str, pd.DataFrame]:
    from vvlp_sumo.config import preset
    from vvlp_sumo.cosim.runner import SumoRun
    from vvlp_sumo.cosim.scenarios import resolve_scenario
    from vvlp_sumo.positioning import get_methods
    from vvlp_sumo.recorder import read_table

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, scenario, begin, duration in SUMO_CASES:
            for preset_name in ("physics", "survey2023"):
                run_dir = Path(tmp) / f"{name}_{preset_name}"
                with SumoRun(
                    resolve_scenario(scenario),
                    preset(preset_name),
                    get_methods("all"),
                    seed=5,
                    begin_s=begin,
                    duration_s=duration,
                    out_dir=run_dir,
                    measurements=True,
                ) as run:
                    run.run()
                for table in ("estimates", "links"):
                    out[f"{name}_{preset_name}_{table}"] = read_table(run_dir, table)
    return out


def all_tables() -> dict[str, pd.DataFrame]:
    return paper_tables() | sumo_tables()


def sort_rows(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in a canonical order (the recorder's part order is not part of the result)."""
    keys = [c for c in ("time_s", "ego", "target", "ego_face", "target_face", "method", "rx", "tx") if c in frame]
    if not keys:
        return frame.reset_index(drop=True)
    return frame.sort_values(keys, kind="stable").reset_index(drop=True)


def write_golden() -> None:
    GOLDEN.mkdir(exist_ok=True)
    for old in GOLDEN.glob("*.parquet"):
        old.unlink()
    for name, table in all_tables().items():
        sort_rows(table).to_parquet(GOLDEN / f"{name}.parquet", compression="zstd", compression_level=19, index=False)
        print(f"{name}: {len(table)} rows", file=sys.stderr)


def compare_golden() -> None:
    import numpy as np
    from test_regression import differences

    for name, table in all_tables().items():
        got, gold = sort_rows(table), pd.read_parquet(GOLDEN / f"{name}.parquet")
        for line in differences(got, gold):
            print(f"{name}: beyond the regression test's tolerance: {line}")
        if len(got) != len(gold) or list(got.columns) != list(gold.columns):
            print(f"{name}: rows {len(gold)} -> {len(got)}, columns {list(gold.columns) != list(got.columns)}")
            continue
        for col in gold.columns:
            a, b = got[col].to_numpy(), gold[col].to_numpy()
            if a.dtype.kind != "f":
                moved = int((pd.Series(a).astype(str) != pd.Series(b).astype(str)).sum())
                if moved:
                    print(f"{name}.{col}: {moved} of {len(a)} values differ")
                continue
            both = np.isfinite(a) & np.isfinite(b)
            rel = np.abs(a[both] - b[both]) / np.maximum(np.abs(b[both]), np.finfo(float).tiny)
            nan_moved = int((np.isnan(a) != np.isnan(b)).sum())
            if rel.size and rel.max() > 0 or nan_moved:
                print(
                    f"{name}.{col}: max relative change {rel.max(initial=0):.2g}, "
                    f"{int((rel > 1e-12).sum())} of {rel.size} above 1e-12, NaN pattern changes {nan_moved}"
                )


if __name__ == "__main__":
    compare_golden() if "--compare" in sys.argv[1:] else write_golden()
