"""What a SUMO run is asked to do, checked where it enters: :class:`RunOptions` (the library's
names) and :func:`check_run_options` (also the command line's, with its flag names)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import VvlpError

#: the option names in the library (RunOptions' fields)
FIELD_NAMES = {n: f"{n} =" for n in ("penetration", "duration_s", "chunk_rows", "begin_s")}


def check_run_options(penetration: float, duration_s, chunk_rows: int, begin_s, names: dict = FIELD_NAMES) -> None:
    """One-line errors for run options out of range, each named by ``names`` (field -> how the
    user wrote it: ``--duration`` on the command line)."""
    if not 0.0 <= penetration <= 1.0:
        raise VvlpError(f"{names['penetration']} {penetration:g}: expected a share in [0, 1]")
    if duration_s is not None and not (duration_s > 0 and math.isfinite(duration_s)):
        raise VvlpError(f"{names['duration_s']} {duration_s:g}: expected a positive, finite number of seconds")
    if not chunk_rows >= 1:
        raise VvlpError(f"{names['chunk_rows']} {chunk_rows}: expected at least 1 row per part")
    if begin_s is not None and not begin_s >= 0:
        raise VvlpError(f"{names['begin_s']} {begin_s:g}: expected a non-negative time in seconds")


@dataclass(frozen=True)
class RunOptions:
    """A run's options (the manifest records them; ``resume`` reads them back)."""

    seed: int = 0
    #: share of the vehicles without a ``vlp.equipped`` param that are equipped
    penetration: float = 1.0
    #: simulated seconds with VLP (None: while SUMO has traffic; a replay: its recorded span)
    duration_s: float | None = None
    #: SUMO alone (warm-up) until this time [s], then VLP (None: 0; a replay: its first sample)
    begin_s: float | None = None
    #: extra command-line arguments for SUMO
    sumo_args: tuple[str, ...] = ()
    #: also write the per-link measurement table (with an output folder)
    measurements: bool = False
    #: also write the relations table (with an output folder)
    availability: bool = False
    #: rows per parquet part
    chunk_rows: int = 200_000

    def __post_init__(self):
        object.__setattr__(self, "sumo_args", tuple(self.sumo_args))
        check_run_options(self.penetration, self.duration_s, self.chunk_rows, self.begin_s)
