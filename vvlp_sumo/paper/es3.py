"""ES3: CRLB validation of the classical fixes at static parallel points (survey Section IV, ES3).

Dense fog at night, 1000 iterations, target longitudinally parallel (TX 2 = TX 1 + (1.5 m, 0),
paper Table target width; ego RX separation 1.6 m). The survey does not list its 20 points;
ours lie on an ellipse through the two points it quotes, (0, 7) m (the bottom-most, index 0)
and (-3, 10) m, centred at (0, 11) m with semi-axes 3.098 m (x) and 4 m (y), indexed clockwise
from the bottom as in the survey's Fig. "ES3" (a). All stay within the QRX's usable FoV. The
ellipse's size is also bounded by the survey's third fact, that differential bearing meets its
CRLB within x1.2 at every point: in fog at night it stops doing so beyond ~17 m (1.3x at 17.7 m,
1.9x at 18 m on a taller ellipse), so the survey's points must lie nearer; ours reach 15 m.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..config import Config
from ..constants import PAPER_EGO_RX_SEPARATION_M as EGO_RX_SEPARATION_M  # paper Table: ego width L
from ..constants import PAPER_TARGET_TX_SEPARATION_M as TARGET_TX_SEPARATION_M  # target width
from ..positioning import METHODS
from ..relative import RelativeTrajectory, replay
from . import Experiment, write_table_and_figure

CLASSICAL = ("direct_bearing", "direct_range", "differential_bearing", "differential_range", "hybrid")
ELLIPSE = {"centre_m": (0.0, 11.0), "semi_x_m": 3.098, "semi_y_m": 4.0}


def es3_points(n: int = 20) -> np.ndarray:
    """(n, 2) TX 1 positions: clockwise from the bottom-most point (bottom, left, top, right)."""
    phi = -np.pi / 2 - np.arange(n) * 2 * np.pi / n  # decreasing angle: clockwise, via -x first
    cx, cy = ELLIPSE["centre_m"]
    return np.column_stack([cx + ELLIPSE["semi_x_m"] * np.cos(phi), cy + ELLIPSE["semi_y_m"] * np.sin(phi)])


def static_trajectory(tx1_xy: np.ndarray, cfg: Config) -> RelativeTrajectory:
    """A parallel target standing still at tx1_xy for two estimation periods plus a window."""
    duration = 2 * cfg.timing.period_s() + cfg.timing.window_length_s()
    n = int(np.ceil(duration * 1000)) + 2
    tx1 = np.array([tx1_xy[0], tx1_xy[1], 0.0])
    xyz = np.tile(np.stack([tx1, tx1 + [TARGET_TX_SEPARATION_M, 0.0, 0.0]]), (n, 1, 1))
    return RelativeTrajectory(xyz, np.zeros(n), 1000.0, EGO_RX_SEPARATION_M)


def run_es3(cfg: Config, iterations: int = 1000, seed: int = 0, progress=None) -> pd.DataFrame:
    cfg = cfg.replace({"weather.condition": "fog", "daylight.condition": "night"}, origin="ES3")
    methods = [METHODS[m] for m in CLASSICAL]
    rows = []
    for idx, (xy, s) in enumerate(zip(es3_points(), np.random.SeedSequence(seed).spawn(20))):
        res = replay(static_trajectory(xy, cfg), cfg, methods, iterations, int(s.generate_state(1)[0]))
        for name in CLASSICAL:
            x, y, reason = res.fixes[name]
            ex, ey = x[:, 0] - res.truth_xy_m[0, 0], y[:, 0] - res.truth_xy_m[0, 1]
            cx, cy = res.crlb_xy_m2[name][0]
            rows.append(
                {
                    "preset": cfg.preset,
                    "point": idx,
                    "x_m": xy[0],
                    "y_m": xy[1],
                    "method": name,
                    "std_x_m": np.nanstd(ex, ddof=1),
                    "std_y_m": np.nanstd(ey, ddof=1),
                    "bias_x_m": np.nanmean(ex),
                    "bias_y_m": np.nanmean(ey),
                    "sqrt_crlb_x_m": np.sqrt(cx),
                    "sqrt_crlb_y_m": np.sqrt(cy),
                    "valid_share": np.isfinite(ex).mean(),
                    "iterations": iterations,
                }
            )
        if progress:
            progress(1)
    table = pd.DataFrame(rows)
    table["ratio_x"] = table.std_x_m / table.sqrt_crlb_x_m
    table["ratio_y"] = table.std_y_m / table.sqrt_crlb_y_m
    return table


def write_es3(out_dir, table: pd.DataFrame) -> list[Path]:
    from ..report.es3_plot import plot_es3

    return write_table_and_figure(out_dir, "es3", table, plot_es3)


def summary_es3(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    ratios = table.groupby("method")[["ratio_x", "ratio_y"]].agg(["min", "max"])
    return f"ES3 ({cfg.preset} preset, {iterations} iterations): sampled std / sqrt(CRLB)\n" + ratios.to_string(
        float_format="{:.3f}".format
    )


EXPERIMENT = Experiment(
    name="es3",
    default_iterations=1000,
    run=run_es3,
    write=write_es3,
    summary=summary_es3,
    steps=lambda cfg: len(es3_points()),
    unit="pt",
)
