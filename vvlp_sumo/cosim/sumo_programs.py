"""Where SUMO's programs and tools are: the eclipse-sumo wheel's, also when its bin folder is
not on PATH."""

from __future__ import annotations

import os
import shutil
from pathlib import Path


def sumo_binary(name: str) -> str:
    """A SUMO program (``sumo``, ``sumo-gui``, ``netconvert``, ...): the one on PATH, else the
    wheel's."""
    return shutil.which(name) or wheel_binary(name)


def wheel_binary(name: str) -> str:
    """The eclipse-sumo wheel's program ``name``: the SUMO version libsumo is (reading a
    configuration as a run will)."""
    import sumo

    return os.path.join(sumo.SUMO_HOME, "bin", name)


def sumo_tool(name: str) -> Path:
    """A script of SUMO's ``tools`` folder (``randomTrips.py``, ...) from the wheel."""
    import sumo

    return Path(sumo.SUMO_HOME) / "tools" / name
