"""Where a study's runs execute: local worker processes (the default) or a Ray cluster.

Both run :func:`.execute.execute_run` in worker processes, one simulation per process at a
time (libsumo holds one simulation per process; never threads), and yield each run's result as it finishes; the
driver (:mod:`.driver`) writes the results, so workers need no access to the study folder.

* ``local``: up to ``processes`` runs at a time, each in a worker process of its own (a
  one-worker ``ProcessPoolExecutor`` per run): libsumo carries random-number state over
  between the simulations of a process (:data:`.execute._RUNS_IN_PROCESS`), so a run is
  reproducible only in a process of its own. Workers are forked from a server process that
  imported vvlp-sumo and libsumo once and never simulates (multiprocessing's ``forkserver``,
  :data:`WORKER_IMPORTS`), so a run does not pay an interpreter's start with those imports
  (~1-1.5 CPU-s) nor numba's first load (~0.3 CPU-s); where there is no forkserver (Windows)
  each is spawned. (Not ``max_tasks_per_child``: it can deadlock on the Pythons this package
  supports, CPython gh-115634.) A worker that dies (a crash inside SUMO) fails only its own run, which is
  retried in a new process up to ``retries`` times. Workers die with the driver, however it
  ends (SIGKILL included): :func:`die_with_parent`.
* ``ray``: Ray tasks with ``max_calls=1`` (a new worker process per run) and Ray's own
  ``max_retries`` for workers that die; without ``address`` a local Ray instance with
  ``processes`` CPUs, else the cluster at ``address`` (docs/studies.md).
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Iterator

from ..errors import VvlpError
from .execute import execute_run
from .spec import RunSpec

EXECUTORS = ("local", "ray")


def failed(spec: RunSpec, error: str) -> dict:
    """The result of a run that did not return one (its worker died)."""
    return {
        "run_id": spec.run_id,
        "status": "failed",
        "error": error,
        "tables": {},
        "wall_s": float("nan"),
        "cpu_s": float("nan"),
    }


#: how often a worker checks that its driver is still there where the kernel cannot tell it [s]
PARENT_POLL_S = 1.0


#: What the forkserver imports before it forks workers (:func:`worker_context`): what a run
#: imports, and numba's compiler tables (:mod:`.worker_preload`)
WORKER_IMPORTS = ("vvlp_sumo.study.worker_preload",)


def worker_context():
    """The multiprocessing context of local workers: ``forkserver`` preloading
    :data:`WORKER_IMPORTS` (a server started once per driver, with no SUMO simulation in it: a
    fork of it is as clean as a new interpreter), else ``spawn``."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(list(WORKER_IMPORTS))
    return ctx


def _end_forkserver(ctx) -> None:
    """Stop the forkserver of ``ctx`` and wait for it (it has waited for its workers), once the
    workers have ended: no process outlives the study's runs, and their CPU time counts as the
    driver's children's (``time``, a benchmark's rusage). Through CPython's own stop (the one
    its tests use), where there is one."""
    if ctx.get_start_method() != "forkserver":
        return
    from multiprocessing import forkserver

    stop = getattr(getattr(forkserver, "_forkserver", None), "_stop", None)
    if stop is not None:
        stop()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not yet waited for, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # (someone else's process of that id)
        return True
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):  # (no /proc: not Linux)
        return True


def die_with_parent(driver_pid: int) -> None:
    """A worker's initializer: end this process when the driver ``driver_pid`` ends. The
    worker's parent is the driver (spawned) or the driver's forkserver, which ends with the
    driver (once its last worker has ended: each holds the pipe whose end tells the forkserver
    that its driver has gone). On Linux the kernel sends SIGKILL at the parent's death
    (``prctl(PR_SET_PDEATHSIG)``, which also ends the libsumo simulation inside it); everywhere
    a daemon thread polls the parent id and the driver (every :data:`PARENT_POLL_S`) as well."""
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if not _alive(driver_pid):  # (gone before this worker could watch its parent)
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent and _alive(driver_pid):
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def start_worker(driver_pid: int, cwd: str, environ: dict) -> None:
    """A local worker's initializer: the driver's working folder and environment as they are
    now (a forked worker has the forkserver's, from its start), and :func:`die_with_parent`.
    The objects of the imports it starts with are frozen out of the garbage collector's full
    passes (they live as long as the process: a 30 s MoST run's three full passes took 0.23
    CPU-s over them, 0.07 frozen)."""
    gc.freeze()
    os.chdir(cwd)
    os.environ.clear()
    os.environ.update(environ)
    die_with_parent(driver_pid)


def local_results(
    specs: list[RunSpec], processes: int, scratch_dir: str, retries: int = 1, warm_dir: str | None = None
) -> Iterator[dict]:
    """Results of ``specs`` from at most ``processes`` local worker processes at a time, one
    process per run, as they finish; the runs share their warm-up states in ``warm_dir``
    (:func:`vvlp_sumo.cosim.warm_start.warm_state`)."""
    ctx = worker_context()  # clean processes: no SUMO state inherited from the driver
    queue = [(spec, 0) for spec in specs]  # (run, attempts before)
    running: dict = {}  # future -> (run, attempts before, its pool)
    try:
        while queue or running:
            while queue and len(running) < processes:
                spec, attempt = queue.pop(0)
                start = (os.getpid(), os.getcwd(), dict(os.environ))
                pool = ProcessPoolExecutor(1, mp_context=ctx, initializer=start_worker, initargs=start)
                running[pool.submit(execute_run, spec, scratch_dir, warm_dir)] = (spec, attempt, pool)
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                spec, attempt, pool = running.pop(fut)
                pool.shutdown(wait=True)  # its process gone (and its memory) before the next starts
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    if attempt < retries:
                        queue.append((spec, attempt + 1))
                    else:
                        why = "a crash inside SUMO, or killed for memory"
                        yield failed(spec, f"its worker process died ({retries + 1} attempts: {why})")
                except Exception as exc:  # the worker could not even return (e.g. unpicklable)
                    yield failed(spec, f"worker error: {exc}")
        _end_forkserver(ctx)  # (every worker has ended: else it would wait for them)
    finally:
        for _, _, pool in running.values():
            pool.shutdown(wait=False, cancel_futures=True)


def _execute_on_node(spec: RunSpec) -> dict:
    """:func:`execute_run` in a Ray task, its result saying which Ray node ran it."""
    import ray

    result = execute_run(spec)
    result["node"] = ray.get_runtime_context().get_node_id()
    return result


def ray_results(specs: list[RunSpec], processes: int, address: str | None, retries: int = 2) -> Iterator[dict]:
    """Results of ``specs`` from Ray tasks, as they finish."""
    try:
        import ray
    except ImportError:
        raise VvlpError('--executor ray needs Ray: pip install "vvlp-sumo[ray]"') from None
    started_here = not ray.is_initialized()
    if started_here:
        kwargs = {"address": address} if address else {"num_cpus": processes}
        ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
    try:
        task = ray.remote(num_cpus=1, max_calls=1, max_retries=retries)(_execute_on_node)
        refs = {task.remote(spec): spec for spec in specs}
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for ref in done:
                spec = refs.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:  # the worker died more than `retries` times
                    yield failed(spec, f"Ray: {str(exc).strip().splitlines()[0]}")
    finally:
        if started_here:
            ray.shutdown()
