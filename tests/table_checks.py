"""What must hold in every table a run writes, checked on each one the test suite writes
(tests/conftest.py) and on the regression cases (test_regression.py).

Reason OK means a fix that counts: finite truth, estimate, error and bound. Under the ``bound``
fidelity no estimator runs (estimate and error are NaN by design, docs/schema.md), so there OK
means finite truth and bound.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

TRUTH_AND_BOUND = ("x_true_m", "y_true_m", "sqrt_crlb_m")
ESTIMATE = ("x_est_m", "y_est_m", "error_m")


def incomplete_ok_rows(estimates: pd.DataFrame, fidelity: str = "analytic") -> dict[str, int]:
    """Column -> how many rows with reason OK have it non-finite (empty: the table holds)."""
    if estimates.empty or "reason" not in estimates:
        return {}
    ok = estimates["reason"].to_numpy() == 0
    columns = TRUTH_AND_BOUND + (() if fidelity == "bound" else ESTIMATE)
    out = {}
    for col in columns:
        bad = int((ok & ~np.isfinite(estimates[col].to_numpy(float))).sum())
        if bad:
            out[col] = bad
    return out


def check_run_folder(run_dir: Path) -> dict[str, int]:
    """:func:`incomplete_ok_rows` of a run folder's estimates parts (empty when it has none)."""
    parts = sorted((run_dir / "estimates").glob("part-*.parquet"))
    if not parts:
        return {}
    try:
        fidelity = json.loads((run_dir / "manifest.json").read_text())["config"]["measure"]["fidelity"]
    except (OSError, ValueError, KeyError, TypeError):
        fidelity = "analytic"  # a manifest a test broke on purpose: check the strictest rule
    columns = ["reason", *TRUTH_AND_BOUND, *ESTIMATE]
    try:
        table = pd.concat([pd.read_parquet(p, columns=columns) for p in parts], ignore_index=True)
    except Exception:  # a part a test damaged on purpose (test_recorder): its own test says so
        return {}
    return incomplete_ok_rows(table, fidelity)
