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


#: Monte-Carlo iterations per chunk: the experiments hold one chunk's draws at a time, so their
#: memory does not grow with ``--iterations`` (measured: docs/performance.md)
CHUNK_ITERATIONS = 100


def chunk_sizes(iterations: int) -> list[int]:
    """``iterations`` split into chunks of at most CHUNK_ITERATIONS."""
    return [min(CHUNK_ITERATIONS, iterations - start) for start in range(0, iterations, CHUNK_ITERATIONS)]


def chunk_seeds(iterations: int, seed: int) -> list[tuple[int, int]]:
    """(iterations, seed) per chunk: the first chunk draws with ``seed`` itself (so a run of at
    most CHUNK_ITERATIONS draws what an unchunked one did), chunk k > 0 with a seed derived from
    (seed, k)."""
    import numpy as np

    sizes = chunk_sizes(iterations)
    return [
        (n, seed if k == 0 else int(np.random.SeedSequence([seed, k]).generate_state(1)[0]))
        for k, n in enumerate(sizes)
    ]


def conditions_of(cfg) -> dict[str, str]:
    """The weather and daylight of ``cfg``, as a table's label columns."""
    return {"weather": cfg.weather.condition, "daylight": cfg.daylight.condition}


def with_path_index(table: "pd.DataFrame", sample_rate_hz: float) -> "pd.DataFrame":
    """``table`` with ``path_index`` before ``method``: where along the path an estimate lies
    (the survey's x axis), the trajectory sample at the window's start."""
    import numpy as np

    table.insert(
        table.columns.get_loc("method"), "path_index", np.round(table.t_window_start_s * sample_rate_hz).astype(int)
    )
    return table


def replay_table(
    traj,
    cfg,
    methods: list[str],
    iterations: int,
    seed: int,
    tracked_methods: tuple[str, ...] = (),
    on_chunk=None,
    **labels,
) -> "pd.DataFrame":
    """Relative-trajectory replays (:func:`vvlp_sumo.relative.replay`, in chunks of
    CHUNK_ITERATIONS iterations) as the experiments' long table: per method (and
    ``<method>_tracked`` for ``tracked_methods``, no CRLB) and estimate, the survey's std and
    mean of the error, sqrt(CRLB), the mean of the max error over the following period, the
    valid share and the share of iterations whose trilateration had no intersection
    (NO_INTERSECTION: the std is over the valid fixes only); ``labels`` become constant columns
    (first). ``on_chunk(result)``: called with each chunk's
    :class:`vvlp_sumo.relative.ReplayResult` (e.g. ES5's warnings)."""
    import numpy as np
    import pandas as pd

    from ..metrics import SurveyStats
    from ..positioning import get_methods
    from ..relative import replay

    estimators = get_methods(",".join([*methods, *(f"{name}_tracked" for name in tracked_methods)]))
    from ..reasons import Reason

    stats, max_sum, max_count, no_meet, first = {}, {}, {}, {}, None
    for n, s in chunk_seeds(iterations, seed):
        result = replay(traj, cfg, estimators, n, s)
        first = first or result
        if on_chunk is not None:
            on_chunk(result)
        for name, (x, y, reason) in result.fixes.items():
            stats.setdefault(name, SurveyStats()).add(x - result.truth_xy_m[:, 0], y - result.truth_xy_m[:, 1])
            no_meet[name] = no_meet.get(name, 0) + np.sum(reason == Reason.NO_INTERSECTION, axis=0)
            err = result.max_error_m[name]
            max_sum[name] = max_sum.get(name, 0.0) + np.nansum(err, axis=0)
            max_count[name] = max_count.get(name, 0) + np.sum(np.isfinite(err), axis=0)
    rows = []
    for name, st in stats.items():
        std, mean = st.std_mean()
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_max = np.where(max_count[name] > 0, max_sum[name] / max_count[name], np.nan)
        rows.append(
            pd.DataFrame(
                {
                    "preset": cfg.preset,
                    **labels,
                    "method": name,
                    "estimate": np.arange(first.t_estimate_s.size),
                    "t_window_start_s": first.t_window_start_s,
                    "t_reference_s": first.t_estimate_s,
                    "std_m": std,
                    "mean_m": mean,
                    "sqrt_crlb_m": np.sqrt(first.crlb_xy_m2[name].sum(-1)),
                    "mean_max_error_m": mean_max,
                    "valid_share": st.valid_share(),
                    "no_intersection_share": no_meet[name] / iterations,
                    "iterations": iterations,
                }
            )
        )
    return pd.concat(rows, ignore_index=True)
