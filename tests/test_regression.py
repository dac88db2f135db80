"""Same seed, same tables: ES1-ES4 under both presets and a short run of every shipped SUMO
scenario against the tables stored in tests/golden/ (written by tests/regression_tables.py).

A refactor must leave them unchanged, and they must hold on any machine that installs the
package: numba compiles the kernels for the host CPU (FMA contraction, vector width) and numpy
picks SIMD kernels per CPU, so the last bits of a float differ between machines, and an
ill-conditioned quantity amplifies them. What is compared how:

- exactly: the row set and order keys, every non-float column (names, reason codes, methods,
  ids, counts, flags) and the NaN pattern of every float column;
- floats within a per-value tolerance from a round-off model (:func:`tolerances`): the
  measurements that feed the estimators agree between builds to a relative ``DELTA``; an estimate
  moves by its sensitivity to them, at most its own bound times ``DELTA`` times the measurement's
  SNR (``SNR_MAX``); a bound sqrt(tr F^-1) moves by the Fisher matrix's condition number times
  ``DELTA``, the condition number taken as (bound / best bound of the same pair-instant)^2
  (the best direction of the worst-conditioned fixes is known to the other methods' bounds).

The constants were checked both ways: the golden tables (made with kernels for this project's
host CPU) against tables from kernels compiled for a generic x86-64 CPU (``NUMBA_CPU_NAME=generic``,
no FMA, no AVX) stay below a twentieth of every tolerance (largest ratios: links 2e-12 relative,
estimates 3e-9 of their bound, bounds 1.7e-10 of bound x condition), and a physics or
bookkeeping change moves an estimate by a share of its bound, not by a ten-millionth of it
(:func:`test_tolerances_pass_round_off_and_catch_a_change` checks the comparison itself).
A change meant to alter results regenerates the tables in its own commit and says why.
"""

import numpy as np
import pandas as pd
import pytest
from regression_tables import GOLDEN, all_tables, sort_rows
from table_checks import incomplete_ok_rows

from vvlp_sumo import schema

#: relative agreement of the estimators' inputs (bearings, ranges, stds) between two builds:
#: the links tables' largest relative difference host vs generic is 2e-12; 5x that
DELTA = 1e-11
#: a measurement's largest value over its std (a 60 m range known to 6 mm; bearings of 1 rad to
#: 1e-4 rad): an estimate's round-off relative to its bound is at most DELTA * SNR_MAX
SNR_MAX = 1e4
#: tolerance of an estimate column relative to the row's own bound
TAU_ESTIMATE = DELTA * SNR_MAX
#: tolerance of a bound relative to bound x condition number; the model's constant, measured
#: host vs generic, is 1.7e-10 (cancellation inside the running fixes' Jacobians adds to DELTA)
TAU_BOUND = 1e3 * DELTA
#: every other float (truth, distances, the paper tables' statistics, the links): relative
RTOL = 1e-9

ESTIMATE_COLUMNS = ("x_est_m", "y_est_m", "error_m", "max_error_m")
PAIR_INSTANT = ["time_s", "ego", "target", "ego_face", "target_face"]


def tolerances(frame: pd.DataFrame) -> dict[str, np.ndarray]:
    """Absolute tolerance of each float value of ``frame`` (the golden table), by column."""
    out = {c: RTOL * np.abs(frame[c].to_numpy(float)) for c in frame.columns if frame[c].dtype.kind == "f"}
    if "std_m" in frame:  # a paper table: a mean error near 0 is known to its spread, not to itself
        spread = np.abs(frame["std_m"].to_numpy(float))
        for col in (c for c in out if c.startswith("mean")):
            out[col] = np.fmax(out[col], RTOL * spread)
    if "sqrt_crlb_m" in frame and "ego" in frame:  # a SUMO run's estimates table
        bound = frame["sqrt_crlb_m"].to_numpy(float)
        best = frame.groupby(PAIR_INSTANT, observed=True)["sqrt_crlb_m"].transform("min").to_numpy(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            condition = np.where(best > 0, (bound / best) ** 2, np.inf)
        finite = np.isfinite(bound)
        out["sqrt_crlb_m"] = np.where(finite, np.maximum(TAU_BOUND * bound * condition, out["sqrt_crlb_m"]), 0.0)
        for col in ESTIMATE_COLUMNS:
            out[col] = np.where(finite, np.maximum(TAU_ESTIMATE * bound, out[col]), out[col])
    return out


def differences(got: pd.DataFrame, golden: pd.DataFrame) -> list[str]:
    """What differs beyond the tolerances (empty: equal), one line per column."""
    if len(got) != len(golden) or list(got.columns) != list(golden.columns):
        return [f"rows {len(golden)} -> {len(got)}, columns {list(golden.columns)} -> {list(got.columns)}"]
    lines = []
    tol = tolerances(golden)
    for col in golden.columns:
        a, b = got[col], golden[col]
        if col not in tol:
            moved = int((a.astype(str).to_numpy() != b.astype(str).to_numpy()).sum()) + int(a.dtype != b.dtype)
            if moved:
                lines.append(f"{col}: {moved} of {len(b)} values differ (compared exactly)")
            continue
        a, b = a.to_numpy(float), b.to_numpy(float)
        nan_moved = int((np.isnan(a) != np.isnan(b)).sum())
        inf_moved = int(((np.isinf(a) | np.isinf(b)) & (a != b)).sum())
        both = np.isfinite(a) & np.isfinite(b)
        over = both & (np.abs(a - b) > tol[col])
        if nan_moved or inf_moved or over.any():
            worst = np.max(np.abs(a - b)[over] / np.maximum(tol[col][over], np.finfo(float).tiny), initial=0.0)
            lines.append(
                f"{col}: {int(over.sum())} of {int(both.sum())} beyond tolerance (worst {worst:.3g}x), "
                f"NaN pattern changes {nan_moved}, infinities changed {inf_moved}"
            )
    return lines


@pytest.fixture(scope="module")
def tables():
    return all_tables()


def test_every_golden_table_is_produced(tables):
    assert sorted(tables) == sorted(p.stem for p in GOLDEN.glob("*.parquet"))


@pytest.mark.parametrize("name", sorted(p.stem for p in GOLDEN.glob("*.parquet")))
def test_table_equals_the_golden_one(tables, name):
    golden = pd.read_parquet(GOLDEN / f"{name}.parquet")
    got = sort_rows(tables[name])
    if name.endswith("_estimates"):  # the columns vvlp_sumo.schema defines (docs/schema.md)
        assert list(got.columns) == list(schema.ESTIMATES_COLUMNS + schema.CONTEXT_COLUMNS)
        assert incomplete_ok_rows(got) == {}
    if name.endswith("_links"):
        assert list(got.columns) == list(schema.LINKS_COLUMNS)
    assert differences(got, golden) == [], name


def test_tolerances_pass_round_off_and_catch_a_change():
    """The comparison itself: a table equals itself with every float nudged by 1e-3 of its
    tolerance, and differs when one estimate moves by 1e-4 of its bound, one reason code
    changes, or one NaN appears."""
    golden = pd.read_parquet(GOLDEN / "highway_survey2023_estimates.parquet")
    tol = tolerances(golden)
    nudged = golden.copy()
    for col, t in tol.items():
        nudged[col] = golden[col].to_numpy(float) + 1e-3 * t
    assert differences(nudged, golden) == []
    row = int(np.flatnonzero(np.isfinite(golden["x_est_m"]) & np.isfinite(golden["sqrt_crlb_m"]))[0])
    for col, change in (
        ("x_est_m", lambda f: f.loc[row, "x_est_m"] + 1e-4 * f.loc[row, "sqrt_crlb_m"]),
        ("reason", lambda f: f.loc[row, "reason"] + 1),
        ("sqrt_crlb_m", lambda f: np.nan),
    ):
        bad = golden.copy()
        bad.loc[row, col] = change(golden)
        assert differences(bad, golden), col
