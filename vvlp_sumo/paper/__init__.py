"""The survey's evaluation scenarios as runnable experiments (``vvlp-sumo paper ESn``).

* :mod:`.es1` - ES1, auto-digital versus DFT range on a 1-20 m straight track.
* :mod:`.es2` - ES2, all seven methods (plus ours) in the lane-change scenario.
* :mod:`.es3` - ES3, CRLB validation at static parallel points, fog at night.
* :mod:`.es4` - ES4, operational range heat maps over a 6 m x 14 m grid.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pandas as pd


def write_table_and_figure(
    out_dir, name: str, table: pd.DataFrame, plot: Callable[[pd.DataFrame, Path], None]
) -> list[Path]:
    """``DIR/name.csv`` and ``DIR/name.png`` (creating DIR); returns both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.csv", out / f"{name}.png"]
    table.to_csv(paths[0], index=False)
    plot(table, paths[1])
    return paths
