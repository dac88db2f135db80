"""Chunked, atomic output of a run: parquet parts plus a JSON manifest (schema: docs/schema.md).

Each table is a folder of parts ``part-00000.parquet``, ... Every part is written to a temporary
name and renamed into place, so a killed run leaves only complete parts; the manifest says
``"status": "running"`` until the run ends (``complete``), is interrupted (``interrupted``) or
fails (``failed``), and lists the parts written.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import pandas as pd

from .errors import VvlpError

SCHEMA_VERSION = 1


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class Recorder:
    def __init__(self, out_dir: str | Path, manifest: dict, chunk_rows: int = 200_000,
                 overwrite: bool = False):
        self.out = Path(out_dir)
        if (self.out / "manifest.json").exists():
            if not overwrite:
                raise VvlpError(f"{self.out}: already holds a run (manifest.json); choose another --out "
                                f"or pass --overwrite to replace it")
            for old in self.out.glob("*/part-*.parquet"):
                old.unlink()
        self.out.mkdir(parents=True, exist_ok=True)
        self.chunk_rows = chunk_rows
        self.buffers: dict[str, list[pd.DataFrame]] = {}
        self.parts: dict[str, list[str]] = {}
        self.rows: dict[str, int] = {}
        self.manifest = {"schema_version": SCHEMA_VERSION, "status": "running",
                         "started_unix_s": time.time(), "python": platform.python_version(), **manifest}
        self._write_manifest()

    def add(self, table: str, frame: pd.DataFrame | None) -> None:
        if frame is None or frame.empty:
            return
        self.buffers.setdefault(table, []).append(frame)
        self.rows[table] = self.rows.get(table, 0) + len(frame)
        if sum(len(f) for f in self.buffers[table]) >= self.chunk_rows:
            self.flush(table)

    def flush(self, table: str | None = None) -> None:
        for name in [table] if table else list(self.buffers):
            frames = self.buffers.pop(name, [])
            if not frames:
                continue
            folder = self.out / name
            folder.mkdir(exist_ok=True)
            part = folder / f"part-{len(self.parts.get(name, [])):05d}.parquet"
            tmp = part.with_name(part.name + ".tmp")
            pd.concat(frames, ignore_index=True).to_parquet(tmp, index=False)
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


def read_table(out_dir: str | Path, table: str) -> pd.DataFrame:
    """All finished parts of a table (also of an interrupted run)."""
    parts = sorted((Path(out_dir) / table).glob("part-*.parquet"))
    if not parts:
        return pd.DataFrame()
    return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)
