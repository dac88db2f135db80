"""ES2: all seven methods in the survey's lane-change scenario (survey Section IV, ES2).

The trajectory is the survey simulator's inline one (SURVEY_PRESET.md 12): 1000 samples at
1 kHz; TX L moves x: -1 -> 1 m (samples 0-499) then 1 -> 3 m; y: 5 -> 7 m then 6 + u^1.2,
u = 1 -> 3 (to 9.737 m); heading 5 deg, then 5 -> 4 deg; TX R = TX L + 1.5 (cos h, +sin h) (the
simulator's sign, which differs from its trajectory files). Ego RX separation 1.6 m (paper
Table). Conditions: clear, day with indirect sun; 1000 iterations.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..config import Config
from ..constants import PAPER_EGO_RX_SEPARATION_M as EGO_RX_SEPARATION_M  # paper Table: ego width L
from ..constants import PAPER_TARGET_TX_SEPARATION_M as TARGET_TX_SEPARATION_M  # target width
from ..positioning import BUILTIN_METHODS
from ..relative import RelativeTrajectory
from . import Experiment, replay_table, write_table_and_figure

#: Methods also run through our constant-velocity tracker (rows "<method>_tracked").
TRACKED_METHODS = ("hybrid", "fused")

#: Survey Table (SURVEY_PRESET.md, ES2): std of positioning error [m] at t = 0.1, 0.5, 0.9 s.
PUBLISHED_STD_M = {
    "direct_bearing": (9.8e-3, 9.0e-3, 2.8e-2),
    "differential_bearing": (1.9e-2, 3.5e-2, 1.7e-1),
    "direct_range": (3.5e-2, 2.5e-2, 5.9e-2),
    "differential_range": (1.5e-1, 2.2e-1, 9.1e-1),
    "hybrid": (5.7e-3, 3.1e-3, 1.2e-2),
}
PUBLISHED_TIMES_S = (0.1, 0.5, 0.9)


def es2_trajectory() -> RelativeTrajectory:
    half = 500
    x = np.concatenate([np.linspace(-1.0, 1.0, half), np.linspace(1.0, 3.0, half)])
    y = np.concatenate([np.linspace(5.0, 7.0, half), 6.0 + np.linspace(1.0, 3.0, half) ** 1.2])
    h = np.radians(np.concatenate([np.full(half, 5.0), np.linspace(5.0, 4.0, half)]))
    tx_l = np.stack([x, y, np.zeros_like(x)], -1)
    tx_r = tx_l + TARGET_TX_SEPARATION_M * np.stack([np.cos(h), np.sin(h), np.zeros_like(h)], -1)
    return RelativeTrajectory(np.stack([tx_l, tx_r], axis=1), h, 1000.0, EGO_RX_SEPARATION_M)


def es2_config(cfg: Config) -> Config:
    return cfg.replace({"weather.condition": "clear", "daylight.condition": "indirect_sun"}, origin="ES2")


def run_es2(cfg: Config, iterations: int = 1000, seed: int = 0) -> pd.DataFrame:
    """The long table per method x estimate. Besides every method, the tracked hybrid and
    fused fixes (ours) appear as "<method>_tracked" (no CRLB)."""
    return replay_table(es2_trajectory(), es2_config(cfg), list(BUILTIN_METHODS), iterations, seed, TRACKED_METHODS)


def compare_with_published(table: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for name, values in PUBLISHED_STD_M.items():
        sel = table[table.method == name]
        for t, pub in zip(PUBLISHED_TIMES_S, values):
            row = sel.iloc[int(np.argmin(np.abs(sel.t_window_start_s - t)))]
            rows.append(
                {"method": name, "t_s": t, "published_std_m": pub, "ours_std_m": row.std_m, "ratio": row.std_m / pub}
            )
    return pd.DataFrame(rows)


def write_es2(out_dir, table: pd.DataFrame) -> list[Path]:
    from ..report.es2_plot import plot_es2

    paths = write_table_and_figure(out_dir, "es2", table, lambda t, p: plot_es2(t, es2_trajectory(), p))
    if table.preset.iloc[0] == "survey2023":
        paths.append(paths[0].with_name("es2_vs_published.csv"))
        compare_with_published(table).to_csv(paths[-1], index=False)
    return paths


def summary_es2(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    sel = table[np.isclose(table.t_window_start_s.values[:, None], PUBLISHED_TIMES_S).any(axis=1)]
    piv = sel.pivot_table(index="t_window_start_s", columns="method", values="std_m")
    return f"ES2 ({cfg.preset} preset, {iterations} iterations): std of positioning error [m]\n" + piv.to_string(
        float_format="{:.3g}".format
    )


def _run(cfg: Config, iterations: int, seed: int, progress=None) -> pd.DataFrame:
    table = run_es2(cfg, iterations, seed)
    if progress:
        progress(1)
    return table


EXPERIMENT = Experiment(name="es2", default_iterations=1000, run=_run, write=write_es2, summary=summary_es2)
