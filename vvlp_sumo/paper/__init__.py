"""The survey's evaluation scenarios as runnable experiments (``vvlp-sumo paper ESn``).

* :mod:`.es1` - ES1, auto-digital versus DFT range on a 1-20 m straight track.
* :mod:`.es2` - ES2, all seven methods (plus ours) in the lane-change scenario.
* :mod:`.es3` - ES3, CRLB validation at static parallel points, fog at night.
* :mod:`.es4` - ES4, operational range heat maps over a 6 m x 14 m grid.
* :mod:`.es5` - ES5, a recorded collision threat (INTERACTION tracks) in 8 weather x daylight.
* :mod:`.es6` - ES6, platooning at 0.25x-4x speed (mobility-induced error).
* :mod:`.es7` - ES7, TX patterns (Lambertian 20/35/50 deg, measured) and TX height offsets.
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
    "es5": "recorded collision threat (INTERACTION), 8 weather x daylight",
    "es6": "platooning speeds 0.25x-4x",
    "es7": "TX patterns and heights",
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
    #: the command's extra inputs this experiment takes (``--tracks``, ``--trajectory``, ...),
    #: passed to ``run`` as keyword arguments
    inputs: tuple[str, ...] = ()
    #: inputs it cannot run without, and the one-line message that says so
    requires: tuple[str, ...] = ()
    needs: str = ""


def get_experiment(name: str) -> Experiment:
    """The experiment ``name`` (one-line error for an unknown one)."""
    if name not in EXPERIMENTS:
        raise VvlpError(f"unknown experiment {name!r}; expected one of {', '.join(EXPERIMENTS)}")
    return importlib.import_module(f"{__name__}.{name}").EXPERIMENT


def write_table_and_figure(
    out_dir,
    name: str,
    table: "pd.DataFrame",
    plot: Callable[["pd.DataFrame", Path], None],
    summaries: "dict[str, pd.DataFrame] | None" = None,
) -> list[Path]:
    """``DIR/name.csv``, ``DIR/name.png`` and ``DIR/name_<key>.csv`` per summary table (creating
    DIR); returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.csv", out / f"{name}.png"]
    table.to_csv(paths[0], index=False)
    plot(table, paths[1])
    for key, frame in (summaries or {}).items():
        paths.append(out / f"{name}_{key}.csv")
        frame.to_csv(paths[-1], index=False)
    return paths


def replay_table(
    traj,
    cfg,
    methods: list[str],
    iterations: int,
    seed: int,
    tracked_methods: tuple[str, ...] = (),
    **labels,
) -> "pd.DataFrame":
    """One relative-trajectory replay (:func:`vvlp_sumo.relative.replay`) as the experiments'
    long table: per method (and ``<method>_tracked`` for ``tracked_methods``, no CRLB) and
    estimate, the survey's std and mean of the error, sqrt(CRLB), the mean of the max error over
    the following period and the valid share; ``labels`` become constant columns (first)."""
    import numpy as np
    import pandas as pd

    from .. import metrics
    from ..positioning import get_methods
    from ..relative import replay, survey_metric, tracked

    result = replay(traj, cfg, get_methods(",".join(methods)), iterations, seed)
    for name in tracked_methods:
        xt, yt, max_err = tracked(result, name)
        result.fixes[f"{name}_tracked"] = (xt, yt, result.fixes[name][2])
        result.max_error_m[f"{name}_tracked"] = max_err
        result.crlb_xy_m2[f"{name}_tracked"] = np.full_like(result.crlb_xy_m2[name], np.nan)
    rows = []
    for name in result.fixes:
        std, mean, valid = survey_metric(result, name)
        rows.append(
            pd.DataFrame(
                {
                    "preset": cfg.preset,
                    **labels,
                    "method": name,
                    "estimate": np.arange(result.t_estimate_s.size),
                    "t_window_start_s": result.t_window_start_s,
                    "t_reference_s": result.t_estimate_s,
                    "std_m": std,
                    "mean_m": mean,
                    "sqrt_crlb_m": np.sqrt(result.crlb_xy_m2[name].sum(-1)),
                    "mean_max_error_m": metrics.nan_quiet(np.nanmean, result.max_error_m[name], axis=0),
                    "valid_share": valid,
                    "iterations": iterations,
                }
            )
        )
    return pd.concat(rows, ignore_index=True), result
