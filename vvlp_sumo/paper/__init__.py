"""The survey's evaluation scenarios as runnable experiments (``vvlp-sumo paper ESn``).

* :mod:`.es1` - ES1, auto-digital versus DFT range on a 1-20 m straight track.
* :mod:`.es2` - ES2, all seven methods (plus ours) in the lane-change scenario.
* :mod:`.es3` - ES3, CRLB validation at static parallel points, fog at night.
* :mod:`.es4` - ES4, operational range heat maps over a 6 m x 14 m grid.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from ..errors import VvlpError

if TYPE_CHECKING:
    import pandas as pd

#: The experiments by name, each the module that defines its ``EXPERIMENT`` (imported on use).
EXPERIMENTS = {
    "es1": "auto-digital vs DFT ranging",
    "es2": "all methods, lane change",
    "es3": "CRLB validation",
    "es4": "operational range heat map",
}


@dataclass(frozen=True)
class Experiment:
    """One evaluation scenario: its defaults, how to run it, write its outputs and summarise it.

    ``run(cfg, iterations, seed, progress)`` returns the experiment's table (``progress(k)``
    reports k of ``steps(cfg)`` done); ``write(out_dir, table)`` the files it wrote;
    ``summary(table, cfg, iterations)`` the text the command prints."""

    name: str
    default_iterations: int
    run: Callable
    write: Callable[[Path, "pd.DataFrame"], list[Path]]
    summary: Callable[["pd.DataFrame", object, int], str]
    steps: Callable = lambda cfg: 1
    unit: str = "step"


def get_experiment(name: str) -> Experiment:
    """The experiment ``name`` (one-line error for an unknown one)."""
    if name not in EXPERIMENTS:
        raise VvlpError(f"unknown experiment {name!r}; expected one of {', '.join(EXPERIMENTS)}")
    return importlib.import_module(f"{__name__}.{name}").EXPERIMENT


def write_table_and_figure(
    out_dir, name: str, table: "pd.DataFrame", plot: Callable[["pd.DataFrame", Path], None]
) -> list[Path]:
    """``DIR/name.csv`` and ``DIR/name.png`` (creating DIR); returns both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.csv", out / f"{name}.png"]
    table.to_csv(paths[0], index=False)
    plot(table, paths[1])
    return paths
