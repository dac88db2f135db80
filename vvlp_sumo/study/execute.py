"""One study run, as a worker process executes it: SUMO with VLP and ``--availability`` in a
scratch folder, then the availability tables the study keeps (:mod:`.run_tables`).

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

from ..cosim.sumo_output import redirected
from ..errors import VvlpError
from . import availability as av
from .run_tables import count_run_tables, count_tables
from .spec import RunSpec

#: Runs :func:`execute_run` has begun in this process. A study gives every run a process of its
#: own (:mod:`.executors`): libsumo carries random-number state over from one simulation of a
#: process to the next, so a run loading a saved state can get other traffic after another
#: simulation in its process (MoST from its 1150 s state, 30 s: 52 468.25 vehicle-seconds in a
#: fresh process, 52 474.0 after another run). A result says how many ran before it.
_RUNS_IN_PROCESS = 0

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


def execute_run(
    spec: RunSpec, scratch_dir: str | None = None, warm_dir: str | None = None, in_memory: bool = True
) -> dict:
    """Run ``spec``; returns ``{"run_id", "status" ("complete" / "failed"), "error", "tables"
    (name -> DataFrame, complete runs), "wall_s", "cpu_s" (the process's CPU time over the run,
    SUMO's inside it included: libsumo), "sim_s", "vehicle_s", "log", "runs_before_in_process"}``
    (the last: 0 where the run had its process to itself, :data:`_RUNS_IN_PROCESS`).

    The run folder is written to a temporary folder under ``scratch_dir`` (removed afterwards:
    the study keeps the run's tables, docs/studies.md). What SUMO (and the run) print goes to a
    log instead of the terminal: ``log`` is its end (:data:`LOG_TAIL_BYTES`). A run that begins
    after 0 loads SUMO's state at its begin (:mod:`vvlp_sumo.cosim.warm_start`), shared with the
    other runs of ``warm_dir``, or made for itself without one (so that a run gives the same
    tables however it was warmed); ``warmed`` says whether this run made it.

    ``in_memory`` (unless the run has warnings, which read the folder's whole estimates): the
    run joins its relations and estimates instant by instant as it writes them
    (:class:`.availability.StepJoin`) instead of writing them to its folder and reading them
    back (on a city that was ~15 % of a run, and the whole estimates in memory), and at the
    bound fidelity evaluates the face pairs of its relations only (SumoRun's
    ``relation_pairs_only``: on a city a third of the candidate pairs); the tables are the
    same."""
    global _RUNS_IN_PROCESS
    t0, c0 = time.perf_counter(), time.process_time()
    run_id = spec.run_id
    result_before = _RUNS_IN_PROCESS
    _RUNS_IN_PROCESS += 1
    out = Path(tempfile.mkdtemp(prefix=f"run-{run_id}-", dir=scratch_dir))
    result = {"run_id": run_id, "status": "failed", "error": None, "tables": {}, "sim_s": 0.0, "vehicle_s": 0.0}
    result["runs_before_in_process"] = result_before
    log = Path(tempfile.mkstemp(prefix=f"run-{run_id}-", suffix=".log", dir=scratch_dir)[1])
    own_warm = None if warm_dir else tempfile.mkdtemp(prefix=f"warm-{run_id}-", dir=scratch_dir)
    try:
        with _output_to(log):
            _execute(spec, out, result, warm_dir or own_warm, in_memory and not spec.warnings)
    finally:
        result["log"] = _log_tail(log)
        log.unlink(missing_ok=True)
        shutil.rmtree(out, ignore_errors=True)
        if own_warm:
            shutil.rmtree(own_warm, ignore_errors=True)
    result["wall_s"], result["cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    return result


def _execute(spec: RunSpec, out: Path, result: dict, warm_dir: str, in_memory: bool) -> None:
    """:func:`execute_run`'s run into ``out``, its outcome into ``result``; ``in_memory``: the
    availability inputs kept in memory, else written to ``out`` and read back."""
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
        methods = get_methods(spec.methods)
        join = av.StepJoin([m.name for m in methods]) if in_memory else None
        run = SumoRun(
            spec.scenario,
            spec.config(),
            methods,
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
            availability_sink=join,
            relation_pairs_only=join is not None,  # (where that changes nothing: SumoRun)
        )
        with run:
            run.run()
        if join is not None:
            result["tables"] = count_tables(join.result(), float(run.outputs.manifest["availability_sample_s"]))
        else:
            result["tables"] = count_run_tables(*av.run_inputs(out))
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
