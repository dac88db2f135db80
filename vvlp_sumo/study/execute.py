"""One study run, as a worker process executes it: SUMO with VLP and ``--availability`` in a
scratch folder, then the availability tables the study keeps (:func:`run_tables`).

:func:`execute_run` never raises for a run's own failure (a scenario SUMO rejects, a bad
vehicle parameter): it returns the error, so one bad run neither stops nor corrupts the others.
libsumo holds one simulation per process: executors give every run a fresh process.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np
import pandas as pd

from ..cosim.sumo_output import redirected
from ..errors import VvlpError
from . import availability as av
from .spec import RunSpec

#: Bins of the availability map over the target's centre relative to the ego's [m] (x right,
#: y ahead): every relation at the receivers' default range of 50 m (a leader's centre lies up
#: to the range plus half the two lengths away: ~60 m behind a bus, 60.3 m measured on MoST),
#: in 5 m cells.
MAP_DX_BINS_M = tuple(range(-70, 71, 5))
MAP_DY_BINS_M = tuple(range(-70, 71, 5))
RUN_TABLES = ("summary", "gap", "bearing", "map", "road", "cells", "outages", "warnings", "control")
#: the run tables only some studies have (``study.warnings``; ``study.control``: the per-car
#: metrics of a controlled run, docs/control.md)
OPTIONAL_RUN_TABLES = ("warnings", "control")


def run_tables(av_table: pd.DataFrame, sample_s: float) -> dict[str, pd.DataFrame]:
    """The per-run tables of a study (docs/studies.md): fleet shares per relation and method,
    shares versus gap, relative bearing and relative position, per road class and per map cell,
    and the cm-level outages."""
    binned = av_table.assign(
        dx_lo_m=_bin_lo(av_table["dx_m"], MAP_DX_BINS_M), dy_lo_m=_bin_lo(av_table["dy_m"], MAP_DY_BINS_M)
    ).dropna(subset=["dx_lo_m", "dy_lo_m"])
    return {
        "summary": av.fleet_summary(av_table, conditions=True),
        "gap": av.versus(av_table, "gap_m", av.GAP_BINS_M),
        "bearing": av.versus(av_table, "bearing_deg", av.BEARING_BINS_DEG),
        "map": av.shares(binned, ["relation", "method", "dx_lo_m", "dy_lo_m"]),
        "road": av.per_road_class(av_table),
        "cells": av.per_cell(av_table),
        "outages": av.outages(av_table, sample_s),
    }


def run_tables_by_method(relations, estimates, methods: list[str], sample_s: float) -> dict[str, pd.DataFrame]:
    """:func:`run_tables` of the run's availability, built and counted one method at a time
    (:func:`.availability.availability_by_method`: a long city run's whole table would not fit
    a worker's memory) and merged into the rows and order of the whole table's."""
    parts = [run_tables(t, sample_s) for t in av.availability_by_method(relations, estimates, methods)]
    if not parts:
        return run_tables(av.availability_table(relations, estimates, methods), sample_s)
    return {name: _in_key_order(pd.concat([p[name] for p in parts], ignore_index=True), name) for name in parts[0]}


def _in_key_order(table: pd.DataFrame, name: str) -> pd.DataFrame:
    """A run table's rows in the order of its keys (the group columns of the shares, categories
    in their order and values ascending; outages by pair, relation, method and begin)."""
    if name == "outages":
        by = ["ego", "target", "relation", "method", "begin_s"]
    else:
        by = list(table.columns[: table.columns.get_loc("n")])
    keys = [table[c].cat.codes.to_numpy() if hasattr(table[c], "cat") else table[c].to_numpy() for c in by]
    return table.iloc[np.lexsort(keys[::-1])].reset_index(drop=True)


def _bin_lo(values: pd.Series, edges) -> np.ndarray:
    """Lower edge of each value's bin [lo, hi) over ``edges`` (NaN outside)."""
    edges = np.asarray(edges, float)
    i = np.searchsorted(edges, values.to_numpy(float), side="right") - 1
    return np.where((i >= 0) & (i < edges.size - 1), edges[np.clip(i, 0, edges.size - 1)], np.nan)


#: Most of a run's SUMO log a study keeps [bytes]: its end (a city's teleport warnings can run to
#: megabytes; the last ones and SUMO's closing statistics are what one reads)
LOG_TAIL_BYTES = 1 << 20


@contextlib.contextmanager
def _output_to(path: Path):
    """Send what this process writes to file descriptors 1 and 2 (SUMO's C++ core writes there,
    past sys.stdout) to ``path`` while inside: a worker's terminal shows nothing of its run."""
    with open(path, "wb") as log, redirected((1, 2), log):
        yield


def _log_tail(path: Path) -> str:
    try:
        with open(path, "rb") as f:
            f.seek(max(0, path.stat().st_size - LOG_TAIL_BYTES))
            return f.read().decode(errors="replace")
    except OSError:
        return ""


def execute_run(spec: RunSpec, scratch_dir: str | None = None, warm_dir: str | None = None) -> dict:
    """Run ``spec``; returns ``{"run_id", "status" ("complete" / "failed"), "error", "tables"
    (name -> DataFrame, complete runs), "wall_s", "sim_s", "vehicle_s", "log"}``.

    The run folder is written to a temporary folder under ``scratch_dir`` (removed afterwards:
    the study keeps the run's tables, docs/studies.md). What SUMO (and the run) print goes to a
    log instead of the terminal: ``log`` is its end (:data:`LOG_TAIL_BYTES`). A run that begins
    after 0 loads SUMO's state at its begin (:mod:`vvlp_sumo.cosim.warm_start`), shared with the
    other runs of ``warm_dir``, or made for itself without one (so that a run gives the same
    tables however it was warmed); ``warmed`` says whether this run made it."""
    t0 = time.perf_counter()
    run_id = spec.run_id
    out = Path(tempfile.mkdtemp(prefix=f"run-{run_id}-", dir=scratch_dir))
    result = {"run_id": run_id, "status": "failed", "error": None, "tables": {}, "sim_s": 0.0, "vehicle_s": 0.0}
    log = Path(tempfile.mkstemp(prefix=f"run-{run_id}-", suffix=".log", dir=scratch_dir)[1])
    own_warm = None if warm_dir else tempfile.mkdtemp(prefix=f"warm-{run_id}-", dir=scratch_dir)
    try:
        with _output_to(log):
            _execute(spec, out, result, warm_dir or own_warm)
    finally:
        result["log"] = _log_tail(log)
        log.unlink(missing_ok=True)
        shutil.rmtree(out, ignore_errors=True)
        if own_warm:
            shutil.rmtree(own_warm, ignore_errors=True)
    result["wall_s"] = time.perf_counter() - t0
    return result


def _execute(spec: RunSpec, out: Path, result: dict, warm_dir: str) -> None:
    """:func:`execute_run`'s run into ``out``, its outcome into ``result``."""
    from ..cosim.runner import SumoRun
    from ..cosim.warm_start import warm_state
    from ..positioning import get_methods

    run_id = spec.run_id
    try:
        sumo_args = ("--scale", repr(spec.demand)) if spec.demand is not None else ()
        if spec.begin_s > 0:
            state, result["warmed"] = warm_state(spec.scenario, spec.seed, sumo_args, spec.begin_s, warm_dir)
            result["warm_state"] = state.name
            sumo_args = (*sumo_args, "--load-state", str(state))
        loop = spec.control_loop()
        run = SumoRun(
            spec.scenario,
            spec.config(),
            get_methods(spec.methods),
            seed=spec.seed,
            penetration=spec.penetration,
            duration_s=spec.duration_s,
            out_dir=out,
            sumo_args=sumo_args,
            begin_s=spec.begin_s,
            overwrite=True,
            availability=True,
            manifest_extra={"command": "study", "run_id": run_id, "control": loop.options if loop else None},
            control=loop,
            # the warnings read the whole estimates table of the folder; else the availability's
            # inputs stay in memory (written and read back they took ~15 % of a city run)
            tables_in_memory=None if spec.warnings else av.ESTIMATES_INPUTS,
        )
        with run:
            run.run()
        if spec.warnings:
            inputs = av.run_inputs(out)
        else:
            manifest = run.outputs.manifest
            inputs = (*run.outputs.kept_tables(), list(manifest["methods"]), float(manifest["step_length_s"]))
        result["tables"] = run_tables_by_method(*inputs)
        if spec.warnings:
            from ..safety.episodes import parse_thresholds
            from ..safety.run_safety import run_warnings

            result["tables"]["warnings"] = run_warnings(out, parse_thresholds(spec.warnings))[2]
        if loop is not None:
            from ..control.metrics import run_metrics

            result["tables"]["control"] = run_metrics(out)[1]
        result.update(status="complete", sim_s=run.t_s - run.vlp_begin_s, vehicle_s=run.stats.vehicle_s)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # the run's own failure: reported, the study goes on
        lines = [ln for ln in str(exc).strip().splitlines() if ln.strip()]
        result["error"] = lines[0] if lines else type(exc).__name__
        if not isinstance(exc, VvlpError):  # not one of our one-line errors: keep the details
            result["traceback"] = traceback.format_exc()
