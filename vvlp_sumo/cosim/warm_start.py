"""Warm starts shared by runs: SUMO alone up to a run's begin, its state saved once and loaded by
every run with the same scenario, demand, seed and begin (docs/studies.md).

A state is keyed by what SUMO's traffic up to the begin depends on: every input file of the
scenario (:func:`.scenarios.inputs_digest`), the seed, the SUMO arguments (``--scale``) and the
begin. The first run of a key saves it (SUMO's ``simulation.saveState`` with its random number
generators and full precision); the others wait on a file lock and load it (``--load-state``).
SUMO restores a state almost exactly: on the shipped highway 2 s after loading a state at 60 s,
74 of 75 vehicles are where the continuous run has them, one merging car 16 cm off.

The warm-up runs in a child process of its own: libsumo keeps counting its route handler's random
draws across the simulations of one process (the count the state records: 168, 336, 504 for the
same warm-up made three times in one process), and a run that loads the state continues from
that count, so a state saved in a process that had simulated before (a study worker's second
run) gave that run other traffic than the same run elsewhere.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

from ..errors import VvlpError
from .scenarios import inputs_digest

#: SUMO options of the saved state: its random number generators and full precision, so that the
#: runs that load it continue as one would have
SAVE_OPTIONS = ("--save-state.rng", "true", "--save-state.precision", "17")

#: The warm-up in its child process: SUMO alone (libsumo) with the arguments given up to the begin
#: [s], its state saved to the last argument; SUMO's refusal to start as the last line of stderr.
_WARM_UP = """
import sys
import libsumo
*args, begin_s, out = sys.argv[1:]
try:
    libsumo.start(["sumo", *args])
except Exception as exc:
    sys.exit(" ".join(str(exc).split()) or type(exc).__name__)
while libsumo.simulation.getTime() < float(begin_s) - 1e-9:
    libsumo.simulationStep()
libsumo.simulation.saveState(out)
libsumo.close()
"""


def warm_key(sumocfg: str | Path, seed: int, sumo_args: tuple[str, ...], begin_s: float) -> str:
    """16 hex digits naming the state of ``sumocfg`` at ``begin_s`` under ``seed`` and ``sumo_args``."""
    content = {"inputs": inputs_digest(sumocfg), "seed": seed, "sumo_args": list(sumo_args), "begin_s": begin_s}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


@contextlib.contextmanager
def _locked(path: Path):
    """An exclusive lock on ``path`` (a lock file) while inside (waits for another holder)."""
    import fcntl

    with open(path, "a+") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def warm_state(
    sumocfg: str | Path, seed: int, sumo_args: tuple[str, ...], begin_s: float, folder: str | Path
) -> tuple[Path, bool]:
    """(the saved state of ``sumocfg`` at ``begin_s``, whether this call made it): made once per
    key in ``folder`` by SUMO alone (libsumo in a child process: the module docstring), under a
    lock, so that concurrent runs of one key wait for it. What SUMO prints goes where this
    process's output goes."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    key = warm_key(sumocfg, seed, sumo_args, begin_s)
    path = folder / f"{key}.state.xml.gz"
    with _locked(folder / f"{key}.lock"):
        if path.is_file():
            return path, False
        partial = path.with_name(f".{path.name}.{os.getpid()}.xml.gz")
        args = ["-c", str(sumocfg), "--seed", str(seed), "--no-step-log", "true", *sumo_args, *SAVE_OPTIONS]
        sys.stdout.flush()
        done = subprocess.run(
            [sys.executable, "-c", _WARM_UP, *args, repr(float(begin_s)), str(partial)],
            stderr=subprocess.PIPE,
            text=True,
        )
        if done.returncode != 0 or not partial.is_file():  # the error says SUMO's last word
            lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
            why = lines[-1].strip() if lines else f"exit status {done.returncode}"
            partial.unlink(missing_ok=True)
            raise VvlpError(f"{sumocfg}: SUMO failed to start for the warm-up: {why}")
        sys.stderr.write(done.stderr)
        partial.replace(path)  # atomic: a state is whole or absent
    return path, True
