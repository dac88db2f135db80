"""Warm starts shared by runs: SUMO alone up to a run's begin, its state saved once and loaded by
every run with the same scenario, demand, seed and begin (docs/studies.md).

A state is keyed by what SUMO's traffic up to the begin depends on: every input file of the
scenario (:func:`.scenarios.inputs_digest`), the seed, the SUMO arguments (``--scale``) and the
begin. The first run of a key saves it (SUMO's ``simulation.saveState`` with its random number
generators and full precision); the others wait on a file lock and load it (``--load-state``).
SUMO restores a state almost exactly: on the shipped highway 2 s after loading a state at 60 s,
74 of 75 vehicles are where the continuous run has them, one merging car 16 cm off.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path

from ..errors import VvlpError
from .scenarios import inputs_digest

#: SUMO options of the saved state: its random number generators and full precision, so that the
#: runs that load it continue as one would have
SAVE_OPTIONS = ("--save-state.rng", "true", "--save-state.precision", "17")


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
    key in ``folder`` by SUMO alone (libsumo, in this process: no other simulation may be open),
    under a lock, so that concurrent runs of one key wait for it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    key = warm_key(sumocfg, seed, sumo_args, begin_s)
    path = folder / f"{key}.state.xml.gz"
    with _locked(folder / f"{key}.lock"):
        if path.is_file():
            return path, False
        import libsumo

        partial = path.with_name(f".{path.name}.{os.getpid()}.xml.gz")
        try:
            libsumo.start(
                ["sumo", "-c", str(sumocfg), "--seed", str(seed), "--no-step-log", "true", *sumo_args, *SAVE_OPTIONS]
            )
        except Exception as exc:  # SUMO's own message (the run that loads the state says it again)
            raise VvlpError(f"{sumocfg}: SUMO failed to start for the warm-up: {str(exc).strip()}") from None
        try:
            while libsumo.simulation.getTime() < begin_s - 1e-9:
                libsumo.simulationStep()
            libsumo.simulation.saveState(str(partial))
        finally:
            libsumo.close()
        partial.replace(path)  # atomic: a state is whole or absent
    return path, True
