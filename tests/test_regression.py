"""Same seed, same tables: ES1-ES4 under both presets and a short run of every shipped SUMO
scenario against the tables stored in tests/golden/ (written by tests/regression_tables.py).

A refactor must leave them unchanged. Floats are compared to 1e-9 relative (round-off from
a reordered sum or another numpy build may move the last bits; a change of physics or
bookkeeping moves far more), NaN positions, reason codes, names and row counts exactly. A change
meant to alter results regenerates the tables in the same commit and says why.
"""

import pandas as pd
import pytest
from regression_tables import GOLDEN, all_tables, sort_rows

from vvlp_sumo import schema


@pytest.fixture(scope="module")
def tables():
    return all_tables()


def test_every_golden_table_is_produced(tables):
    assert sorted(tables) == sorted(p.stem for p in GOLDEN.glob("*.parquet"))


@pytest.mark.parametrize("name", sorted(p.stem for p in GOLDEN.glob("*.parquet")))
def test_table_equals_the_golden_one(tables, name):
    golden = pd.read_parquet(GOLDEN / f"{name}.parquet")
    got = sort_rows(tables[name])
    assert list(got.columns) == list(golden.columns), name
    if name.endswith("_estimates"):  # the columns vvlp_sumo.schema defines (docs/schema.md)
        assert list(got.columns) == list(schema.ESTIMATES_COLUMNS + schema.CONTEXT_COLUMNS)
    if name.endswith("_links"):
        assert list(got.columns) == list(schema.LINKS_COLUMNS)
    pd.testing.assert_frame_equal(got, golden, check_exact=False, rtol=1e-9, atol=0.0, check_dtype=True)
