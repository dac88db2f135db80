"""ES4: operational range of direct bearing, direct range and the hybrid over a 6 m x 14 m grid
(survey Section IV, ES4): day, clear, indirect sun, 50 iterations, parallel target.

Grid (ours; the survey gives only its size): TX 1 at x = -3 .. +3 m about the ego's centre line
(RX 1 frame: -2.2 .. 3.8 m) and y = 1 .. 15 m in front, 0.25 m x 0.5 m cells. A cell is white
(NaN) where the method has no fix, e.g. because a receiver cannot see the TX (usable FoV).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .. import metrics
from ..config import Config
from ..constants import PAPER_EGO_RX_SEPARATION_M as EGO_RX_SEPARATION_M  # paper Table: ego width L
from ..constants import PAPER_TARGET_TX_SEPARATION_M as TARGET_TX_SEPARATION_M  # target width
from ..pair_stage import PairStage
from ..positioning import get_methods
from ..reasons import Reason
from ..relative import static_pair_measurements
from . import Experiment, chunk_seeds, write_table_and_figure

#: The survey's three (ES2's top performers) plus our fused estimator.
ES4_METHODS = ("direct_bearing", "direct_range", "hybrid", "fused")


def es4_grid() -> tuple[np.ndarray, np.ndarray]:
    x = EGO_RX_SEPARATION_M / 2 + np.arange(-3.0, 3.0 + 1e-9, 0.25)
    y = np.arange(1.0, 15.0 + 1e-9, 0.5)
    return x, y


def run_es4(cfg: Config, iterations: int = 50, seed: int = 0, methods=ES4_METHODS) -> pd.DataFrame:
    cfg = cfg.replace({"weather.condition": "clear", "daylight.condition": "indirect_sun"}, origin="ES4")
    gx, gy = es4_grid()
    xx, yy = np.meshgrid(gx, gy)
    tx1 = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    tx = np.stack([tx1, tx1 + [TARGET_TX_SEPARATION_M, 0.0, 0.0]], axis=1)
    estimators = get_methods(list(methods))
    stage = PairStage(cfg, estimators)  # the fixes every source gets: the plausibility gate included
    stats = {est.name: metrics.SurveyStats() for est in estimators}
    for n, s in chunk_seeds(iterations, seed):  # one chunk of draws in memory at a time
        pm = static_pair_measurements(tx, np.zeros(xx.size), EGO_RX_SEPARATION_M, cfg, n, s)
        found, _, _ = stage.fixes(pm, tx, bound_rows=np.arange(xx.size))
        for name, fix in found.items():
            ok = fix.reason == Reason.OK
            x, y = np.where(ok, fix.x_m, np.nan).reshape(n, -1), np.where(ok, fix.y_m, np.nan).reshape(n, -1)
            stats[name].add(x - tx1[:, 0], y - tx1[:, 1])
    rows = []
    for est in estimators:
        st = stats[est.name]
        std, _ = st.std_mean()
        rows.append(
            pd.DataFrame(
                {
                    "preset": cfg.preset,
                    "method": est.name,
                    "x_m": tx1[:, 0],
                    "y_m": tx1[:, 1],
                    "std_m": std,
                    "cm_level": st.cm_level(),
                    "valid_share": st.valid_share(),
                    "iterations": iterations,
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def write_es4(out_dir, table: pd.DataFrame) -> list[Path]:
    from ..report.es4_plot import plot_es4

    return write_table_and_figure(out_dir, "es4", table, plot_es4)


def summary_es4(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    s = table.groupby("method", sort=False).agg(
        median_std_m=("std_m", "median"),
        cm_level_share=("std_m", lambda v: float((v < metrics.CM_LEVEL_M).mean())),
        no_fix_share=("std_m", lambda v: float(v.isna().mean())),
    )
    return f"ES4 ({cfg.preset} preset, {iterations} iterations) over the 6 m x 14 m grid\n" + s.to_string(
        float_format="{:.3g}".format
    )


def _run(cfg: Config, iterations: int, seed: int, progress=None) -> pd.DataFrame:
    table = run_es4(cfg, iterations, seed)
    if progress:
        progress(1)
    return table


EXPERIMENT = Experiment(name="es4", default_iterations=50, run=_run, write=write_es4, summary=summary_es4)
