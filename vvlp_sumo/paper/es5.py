"""ES5: the hybrid (and our fused and tracked methods) in a recorded collision threat, under the
survey's 8 weather x daylight conditions (survey Section IV, ES5).

The survey used INTERACTION's DR_DEU_Merging_MT: vehicle 25 (ego) following 24 (target) as 24
brakes while merging, the first 1.5 s of the frames the two share (42.2-43.7 s). The dataset is
released on request (interaction-dataset.com) and never shipped here: pass your copy with
``--tracks FILE.csv --ego ID --target ID [--start-ms T --end-ms T]`` (any INTERACTION-format
file, docs/interaction.md); without ``--end-ms`` the window is the first 1.5 s from
``--start-ms`` (or the pair's first common frame).

The recorded 10 Hz box centres and headings of both vehicles are interpolated to 1 kHz (heading
unwrapped), turned into lights (front bumper = centre + L/2 along the heading; lights at 1.1 m,
0.15 m in from the sides, as in SUMO runs) and put into the ego's front receiver frame
(:func:`vvlp_sumo.relative.from_vehicles`, ``positioning.recorded_pair_frame``): under
``physics`` by the rigid transform of each instant (translation to the ego's RX 1 and rotation
by the ego's heading); under ``survey2023`` as the survey's code did, the world-frame
differences taken as receiver-frame coordinates (no rotation by the ego's ~4 deg yaw); the
100 Hz estimates replay that (ES2's pipeline).
Conditions: clear and rain at night, indirect and direct sun; fog at night and indirect sun (the
survey leaves out fog with direct sun); 500 iterations (survey).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..config import Config
from ..errors import VvlpError
from ..geometry import Vehicles
from ..relative import RelativeTrajectory, from_vehicles
from ..safety.episodes import parse_thresholds
from ..safety.replay_warnings import ReplayWarnings
from . import Experiment, conditions_of, replay_table, write_table_and_figure

CONDITIONS = (
    ("clear", "night"),
    ("clear", "indirect_sun"),
    ("clear", "direct_sun"),
    ("rain", "night"),
    ("rain", "indirect_sun"),
    ("rain", "direct_sun"),
    ("fog", "night"),
    ("fog", "indirect_sun"),
)
METHODS = ("hybrid", "fused")
TRACKED_METHODS = ("hybrid", "fused")
SAMPLE_RATE_HZ = 1000.0
#: ES5 as a warning case: SSM's default TTC threshold (docs/warnings.md)
WARNING = parse_thresholds("ttc<3.0")[0]
#: The survey's ES5 window: the first 1.5 s of the frames the pair shares (DR_DEU_Merging_MT,
#: vehicles 24 and 25: 42.2-43.7 s); --end-ms sets another end.
WINDOW_S = 1.5
#: lights of the recorded vehicles (as SUMO runs: vvlp_sumo.cosim.runner defaults)
LIGHT_HEIGHT_M, LIGHT_INSET_M = 1.1, 0.15
NEEDS = (
    "es5 needs a recorded collision threat: --tracks FILE.csv --ego ID --target ID [--start-ms T --end-ms T] "
    "(the survey: INTERACTION DR_DEU_Merging_MT, ego 25 following target 24, the first 1.5 s of the frames "
    "both have, 42.2-43.7 s; without --end-ms the first 1.5 s from --start-ms or the pair's first frame; "
    "the dataset is released on request at interaction-dataset.com)"
)


def _track(table: pd.DataFrame, agent: str, path: str) -> pd.DataFrame:
    g = table[table.agent == agent]
    if g.empty:
        raise VvlpError(f"{path}: no track {agent!r} (tracks: {', '.join(sorted(table.agent.unique())[:20])})")
    return g


def _vehicles(g: pd.DataFrame, t_s: np.ndarray) -> Vehicles:
    """The track's poses at ``t_s`` (linear between samples; heading unwrapped) as SUMO-style
    poses: front bumper and angle clockwise from north."""
    psi = np.interp(t_s, g.t_s, np.unwrap(g.psi_rad.to_numpy()))
    x, y = np.interp(t_s, g.t_s, g.x_m), np.interp(t_s, g.t_s, g.y_m)
    half = 0.5 * float(g.length_m.iloc[0])
    n = t_s.size
    return Vehicles(
        x + half * np.cos(psi),
        y + half * np.sin(psi),
        np.pi / 2 - psi,
        np.full(n, float(g.length_m.iloc[0])),
        np.full(n, float(g.width_m.iloc[0])),
        np.full(n, LIGHT_HEIGHT_M),
        np.full(n, LIGHT_INSET_M),
    )


def recorded_trajectory(
    tracks: str,
    ego: str,
    target: str,
    start_ms: int | None = None,
    end_ms: int | None = None,
    frame: str = "rigid",
) -> RelativeTrajectory:
    """The target's tail lights in the ego's front receiver frame (:func:`from_vehicles` with
    ``frame``) over the samples both have in [``start_ms``, ``end_ms``]; without ``end_ms`` the
    first :data:`WINDOW_S` of them (the survey's window)."""
    from ..interaction_tracks import read_tracks

    t = read_tracks([tracks]).select(None, start_ms, end_ms).table
    e, g = _track(t, str(ego), tracks), _track(t, str(target), tracks)
    t0, t1 = max(e.t_s.min(), g.t_s.min()), min(e.t_s.max(), g.t_s.max())
    if end_ms is None:
        t1 = min(t1, t0 + WINDOW_S)
    if not t1 - t0 >= 0.1:
        raise VvlpError(f"{tracks}: tracks {ego} and {target} share less than one 100 ms frame in the interval")
    times = t0 + np.arange(int(round((t1 - t0) * SAMPLE_RATE_HZ)) + 1) / SAMPLE_RATE_HZ
    return from_vehicles(_vehicles(e, times), _vehicles(g, times), SAMPLE_RATE_HZ, frame)


def run_es5(
    cfg: Config,
    iterations: int = 500,
    seed: int = 0,
    progress=None,
    tracks: str | None = None,
    ego: str | None = None,
    target: str | None = None,
    start_ms: int | None = None,
    end_ms: int | None = None,
) -> pd.DataFrame:
    if tracks is None or ego is None or target is None:
        raise VvlpError(NEEDS)
    traj = recorded_trajectory(tracks, ego, target, start_ms, end_ms, cfg.positioning.recorded_pair_frame)
    if not np.any(traj.tx_xyz_m[:, 0, 1] > 0):
        raise VvlpError(f"{tracks}: track {target} is never ahead of track {ego}: not a following pair")
    source = f"{Path(tracks).name}: {ego} follows {target}"
    tables = []
    for weather, daylight in CONDITIONS:
        run_cfg = cfg.replace({"weather.condition": weather, "daylight.condition": daylight}, origin="ES5")
        warnings = ReplayWarnings(WARNING)
        table = replay_table(
            traj,
            run_cfg,
            list(METHODS),
            iterations,
            seed,
            TRACKED_METHODS,
            on_chunk=warnings.add,
            trajectory=source,
            condition=f"{weather}, {daylight.replace('_', ' ')}",
            **conditions_of(run_cfg),
        )
        table = _with_warnings(table, warnings)
        tables.append(table.rename(columns={"t_reference_s": "t_s"}))
        if progress:
            progress(1)
    return pd.concat(tables, ignore_index=True)


def _with_warnings(table: pd.DataFrame, warnings: ReplayWarnings) -> pd.DataFrame:
    """The replay table with each method's warning columns (:class:`ReplayWarnings`)."""
    parts = []
    for method, g in table.groupby("method", sort=False):
        cols = warnings.columns(method)
        parts.append(g.assign(**{k: (v[g["estimate"].to_numpy()] if np.ndim(v) else v) for k, v in cols.items()}))
    return pd.concat(parts).loc[table.index]


def warning_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per condition and method: the share of iterations whose fixes warned of each true TTC
    < 3 s episode (within 0.5 s before its onset to its end), the false warnings per iteration
    and the median lead-time error [s] (docs/warnings.md)."""
    cols = ["threat_detected_share", "false_warnings_per_iteration", "lead_time_median_s"]
    out = table.groupby(["condition", "method"], sort=False)[cols].first().reset_index()
    return out.assign(min_ttc_true_s=table.groupby(["condition", "method"], sort=False)["ttc_true_s"].min().to_numpy())


def condition_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per condition and method: medians along the track of the std and the mean error, the
    share of estimates at cm-level (std + mean < 10 cm) and the mean valid share."""
    from ..metrics import CM_LEVEL_M

    g = table.assign(cm=(table.std_m + table.mean_m) < CM_LEVEL_M)
    out = g.groupby(["condition", "method"], sort=False).agg(
        median_std_m=("std_m", "median"),
        median_mean_m=("mean_m", "median"),
        cm_share=("cm", "mean"),
        valid_share=("valid_share", "mean"),
    )
    return out.reset_index()


def write_es5(out_dir, table: pd.DataFrame) -> list[Path]:
    from ..report.es5_plot import plot_es5

    summaries = {"conditions": condition_summary(table), "warnings": warning_summary(table)}
    return write_table_and_figure(out_dir, "es5", table, plot_es5, summaries)


def summary_es5(table: pd.DataFrame, cfg: Config, iterations: int) -> str:
    s = condition_summary(table)
    s = s[s.method == "hybrid"].drop(columns="method")
    head = (
        f"ES5 ({cfg.preset} preset, {iterations} iterations, {table.trajectory.iloc[0]}): "
        "hybrid, medians along the track [m]"
    )
    w = warning_summary(table)
    lowest = float(w["min_ttc_true_s"].min())
    warn_head = (
        f"\nES5 as a warning case (TTC < {WARNING.value:g} s; lowest true TTC {lowest:.2f} s): "
        + (
            "share of iterations warned of the threat, false warnings per iteration, median lead-time error [s]"
            if np.isfinite(w["threat_detected_share"]).any()
            else "no true episode in this window; false warnings per iteration"
        )  # fmt: skip
    )
    w = w.pivot(index="condition", columns="method", values=["threat_detected_share", "false_warnings_per_iteration"])
    return (
        head
        + "\n"
        + s.to_string(index=False, float_format="{:.3g}".format)
        + warn_head
        + "\n"
        + w.to_string(float_format="{:.3g}".format)
    )


EXPERIMENT = Experiment(
    name="es5",
    default_iterations=500,
    run=run_es5,
    write=write_es5,
    summary=summary_es5,
    steps=lambda cfg: len(CONDITIONS),
    unit="condition",
    inputs=("tracks", "ego", "target", "start_ms", "end_ms"),
    requires=("tracks", "ego", "target"),
    needs=NEEDS,
)
