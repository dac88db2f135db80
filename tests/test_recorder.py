"""Chunked atomic output: parts, manifest, reopening an unfinished run (no SUMO needed)."""

import json

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.errors import VvlpError
from vvlp_sumo.recorder import Recorder, concat_frames, read_table


def frame(t0, n, ids):
    return pd.DataFrame(
        {"time_s": t0 + 0.01 * np.arange(n), "ego": pd.Categorical.from_codes(np.arange(n) % len(ids), categories=ids)}
    )


def test_reopen_cuts_rows_after_a_time_and_continues_numbering(tmp_path):
    rec = Recorder(tmp_path, {"seed": 1}, chunk_rows=10)
    for k in range(3):  # three parts of 10 rows: t = 0.0 .. 0.29
        rec.add("estimates", frame(0.1 * k, 10, ["a", "b"]))
    (tmp_path / "estimates" / "part-00003.parquet.tmp").write_bytes(b"half a part")  # died mid-write
    again = Recorder.reopen(tmp_path)
    assert again.rows["estimates"] == 30 and again.last_time_s("estimates") == pytest.approx(0.29)
    again.truncate_after("estimates", 0.145)  # keeps 0.00 .. 0.14: part 0 and half of part 1
    assert again.rows["estimates"] == 15
    assert sorted(p.name for p in (tmp_path / "estimates").iterdir()) == ["part-00000.parquet", "part-00001.parquet"]
    again.add("estimates", frame(0.15, 10, ["c"]))
    again.close("complete")
    table = read_table(tmp_path, "estimates")
    np.testing.assert_allclose(table.time_s, 0.01 * np.arange(25))
    assert isinstance(table.ego.dtype, pd.CategoricalDtype) and set(table.ego) == {"a", "b", "c"}
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["rows"]["estimates"] == 25
    assert len(manifest["resumed_unix_s"]) == 1 and manifest["seed"] == 1


def test_reopen_refuses_complete_or_missing_runs(tmp_path):
    with pytest.raises(VvlpError, match="no manifest.json"):
        Recorder.reopen(tmp_path)
    rec = Recorder(tmp_path, {})
    rec.close("complete")
    with pytest.raises(VvlpError, match="complete"):
        Recorder.reopen(tmp_path)


def test_concat_keeps_categories_over_their_union():
    out = concat_frames([frame(0.0, 3, ["a", "b"]), frame(1.0, 2, ["c"])])
    assert list(out.ego) == ["a", "b", "a", "c", "c"]
    assert isinstance(out.ego.dtype, pd.CategoricalDtype)
