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


def test_truncate_at_an_instant_keeps_all_of_its_rows(tmp_path):
    """A resume cuts at the last instant every table has: that instant's rows (several pairs per
    instant) stay, whichever part they are in and whatever the round-off of the time given
    (0.1 + 0.04 is 0.14000000000000001), and every row after it goes."""
    rec = Recorder(tmp_path, {}, chunk_rows=7)
    times = np.repeat(np.round(0.01 * np.arange(20), 10), 3)  # 3 rows per instant, parts of 7 rows
    for t in np.unique(times):
        rec.add("estimates", pd.DataFrame({"time_s": times[times == t], "ego": ["a", "b", "c"]}))
    rec.flush()
    again = Recorder.reopen(tmp_path)
    again.truncate_after("estimates", 0.1 + 0.04)
    table = read_table(tmp_path, "estimates")
    assert len(table) == 3 * 15 and again.rows["estimates"] == 45
    np.testing.assert_array_equal(table.time_s, times[: 3 * 15])
    again.truncate_after("estimates", 0.14 - 1e-3)  # between instants: 0.14 goes
    assert len(read_table(tmp_path, "estimates")) == 3 * 14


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


def test_read_run_returns_manifest_config_and_tables(tmp_path):
    from vvlp_sumo.config import preset
    from vvlp_sumo.recorder import read_run

    cfg = preset("survey2023").replace({"weather.condition": "fog"})
    rec = Recorder(tmp_path, {"seed": 3, "config": cfg.to_dict()}, chunk_rows=10)
    rec.add("estimates", frame(0.0, 25, ["a", "b"]))
    rec.close("complete")
    run = read_run(tmp_path)
    assert run.manifest["seed"] == 3 and run.manifest["status"] == "complete"
    assert run.config == cfg
    assert len(run.table("estimates")) == 25 and list(run.table("estimates", ["time_s"]).columns) == ["time_s"]
    assert run.table("links").empty


@pytest.mark.parametrize(
    "content,needle",
    [
        (None, "no manifest.json"),
        (b"\xff\xfe garbage", "unreadable manifest"),
        (b"[1, 2]", "expected a JSON object"),
        (b'{"schema_version": 99, "config": {}}', "schema_version 99"),
        (b"{}", "schema_version None"),
        (b'{"schema_version": 1, "config": {"weather": {"condition": "snow"}}}', "snow"),
    ],
)
def test_read_run_errors_name_the_problem(tmp_path, content, needle):
    from vvlp_sumo.recorder import read_run

    if content is not None:
        (tmp_path / "manifest.json").write_bytes(content)
    with pytest.raises(VvlpError, match=needle) as info:
        read_run(tmp_path)
    assert "\n" not in str(info.value)


def test_docs_schema_lists_exactly_the_columns_of_the_code():
    """docs/schema.md and vvlp_sumo.schema stay in step: every column the code writes is
    documented in its table's section, and nothing else is."""
    from pathlib import Path

    from vvlp_sumo import schema

    text = (Path(__file__).resolve().parents[1] / "docs" / "schema.md").read_text()

    def documented(section):
        body = text.split(f"## {section}", 1)[1].split("\n## ", 1)[0]
        names = []
        for line in body.splitlines():
            if line.startswith("| ") and not line.startswith("| column") and not line.startswith("|---"):
                names += [n.strip().strip("`") for n in line.split("|")[1].split(",")]
        return names

    est = documented("estimates")
    n = len(schema.ESTIMATES_COLUMNS)
    assert est[:n] == list(schema.ESTIMATES_COLUMNS)
    assert sorted(est[n:]) == sorted(schema.CONTEXT_COLUMNS)
    assert documented("links") == list(schema.LINKS_COLUMNS)


@pytest.mark.parametrize(
    "categories",
    [(["a", "b"], ["a", "b", "c"], ["a", "b"]), (["a", "b"], ["b", "a"], ["c"])],
    ids=["growing (a registry's)", "unrelated"],
)
def test_concatenated_parts_keep_every_name(categories):
    """concat_frames of parts whose vehicle categories grow (a prefix of the longest: codes kept)
    or differ (pandas' union): the same names row for row as concatenating strings, and a
    categorical result."""
    rng = np.random.default_rng(0)
    frames = []
    for cats in categories:
        codes = rng.integers(0, len(cats), 5)
        frames.append(pd.DataFrame({"ego": pd.Categorical.from_codes(codes, categories=cats), "x": rng.random(5)}))
    joined = concat_frames(frames)
    assert isinstance(joined["ego"].dtype, pd.CategoricalDtype)
    expected = pd.concat([f.astype({"ego": str}) for f in frames], ignore_index=True)
    assert joined["ego"].astype(str).tolist() == expected["ego"].tolist()
    np.testing.assert_array_equal(joined["x"], expected["x"])


def test_each_registry_list_gets_its_own_vehicle_dtype():
    """One dtype object per length of a run's (growing) registry list; another run's list of
    the same length, even one allocated where a freed list stood, gets its own names."""
    from vvlp_sumo.schema import vehicle_dtype

    ids = ["a", "b"]
    first = vehicle_dtype(ids)
    assert vehicle_dtype(ids) is first
    ids.append("c")
    assert list(vehicle_dtype(ids).categories) == ["a", "b", "c"]
    del ids, first
    for _ in range(20):  # new lists of the same length, likely at a freed one's address
        other = ["p", "q"]
        assert list(vehicle_dtype(other).categories) == ["p", "q"]
        del other
