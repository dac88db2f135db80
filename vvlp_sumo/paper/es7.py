"""ES7: TX patterns and TX height offsets on ES6's trajectory at 1x speed (survey Section IV,
ES7).

- Patterns: Lambertian with half-power angles 20 deg (the default of every other experiment),
  35 and 50 deg, and a measured pattern: ``--pattern FILE`` (CSV/NPZ, docs/physics.md
  "Tabulated TX patterns"; the survey used the LbSedan1 low beam of Memedi et al.), or without
  it our built-in asymmetric example pattern (``tx.pattern = "asymmetric_example"``), which
  stands in for a measured one.
- Heights: the target's lights z = 0, 0.15, 0.30, 0.45, 0.60 m above the ego's receivers, with
  the 20 deg Lambertian. Range is 3-D (PHYSICS.md), the fixes 2-D: a range-based fix of a TX
  at horizontal (x, y) sees sqrt(y^2 + z^2), a longitudinal bias of about z^2 / (2 y).

Methods: hybrid, fused (ours) and direct range (the range-only method whose bias the heights
show). Conditions as ES6 (survey2023: clear, indirect sun; physics: clear, night); 2000
iterations (the survey's). Under ``survey2023`` the
measured pattern's case uses our solid-angle received-power model: the survey's planar-corner
model (SURVEY_PRESET.md 3) is written for Lambertian lights only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..config import Config
from ..metrics import CM_LEVEL_M
from ..relative import RelativeTrajectory
from . import Experiment, conditions_of, replay_table, with_path_index, write_table_and_figure
from .es6 import PLATOON_LABEL, es6_config, load_trajectory

LAMBERTIAN_HALF_POWER_DEG = (20.0, 35.0, 50.0)
HEIGHTS_M = (0.0, 0.15, 0.30, 0.45, 0.60)
METHODS = ("direct_range", "hybrid", "fused")


def with_height(traj: RelativeTrajectory, z_m: float) -> RelativeTrajectory:
    """The trajectory with both TXs ``z_m`` above the receivers."""
    xyz = traj.tx_xyz_m.copy()
    xyz[..., 2] = z_m
    return RelativeTrajectory(xyz, traj.heading_rad, traj.sample_rate_hz, traj.rx_separation_m)


def pattern_cases(pattern_file: str | None) -> list[tuple[str, dict]]:
    """(label, config overrides) of the four patterns."""
    cases = [
        (f"Lambertian {a:g} deg", {"tx.pattern": "lambertian", "tx.half_power_angle_deg": a})
        for a in LAMBERTIAN_HALF_POWER_DEG
    ]
    if pattern_file:
        cases.append(
            (f"measured: {Path(pattern_file).name}", {"tx.pattern": "tabulated", "tx.pattern_file": str(pattern_file)})
        )
    else:
        cases.append(("asymmetric example (built-in)", {"tx.pattern": "asymmetric_example"}))
    return cases


def run_es7(
    cfg: Config,
    iterations: int = 2000,
    seed: int = 0,
    progress=None,
    trajectory: str | None = None,
    pattern: str | None = None,
) -> pd.DataFrame:
    traj = load_trajectory(trajectory)
    source = Path(trajectory).name if trajectory else PLATOON_LABEL
    base = es6_config(cfg)
    tables = []
    cases = [(label, over, 0.0) for label, over in pattern_cases(pattern)]
    cases += [
        ("Lambertian 20 deg", {"tx.pattern": "lambertian", "tx.half_power_angle_deg": 20.0}, z) for z in HEIGHTS_M[1:]
    ]
    for label, overrides, z in cases:
        if overrides["tx.pattern"] != "lambertian" and base.qrx.power_model == "survey_planar_corners":
            # the survey's planar-corner power model is Lambertian-only: this case uses ours
            overrides = {**overrides, "qrx.power_model": "solid_angle"}
            label += " (solid-angle power)"
        run_cfg = base.replace(overrides, origin="ES7")
        table = replay_table(
            with_height(traj, z),
            run_cfg,
            list(METHODS),
            iterations,
            seed,
            trajectory=source,
            **conditions_of(run_cfg),
            pattern=label,
            height_m=z,
        )
        tables.append(with_path_index(table, traj.sample_rate_hz).rename(columns={"t_reference_s": "t_s"}))
        if progress:
            progress(1)
    return pd.concat(tables, ignore_index=True)


def case_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per pattern, height and method, along the path: the best (peak accuracy) and the worst
    std where there are fixes, the median std and bias, the share of the path at cm-level
    (std + mean < 10 cm, the survey's criterion) and the mean valid share."""
    rows = []
    for (pattern, z, method), g in table.groupby(["pattern", "height_m", "method"], sort=False):
        std = g.std_m.to_numpy(float)
        has = np.isfinite(std)
        rows.append(
            {
                "pattern": pattern,
                "height_m": z,
                "method": method,
                "peak_std_m": float(std[has].min()) if has.any() else np.nan,
                "worst_std_m": float(std[has].max()) if has.any() else np.nan,
                "median_std_m": float(np.median(std[has])) if has.any() else np.nan,
                "median_mean_m": float(np.nanmedian(g.mean_m)) if g.mean_m.notna().any() else np.nan,
                "cm_share": float(((g.std_m + g.mean_m) < CM_LEVEL_M).mean()),
                "valid_share": float(g.valid_share.mean()),
            }
        )
    return pd.DataFrame(rows)


def write_es7(out_dir, table: pd.DataFrame) -> list[Path]:
    from ..report.es7_plot import plot_es7

    return write_table_and_figure(out_dir, "es7", table, plot_es7, {"cases": case_summary(table)})


def summary_es7(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    s = case_summary(table)
    head = f"ES7 ({cfg.preset} preset, {iterations} iterations): along the path [m]; cm-level and valid shares"
    return head + "\n" + s.to_string(index=False, float_format="{:.3g}".format)


EXPERIMENT = Experiment(
    name="es7",
    default_iterations=2000,
    run=run_es7,
    write=write_es7,
    summary=summary_es7,
    steps=lambda cfg: len(LAMBERTIAN_HALF_POWER_DEG) + 1 + len(HEIGHTS_M) - 1,
    unit="case",
    inputs=("trajectory", "pattern"),
)
