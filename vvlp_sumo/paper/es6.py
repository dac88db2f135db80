"""ES6: the hybrid (and our fused and tracked methods) on a platooning trajectory at 0.25x, 0.5x,
1x, 2x and 4x speed (survey Section IV, ES6): the mobility-induced error grows with speed, the
noise does not.

The trajectory: ``--trajectory FILE.npz`` (the survey's format, e.g. its
``generated_platooning.npz``, 1 kHz, TX separation from the file's lights) or by default our SUMO
platoon scenario (:mod:`.platoon_track`). A speed factor f replays the same path f times faster
(the samples at f kHz): the TX positions along the path are the same, so the channel noise is,
while the relative velocity, and with it the lag of every finite-rate estimate, scales with f.
Conditions (:data:`CONDITIONS`): under ``survey2023`` clear, day with indirect sun, as the
survey's runs had them; under ``physics`` clear, night (the survey's text does not state them;
night isolates the mobility effect from sunlight noise); 500 iterations (survey).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import pandas as pd

from ..config import Config
from ..errors import VvlpError
from ..relative import RelativeTrajectory
from . import Experiment, conditions_of, replay_table, with_path_index, write_table_and_figure

SPEED_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
#: how the tables name the default trajectory
PLATOON_LABEL = "SUMO platoon: p2 behind p1, 32.9-33.9 s"
METHODS = ("hybrid", "fused")
TRACKED_METHODS = ("hybrid", "fused")


#: The conditions of ES6 and ES7 per preset: the survey's runs (its notebooks) used clear
#: weather by day with indirect sun; ``physics`` keeps clear night, where the receiver noise is
#: lowest, so the mobility effect ES6 is about is least covered by sunlight's shot noise.
CONDITIONS = {"survey2023": ("clear", "indirect_sun"), "physics": ("clear", "night")}


def es6_config(cfg: Config) -> Config:
    """``cfg`` at its preset's ES6 / ES7 conditions (:data:`CONDITIONS`)."""
    weather, daylight = CONDITIONS.get(cfg.preset, CONDITIONS["physics"])
    return cfg.replace({"weather.condition": weather, "daylight.condition": daylight}, origin="ES6")


def load_trajectory(path: str | None) -> RelativeTrajectory:
    """The survey-format file at ``path``, or our SUMO platoon's trajectory."""
    if path is None:
        from .platoon_track import platoon_trajectory

        return platoon_trajectory()
    return RelativeTrajectory.from_npz(path)


def scaled(traj: RelativeTrajectory, factor: float) -> RelativeTrajectory:
    """The same path ``factor`` times faster."""
    return RelativeTrajectory(traj.tx_xyz_m, traj.heading_rad, traj.sample_rate_hz * factor, traj.rx_separation_m)


def run_es6(
    cfg: Config, iterations: int = 500, seed: int = 0, progress=None, trajectory: str | None = None
) -> pd.DataFrame:
    traj = load_trajectory(trajectory)
    source = Path(trajectory).name if trajectory else PLATOON_LABEL
    tables = []
    for f in SPEED_FACTORS:
        fast = scaled(traj, f)
        if fast.duration_s < 3 * cfg.timing.period_s():
            raise VvlpError(f"ES6: the trajectory lasts {traj.duration_s:g} s, too short for {f:g}x speed")
        run_cfg = es6_config(cfg)
        table = replay_table(
            fast,
            run_cfg,
            list(METHODS),
            iterations,
            seed,
            TRACKED_METHODS,
            trajectory=source,
            **conditions_of(run_cfg),
            speed_factor=f,
        )
        table = with_path_index(table, fast.sample_rate_hz).rename(columns={"t_reference_s": "t_s"})
        tables.append(table)
        if progress:
            progress(1)
    return pd.concat(tables, ignore_index=True)


def speed_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per method and speed: medians along the path of the mean (bias), std and mean max error,
    and the ratio of each to the next slower speed's. Only the stretch of path that every speed
    covers counts (a faster replay has fewer estimates and loses more of the path's end to the
    last window), and medians, not means: near the FoV edges a few estimates have stds 10-100x
    the rest, and the speeds sample those edges differently."""
    lo = table.groupby("speed_factor").path_index.min().max()
    hi = table.groupby("speed_factor").path_index.max().min()
    common = table[(table.path_index >= lo) & (table.path_index <= hi)]
    g = common.groupby(["method", "speed_factor"], sort=False)[["mean_m", "std_m", "mean_max_error_m"]].median()
    g = g.reset_index()
    for col in ("mean_m", "std_m", "mean_max_error_m"):
        g[f"{col}_ratio"] = g.groupby("method")[col].transform(lambda s: s / s.shift())
    return g


def write_es6(out_dir, table: pd.DataFrame) -> list[Path]:
    from ..report.es6_plot import plot_es6

    speeds = speed_summary(table)
    return write_table_and_figure(out_dir, "es6", table, partial(plot_es6, medians=speeds), {"speeds": speeds})


def summary_es6(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    s = speed_summary(table)
    s = s[s.method.isin(["hybrid", "hybrid_tracked", "fused"])]
    head = f"ES6 ({cfg.preset} preset, {iterations} iterations): medians along the path per speed factor [m]"
    return head + "\n" + s.to_string(index=False, float_format="{:.3g}".format)


EXPERIMENT = Experiment(
    name="es6",
    default_iterations=500,
    run=run_es6,
    write=write_es6,
    summary=summary_es6,
    steps=lambda cfg: len(SPEED_FACTORS),
    unit="speed",
    inputs=("trajectory",),
)
