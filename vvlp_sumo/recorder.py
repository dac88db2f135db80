"""Chunked, atomic output of a run: parquet parts plus a JSON manifest (schema: docs/schema.md).

Each table is a folder of parts ``part-00000.parquet``, ... Every part is written to a temporary
name and renamed into place, so a killed run leaves only complete parts; the manifest says
``"status": "running"`` until the run ends (``complete``), is interrupted (``interrupted``) or
fails (``failed``), and lists the parts written.

An unfinished run can be reopened (:meth:`Recorder.reopen`): its finished parts stay, rows of a
table after a given time are cut from its last parts (atomically), and new parts follow.
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from pandas.api.types import union_categoricals

from .config import Config
from .errors import VvlpError
from .schema import SCHEMA_VERSION, Block


def _manifest_status(out: Path) -> str | None:
    """The status a run folder's manifest records (None if unreadable)."""
    try:
        manifest = json.loads((out / "manifest.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return manifest.get("status") if isinstance(manifest, dict) else None


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class Recorder:
    def __init__(self, out_dir: str | Path, manifest: dict, chunk_rows: int = 200_000, overwrite: bool = False):
        self.out = Path(out_dir)
        if self.out.exists() and not self.out.is_dir():
            raise VvlpError(f"--out {self.out}: is a file; expected a folder for the run")
        if (self.out / "manifest.json").exists():
            if not overwrite and _manifest_status(self.out) != "failed":  # a failed start may be retried
                raise VvlpError(
                    f"{self.out}: already holds a run (manifest.json); choose another --out "
                    f"or pass --overwrite to replace it"
                )
            for old in self.out.glob("*/part-*.parquet"):
                old.unlink()
        elif self.out.is_dir() and any(self.out.iterdir()):
            raise VvlpError(
                f"--out {self.out}: a folder with other files that is not a vvlp-sumo run; choose a new or empty one"
            )
        self.out.mkdir(parents=True, exist_ok=True)
        self.chunk_rows = chunk_rows
        self.buffers: dict[str, list[Block]] = {}
        self.parts: dict[str, list[str]] = {}
        self.rows: dict[str, int] = {}
        self._buffered: dict[str, int] = {}  # rows in each table's buffer
        self.manifest = {
            "schema_version": SCHEMA_VERSION,
            "status": "running",
            "started_unix_s": time.time(),
            "python": platform.python_version(),
            "chunk_rows": chunk_rows,
            **manifest,
        }
        self._write_manifest()

    @classmethod
    def reopen(cls, out_dir: str | Path) -> "Recorder":
        """An unfinished run's recorder, to continue it (parts found on disk are the truth: the
        manifest may lag the last part by one write)."""
        out = Path(out_dir)
        path = out / "manifest.json"
        try:
            manifest = json.loads(path.read_text())
        except FileNotFoundError:
            raise VvlpError(f"{path}: no run to resume here (no manifest.json)") from None
        except (OSError, json.JSONDecodeError) as exc:
            raise VvlpError(f"{path}: unreadable manifest ({exc})") from None
        if manifest.get("status") == "complete":
            raise VvlpError(f"{out}: the run is complete; nothing to resume")
        self = cls.__new__(cls)
        self.out, self.manifest = out, manifest
        self.chunk_rows = int(manifest.get("chunk_rows", 200_000))
        self.buffers, self.parts, self.rows, self._buffered = {}, {}, {}, {}
        for folder in sorted(p for p in out.iterdir() if p.is_dir() and any(p.glob("part-*.parquet"))):
            for tmp in folder.glob("*.tmp"):  # a part that was being written when the run died
                tmp.unlink()
            parts = sorted(folder.glob("part-*.parquet"))
            self.parts[folder.name] = [str(p.relative_to(out)) for p in parts]
            self.rows[folder.name] = sum(_part_rows(p) for p in parts)
        manifest.setdefault("resumed_unix_s", []).append(time.time())
        manifest["status"] = "running"
        self._write_manifest()
        return self

    def last_time_s(self, table: str) -> float | None:
        """Largest ``time_s`` in a table's parts (None if it has none)."""
        parts = self.parts.get(table, [])
        if not parts:
            return None
        return float(pq.read_table(self.out / parts[-1], columns=["time_s"]).column("time_s").to_numpy().max())

    def truncate_after(self, table: str, time_s: float) -> None:
        """Drop a table's rows with ``time_s`` later than ``time_s`` (rewriting or removing its
        last parts atomically)."""
        parts = self.parts.get(table, [])
        while parts:
            path = self.out / parts[-1]
            frame = pd.read_parquet(path)
            keep = frame[frame["time_s"] <= time_s + 1e-9]
            if len(keep) == len(frame):
                break
            self.rows[table] -= len(frame) - len(keep)
            if keep.empty:
                path.unlink()
                parts.pop()
                continue
            tmp = path.with_name(path.name + ".tmp")
            write_part(keep, tmp)
            os.replace(tmp, path)
            break
        self._write_manifest()

    def add(self, table: str, rows: Block | pd.DataFrame | None) -> None:
        """A table's rows (a :class:`~vvlp_sumo.schema.Block`, or a DataFrame); written as a
        part once ``chunk_rows`` are buffered."""
        if rows is None:
            return
        block = rows if isinstance(rows, Block) else Block(rows)
        n = block.n_rows
        if n == 0:
            return
        self.buffers.setdefault(table, []).append(block)
        self.rows[table] = self.rows.get(table, 0) + n
        self._buffered[table] = self._buffered.get(table, 0) + n
        if self._buffered[table] >= self.chunk_rows:
            self.flush(table)

    def flush(self, table: str | None = None) -> None:
        for name in [table] if table else list(self.buffers):
            blocks = self.buffers.pop(name, [])
            self._buffered.pop(name, None)
            if not blocks:
                continue
            folder = self.out / name
            folder.mkdir(exist_ok=True)
            part = folder / f"part-{len(self.parts.get(name, [])):05d}.parquet"
            tmp = part.with_name(part.name + ".tmp")
            write_part(concat_blocks(blocks).frame(), tmp)
            os.replace(tmp, part)
            self.parts.setdefault(name, []).append(str(part.relative_to(self.out)))
        self._write_manifest()

    def close(self, status: str, **extra) -> None:
        self.flush()
        self.manifest.update(status=status, finished_unix_s=time.time(), **extra)
        self._write_manifest()

    def _write_manifest(self) -> None:
        self.manifest.update(parts=self.parts, rows=self.rows)
        _atomic_write_text(self.out / "manifest.json", json.dumps(self.manifest, indent=2, default=str))


def write_part(frame: pd.DataFrame, path: Path) -> None:
    """One parquet part: dictionary encoding for the string (categorical) columns only, column
    statistics for ``time_s`` only. pyarrow's defaults try a dictionary for every float column
    and keep statistics of all: 2.3x the time for a part of 246 000 estimates rows (0.36 s
    against 0.16 s, the same size within 1 %)."""
    cats = [c for c in frame.columns if isinstance(frame[c].dtype, pd.CategoricalDtype)]
    stats = ["time_s"] if "time_s" in frame.columns else False
    frame.to_parquet(path, index=False, use_dictionary=cats or False, write_statistics=stats)


def _part_rows(path: Path) -> int:
    try:
        return pq.ParquetFile(path).metadata.num_rows
    except Exception as exc:  # ArrowInvalid / OSError for a damaged file
        raise VvlpError(f"{path}: unreadable part ({type(exc).__name__}); remove it to resume") from None


def concat_frames(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """Row-wise concatenation that keeps categorical (dictionary-encoded string) columns
    categorical over the union of their categories (pd.concat would fall back to objects)."""
    if len(frames) == 1:
        return frames[0].reset_index(drop=True)
    return concat_blocks([Block(f) for f in frames]).frame()


def concat_blocks(blocks: list[Block]) -> Block:
    """Row-wise concatenation of blocks with the same columns: numeric columns as one numpy
    array, categorical ones over the union of their categories."""
    if len(blocks) == 1:
        return blocks[0]
    return Block({c: _concat_column([b[c] for b in blocks]) for c in blocks[0]})


def _concat_column(parts: list):
    if all(isinstance(p.dtype, pd.CategoricalDtype) for p in parts):
        return _concat_categoricals(parts)
    if all(isinstance(p.dtype, np.dtype) for p in parts) and len({p.dtype for p in parts}) == 1:
        return np.concatenate([np.asarray(p) for p in parts])  # (numeric and bool columns: no index work)
    return pd.concat([pd.Series(p) for p in parts], ignore_index=True)


def categorical_codes(part) -> np.ndarray:
    """The codes of a categorical Series or Categorical."""
    return np.asarray(part.cat.codes if isinstance(part, pd.Series) else part.codes)


def _concat_categoricals(parts: list) -> pd.Categorical:
    """The parts (Series or Categoricals) as one categorical over the union of their
    categories. A run's vehicle categories only grow (the registry appends): where every part's
    categories begin the longest one's, the codes stand as they are; else pandas' union."""
    dtypes = {id(p.dtype): p.dtype for p in parts}  # (frames of a run share their dtype objects)
    longest = max((d.categories for d in dtypes.values()), key=len)
    if all(longest[: len(d.categories)].equals(d.categories) for d in dtypes.values()):
        codes = np.concatenate([categorical_codes(p) for p in parts])
        return pd.Categorical.from_codes(codes, dtype=pd.CategoricalDtype(longest, ordered=parts[0].dtype.ordered))
    return union_categoricals([pd.Series(p) if isinstance(p, pd.Categorical) else p for p in parts])


def read_table(out_dir: str | Path, table: str, columns: list[str] | None = None) -> pd.DataFrame:
    """All finished parts of a table (also of an interrupted run; empty if it has none),
    optionally only some columns. String columns (vehicle ids, faces, method, lanes) come back
    as pandas categoricals."""
    parts = sorted((Path(out_dir) / table).glob("part-*.parquet"))
    if not parts:
        return pd.DataFrame()
    return concat_frames([pd.read_parquet(p, columns=columns) for p in parts])


@dataclass(frozen=True)
class RunData:
    """A run folder as written by :class:`Recorder` (read with :func:`read_run`)."""

    path: Path
    manifest: dict
    config: Config

    def table(self, name: str, columns: list[str] | None = None) -> pd.DataFrame:
        """Table ``name`` (:func:`read_table`)."""
        return read_table(self.path, name, columns)


def read_run(out_dir: str | Path) -> RunData:
    """A run folder's manifest, its resolved configuration and its tables (lazily, by name).

    One-line errors for a folder without a manifest, an unreadable or malformed manifest and an
    unknown ``schema_version`` (a run written by another vvlp-sumo version)."""
    from .config import preset

    out = Path(out_dir)
    path = out / "manifest.json"
    if not path.is_file():
        raise VvlpError(f"{out}: not a vvlp-sumo run folder (no manifest.json)")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise VvlpError(f"{path}: unreadable manifest ({exc})") from None
    if not isinstance(manifest, dict):
        raise VvlpError(f"{path}: expected a JSON object, found {type(manifest).__name__}")
    version = manifest.get("schema_version")
    if version != SCHEMA_VERSION:
        raise VvlpError(
            f"{path}: schema_version {version!r}; this vvlp-sumo reads {SCHEMA_VERSION} "
            f"(written by another version: re-run it, or use that version)"
        )
    conf = dict(manifest.get("config") or {})
    try:
        config = preset(conf.pop("preset", "physics")).replace(conf, origin=str(path))
    except (VvlpError, AttributeError, TypeError) as exc:
        raise VvlpError(f"{path}: config: {exc}") from None
    return RunData(out, manifest, config)
