"""Run a study (docs/studies.md): expand the study file into runs, skip the ones finished in an
earlier attempt (by content-derived run id), execute the rest on an executor, write each result
as it arrives and aggregate every finished run into one table per kind.

Study folder::

    study.toml                 the study file as run
    runs/<run_id>/meta.json    the run's parameters, status (complete / failed), error, times
    runs/<run_id>/*.parquet    its tables (summary, gap, bearing, map, road, cells, outages;
                               warnings and control where the study has them)
    runs/<run_id>/sumo.log     what SUMO printed during the run (its end), not shown on the terminal
    warm/<key>.state.xml.gz    SUMO's state at a warm-up's end, shared by the runs of one scenario,
                               demand, seed and begin (local executor)
    availability.parquet       every complete run's summary rows with the run's parameters
    availability_gap.parquet, availability_bearing.parquet, availability_map.parquet,
    availability_road.parquet, availability_cells.parquet,
    outages.parquet, warnings.parquet,
    control_summary.parquet    the same for the other tables
    runs.csv                   one line per run of the study: parameters, status, error, wall time

A run's folder is written under a temporary name and renamed into place, so a study killed at
any point keeps exactly the runs that finished.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import VvlpError
from ..recorder import concat_frames
from .executors import EXECUTORS, local_results, ray_results
from .run_tables import OPTIONAL_RUN_TABLES, RUN_TABLES
from .spec import RunSpec, Study, load_study

#: aggregated file of each per-run table
AGGREGATES = {
    "summary": "availability.parquet",
    "gap": "availability_gap.parquet",
    "bearing": "availability_bearing.parquet",
    "map": "availability_map.parquet",
    "road": "availability_road.parquet",
    "cells": "availability_cells.parquet",
    "outages": "outages.parquet",
    "warnings": "warnings.parquet",
    "control": "control_summary.parquet",
}


def run_dir(out: Path, run_id: str) -> Path:
    return out / "runs" / run_id


def read_meta(out: Path, run_id: str) -> dict | None:
    try:
        return json.loads((run_dir(out, run_id) / "meta.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def is_done(out: Path, run_id: str) -> bool:
    meta = read_meta(out, run_id)
    return meta is not None and meta.get("status") == "complete"


def write_result(out: Path, spec: RunSpec, result: dict) -> None:
    """One run's result into runs/<run_id>/ atomically (a temporary folder renamed into place)."""
    final = run_dir(out, result["run_id"])
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name, table in result["tables"].items():
        table.to_parquet(tmp / f"{name}.parquet", index=False)
    if result.get("log"):
        (tmp / "sumo.log").write_text(result["log"])
    meta = {
        "run_id": result["run_id"],
        "status": result["status"],
        "error": result["error"],
        "wall_s": result.get("wall_s"),
        "cpu_s": result.get("cpu_s"),
        "sim_s": result.get("sim_s"),
        "vehicle_s": result.get("vehicle_s"),
        "warm_state": result.get("warm_state"),
        "warmed": result.get("warmed"),
        "node": result.get("node"),  # the Ray node that ran it (None: a local process)
        "runs_before_in_process": result.get("runs_before_in_process"),  # 0: a process of its own
        "finished_unix_s": time.time(),
        "spec": {f.name: getattr(spec, f.name) for f in fields(spec)},  # (its fields, not its cached id)
        "columns": spec.columns(),
    }
    if result.get("traceback"):
        meta["traceback"] = result["traceback"]
    (tmp / "meta.json").write_text(json.dumps(meta, indent=1, default=str))
    if final.exists():  # an earlier failed attempt
        shutil.rmtree(final)
    os.replace(tmp, final)


def run_study(
    study_file: str | Path,
    out_dir: str | Path,
    executor: str = "local",
    processes: int | None = None,
    address: str | None = None,
    quiet: bool = False,
) -> tuple[Study, list[dict]]:
    """Execute the study's missing runs and aggregate; returns the study and the results of this
    call's runs (failed ones included: status, error)."""
    if executor not in EXECUTORS:
        raise VvlpError(f"--executor {executor}: expected one of {', '.join(EXECUTORS)}")
    processes = processes or os.cpu_count() or 1
    if processes < 1:
        raise VvlpError(f"--processes {processes}: expected at least 1")
    study = load_study(study_file)
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    shutil.copyfile(study.path, out / "study.toml")
    todo = [s for s in study.runs if not is_done(out, s.run_id)]
    n_done = len(study.runs) - len(todo)
    log = (lambda *a: None) if quiet else (lambda msg: print(msg, file=sys.stderr))
    log(f"{study.name}: {len(study.runs)} runs, {n_done} finished before, {len(todo)} to run ({executor})")
    by_id = {s.run_id: s for s in todo}
    results = []
    if todo:
        from tqdm import tqdm

        if executor == "local":
            scratch = out / "scratch"
            scratch.mkdir(exist_ok=True)
            # warm-up states shared by the runs (kept: a rerun of the study reuses them)
            stream = local_results(todo, min(processes, len(todo)), str(scratch), warm_dir=str(out / "warm"))
        else:
            stream = ray_results(todo, processes, address)
        with tqdm(total=len(todo), unit="run", desc=study.name, disable=quiet) as bar:
            for result in stream:
                write_result(out, by_id[result["run_id"]], result)
                results.append(result)
                if result["status"] != "complete":
                    bar.write(f"run {result['run_id']} failed: {result['error']}", file=sys.stderr)
                bar.update()
        shutil.rmtree(out / "scratch", ignore_errors=True)
    aggregate(out, study)
    return study, results


#: Run tables of many rows (a run's outage spells: ~1.2 million in 300 s of MoST): their runs'
#: parameters are categories (one code per row, not a value), their categorical columns stay
#: categorical when the runs' categories differ; a 12-run hour's outages took 2.7 GB as values.
MANY_ROWS = ("outages",)


def _missing(value) -> bool:
    """A parameter with no value (None, or NaN: a demand not scaled)."""
    return value is None or (isinstance(value, float) and math.isnan(value))


def _run_columns(spec: RunSpec) -> dict:
    return {"run_id": spec.run_id, **spec.columns(), **{f"axis.{k}": v for k, v in spec.axes.items()}}


def aggregate(out: Path, study: Study) -> dict[str, pd.DataFrame]:
    """Every complete run's tables with its parameters, in the study's run order, written to the
    study folder (:data:`AGGREGATES`, runs.csv); returns them by table name."""
    frames: dict[str, list[pd.DataFrame]] = {name: [] for name in RUN_TABLES}
    rows = []
    # each parameter's values over the study, in run order (the categories of MANY_ROWS tables)
    params: dict[str, list] = {}
    for spec in study.runs:
        for key, value in _run_columns(spec).items():
            seen = params.setdefault(key, [])
            if not _missing(value) and value not in seen:
                seen.append(value)
    for spec in study.runs:
        run_id = spec.run_id
        meta = read_meta(out, run_id) or {"status": "missing", "error": None}
        cols = _run_columns(spec)
        rows.append(cols | {k: meta.get(k) for k in ("status", "error", "wall_s", "cpu_s", "sim_s", "vehicle_s")})
        if meta.get("status") != "complete":
            continue
        for name in RUN_TABLES:
            path = run_dir(out, run_id) / f"{name}.parquet"
            if name in OPTIONAL_RUN_TABLES and not path.is_file():
                continue
            table = pd.read_parquet(path)
            for key, value in reversed(list(cols.items())):
                if key in table.columns:  # a table's own weather / daylight (a schedule) wins
                    continue
                if name in MANY_ROWS and params[key]:  # (a parameter None in every run: a value)
                    code = -1 if _missing(value) else params[key].index(value)
                    value = pd.Categorical.from_codes(np.full(len(table), code), categories=params[key])
                table.insert(0, key, value)
            frames[name].append(table)
    tables = {}
    for name, parts in frames.items():
        if name in OPTIONAL_RUN_TABLES and not parts:  # (a study without them)
            (out / AGGREGATES[name]).unlink(missing_ok=True)
            continue
        if name in MANY_ROWS:
            table = concat_frames(parts) if parts else pd.DataFrame()  # (categoricals kept)
        else:
            table = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
        _write_atomic(table, out / AGGREGATES[name])
        tables[name] = table
    runs = pd.DataFrame(rows)
    tmp = out / ".runs.csv.tmp"
    runs.to_csv(tmp, index=False)
    os.replace(tmp, out / "runs.csv")
    tables["runs"] = runs
    return tables


def _write_atomic(table: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    table.to_parquet(tmp, index=False)
    os.replace(tmp, path)
