"""Summary, episodes and figures of a SUMO run (``vvlp-sumo run`` writes them; ``vvlp-sumo report
DIR`` regenerates them from the run's parquet parts). Schema: docs/schema.md.

Memory does not grow with the run's length: the estimates are read one part at a time (only the
columns needed), errors are accumulated in fixed log-spaced histograms (quantiles to within half
a bin, 0.6 %), episodes are carried across parts and streamed to their parquet file, and the
error-versus-time figure reads back only the rows of the one pair it shows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..metrics import CM_LEVEL_M
from ..reasons import Reason
from ..recorder import RunData, read_run
from ..relation_names import RELATIONS
from ..style import method_colours

PAIR = ["ego", "target", "ego_face", "target_face"]
PAIR_KEYS = PAIR + ["method"]
#: Error histogram edges [m]: 1 um to 10 000 km, 200 bins per decade (a bin is 1.2 % wide).
BINS_PER_DECADE = 200
ERROR_EDGES_M = np.logspace(-6, 7, 13 * BINS_PER_DECADE + 1)
#: Distance bins of the error-versus-distance figure [m].
DISTANCE_BIN_M = 1.0
COLUMNS = PAIR_KEYS + ["time_s", "reason", "error_m", "max_error_m", "distance_m"]
CM_LABEL = f"{CM_LEVEL_M * 100:.0f} cm (cm-level)"
ERROR_LABEL = "paper's error: max over the following period [m]"
TX1_NOTE = "TX 1: the target's light on the ego's left as it sees it (survey Eq. 1)"


def _bin_index(values: np.ndarray) -> np.ndarray:
    """Bin of each value over ERROR_EDGES_M (below the first edge: bin 0, above the last: the last;
    the edges are log-spaced, so the bin is arithmetic on log10)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = (np.log10(values) + 6.0) * BINS_PER_DECADE
    return np.clip(np.nan_to_num(pos, nan=0.0, neginf=0.0), 0, len(ERROR_EDGES_M) - 2).astype(np.int64)


def _histogram(values: np.ndarray) -> np.ndarray:
    """Counts over ERROR_EDGES_M."""
    return np.bincount(_bin_index(values), minlength=len(ERROR_EDGES_M) - 1)


def _quantile(hist: np.ndarray, q: float) -> float:
    """Quantile q of a histogram over ERROR_EDGES_M (log-interpolated within its bin)."""
    total = hist.sum()
    if total == 0:
        return float("nan")
    cum = np.cumsum(hist)
    i = int(np.searchsorted(cum, q * total, side="left"))
    i = min(i, len(hist) - 1)
    below = cum[i] - hist[i]
    f = (q * total - below) / hist[i] if hist[i] else 0.5
    lo, hi = np.log(ERROR_EDGES_M[i]), np.log(ERROR_EDGES_M[i + 1])
    return float(np.exp(lo + np.clip(f, 0.0, 1.0) * (hi - lo)))


@dataclass
class MethodStats:
    """What the summary and figures need of one method, accumulated part by part."""

    rows: int = 0
    fixes: int = 0
    implausible: int = 0
    cm_level: int = 0
    error: np.ndarray = field(default_factory=lambda: np.zeros(len(ERROR_EDGES_M) - 1, np.int64))
    max_error: np.ndarray = field(default_factory=lambda: np.zeros(len(ERROR_EDGES_M) - 1, np.int64))
    by_distance: dict = field(default_factory=dict)  # distance bin -> max-error histogram

    def add(self, reason: np.ndarray, error_m: np.ndarray, max_error_m: np.ndarray, distance_m: np.ndarray) -> None:
        """One part's rows of this method (arrays over rows)."""
        self.rows += len(reason)
        self.implausible += int((reason == Reason.IMPLAUSIBLE).sum())
        ok = reason == Reason.OK
        self.fixes += int(ok.sum())
        err, max_err = error_m[ok], max_error_m[ok]
        self.error += _histogram(err[np.isfinite(err)])
        finite = np.isfinite(max_err)
        self.max_error += _histogram(max_err[finite])
        self.cm_level += int((max_err[finite] < CM_LEVEL_M).sum())
        bins = np.floor(distance_m[ok][finite] / DISTANCE_BIN_M).astype(np.int64)
        if bins.size:
            n_err = len(ERROR_EDGES_M) - 1
            lo = int(bins.min())
            counts = np.bincount(
                (bins - lo) * n_err + _bin_index(max_err[finite]), minlength=(bins.max() - lo + 1) * n_err
            )
            for i, h in enumerate(counts.reshape(-1, n_err)):
                if h.any():
                    self.by_distance.setdefault(lo + i, np.zeros(n_err, np.int64))[:] += h

    def row(self) -> dict:
        judged = self.max_error.sum()
        return {
            "pair_instants": self.rows,
            "availability": self.fixes / self.rows if self.rows else np.nan,
            "implausible_share": self.implausible / self.rows if self.rows else np.nan,
            "median_error_m": _quantile(self.error, 0.5),
            "p95_error_m": _quantile(self.error, 0.95),
            "median_max_error_m": _quantile(self.max_error, 0.5),
            "cm_level_share": self.cm_level / judged if judged else np.nan,
        }


#: Bits of each (pair, method) key field: ego and target vehicle numbers, the two faces, method.
_KEY_BITS = {"ego": 24, "target": 24, "ego_face": 1, "target_face": 1, "method": 8}


class EpisodeStream:
    """Continuous fix periods per (pair, method), from parts in time order: runs of consecutive
    OK rows (gaps of at most 1.5 periods), carried across parts, written as they close.

    Each (pair, method) is one int64 key over run-wide numbers of its vehicle ids, faces and
    method (the parts' categories are mapped once per part, not per row)."""

    def __init__(self, period_s: float, path: Path):
        self.period_s, self.path = period_s, path
        self.open: pd.DataFrame | None = None  # episodes that may continue into the next part
        self.writer: pq.ParquetWriter | None = None
        names = [Reason(i).name if i in Reason._value2member_map_ else str(i) for i in range(max(Reason) + 1)]
        self.reason_names = np.array(names, dtype=object)
        self.numbers: dict[str, dict[str, int]] = {k: {} for k in PAIR_KEYS}  # string -> run-wide number

    def _key(self, part: pd.DataFrame) -> np.ndarray:
        key = np.zeros(len(part), np.int64)
        for col, bits in _KEY_BITS.items():
            numbers = self.numbers[col]
            lut = np.array([numbers.setdefault(str(c), len(numbers)) for c in part[col].cat.categories], np.int64)
            if len(numbers) > 1 << bits:
                raise ValueError(f"more than {1 << bits} distinct {col} values")
            key = (key << bits) | lut[part[col].cat.codes.to_numpy()]
        return key

    def _columns(self, key: np.ndarray) -> dict[str, pa.DictionaryArray]:
        """The key fields back as dictionary-encoded string columns."""
        out, shift = {}, 0
        for col, bits in reversed(_KEY_BITS.items()):
            codes = ((key >> shift) & ((1 << bits) - 1)).astype(np.int32)
            out[col] = pa.DictionaryArray.from_arrays(pa.array(codes), pa.array(list(self.numbers[col])))
            shift += bits
        return {k: out[k] for k in PAIR_KEYS}

    def add(self, part: pd.DataFrame) -> np.ndarray:
        """Take one part (rows in any order); returns its rows' (pair, method) keys."""
        key = row_keys = self._key(part)
        t = part.time_s.to_numpy()
        order = np.lexsort((t, key))
        key, t = key[order], t[order]
        reason = part.reason.to_numpy()[order].astype(int)
        ok = reason == Reason.OK
        close = np.diff(t) <= 1.5 * self.period_s
        new_key = np.concatenate([[True], key[1:] != key[:-1]])
        last_of_key = np.concatenate([key[1:] != key[:-1], [True]])
        prev_ok = np.concatenate([[False], ok[:-1]])
        start = ok & (new_key | ~np.concatenate([[True], close]) | ~prev_ok)
        nxt_close = np.concatenate([close, [False]]) & ~last_of_key
        end = ok & ~(np.concatenate([ok[1:], [False]]) & nxt_close)  # a run's last row
        begins, ends = np.flatnonzero(start), np.flatnonzero(end)
        nxt_reason = np.concatenate([reason[1:], [0]])
        names = self.reason_names[np.clip(nxt_reason[ends], 0, len(self.reason_names) - 1)]
        runs = pd.DataFrame(
            {
                "key": key[begins],
                "begin_s": t[begins],
                "end_s": t[ends],
                "n_fixes": ends - begins + 1,
                "min_error_m": _run_reduce(np.fmin, part.error_m.to_numpy()[order], begins, ends),
                "max_error_m": _run_reduce(np.fmax, part.max_error_m.to_numpy()[order], begins, ends),
                "end_reason": np.where(nxt_close[ends], names, "LEFT_VIEW"),
                "open": last_of_key[ends],  # ends at its pair's last row here: may continue
                "at_first": new_key[begins],  # begins at its pair's first row here: may continue one
            }
        )
        runs = self._join_open(runs, key[new_key], t[new_key], reason[new_key])
        self._write(runs[~runs.open])
        self.open = runs[runs.open].reset_index(drop=True)
        return row_keys

    def _join_open(self, runs: pd.DataFrame, first_key, first_t, first_reason) -> pd.DataFrame:
        """Continue the episodes left open by the previous part: a run that starts at its pair's
        first row here, within 1.5 periods of the open episode's end, extends it; open episodes
        not continued end with that first row's reason, or LEFT_VIEW."""
        if self.open is None or self.open.empty:
            return runs
        op = self.open
        j = np.minimum(np.searchsorted(first_key, op.key.to_numpy()), len(first_key) - 1)
        seen = first_key[j] == op.key.to_numpy()
        close_to = seen & (first_t[j] - op.end_s.to_numpy() <= 1.5 * self.period_s)
        cont = close_to & (first_reason[j] == Reason.OK)
        # the continuation: the run of the same key that begins at the key's first row here
        cand = runs[runs.at_first]
        c_keys = cand.key.to_numpy()  # sorted: runs are in key order
        i = np.searchsorted(c_keys, op.key.to_numpy()[cont])
        rows = cand.index.to_numpy()[i]
        runs.loc[rows, "begin_s"] = op.begin_s.to_numpy()[cont]
        runs.loc[rows, "n_fixes"] += op.n_fixes.to_numpy()[cont]
        runs.loc[rows, "min_error_m"] = np.fmin(runs.min_error_m.to_numpy()[rows], op.min_error_m.to_numpy()[cont])
        runs.loc[rows, "max_error_m"] = np.fmax(runs.max_error_m.to_numpy()[rows], op.max_error_m.to_numpy()[cont])
        ended = op[~cont].copy()
        reasons = self.reason_names[np.clip(first_reason[j][~cont], 0, len(self.reason_names) - 1)]
        ended["end_reason"] = np.where(close_to[~cont], reasons, "LEFT_VIEW")
        ended["open"] = False
        return pd.concat([ended, runs], ignore_index=True) if len(ended) else runs

    def _write(self, closed: pd.DataFrame) -> None:
        if closed.empty:
            return
        cols = self._columns(closed.key.to_numpy()) | {
            c: pa.array(closed[c].to_numpy())
            for c in ("begin_s", "end_s", "n_fixes", "min_error_m", "max_error_m", "end_reason")
        }
        table = pa.table(cols)
        if self.writer is None:
            self.writer = pq.ParquetWriter(self.tmp, table.schema)
        self.writer.write_table(table)

    @property
    def tmp(self) -> Path:
        return self.path.with_name(self.path.name + ".tmp")

    def close(self) -> bool:
        """Close the episodes still open (the run ended: LEFT_VIEW) and move the file into place;
        False if there was no episode."""
        if self.open is not None and len(self.open):
            self._write(self.open.assign(end_reason="LEFT_VIEW"))
        if self.writer is None:
            return False
        self.writer.close()
        self.tmp.replace(self.path)
        return True


def _run_reduce(ufunc, values: np.ndarray, begins: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """ufunc over each run values[begin:end + 1] (NaN-aware for fmin / fmax)."""
    if not len(begins):
        return np.zeros(0)
    padded = np.append(values, np.nan)
    return ufunc.reduceat(padded, np.column_stack([begins, ends + 1]).ravel())[::2]


def _parts(run: RunData) -> list[Path]:
    return sorted((run.path / "estimates").glob("part-*.parquet"))


def _read_part(path: Path, columns: list[str]) -> pd.DataFrame:
    from ..errors import VvlpError

    try:
        return pd.read_parquet(path, columns=columns)
    except Exception as exc:  # pyarrow raises ArrowInvalid / OSError for a damaged file
        raise VvlpError(f"{path}: unreadable part ({type(exc).__name__}: {str(exc).splitlines()[0]})") from None


def write_report(out_dir: str | Path) -> tuple[str, list[Path]]:
    """Regenerate summary.md, episodes parquet and figures from a run folder."""
    t_start = time.perf_counter()
    run = read_run(out_dir)
    out, manifest, cfg = run.path, run.manifest, run.config
    methods = list(manifest.get("methods") or [])
    stats: dict[str, MethodStats] = {}
    pair_rows: dict[int, int] = {}  # pair key (a (pair, method) key without its method) -> OK rows
    episodes = EpisodeStream(cfg.timing.period_s(), out / "episodes.parquet")
    (out / "episodes.parquet").unlink(missing_ok=True)
    for path in _parts(run):
        part = _read_part(path, COLUMNS)
        reason = part.reason.to_numpy()
        values = [part[c].to_numpy() for c in ("error_m", "max_error_m", "distance_m")]
        codes = part.method.cat.codes.to_numpy()
        for code, name in enumerate(part.method.cat.categories):
            mine = codes == code
            if mine.any():
                stats.setdefault(str(name), MethodStats()).add(reason[mine], *(v[mine] for v in values))
        keys = episodes.add(part)
        pairs, n = np.unique(keys[reason == Reason.OK] >> _KEY_BITS["method"], return_counts=True)
        for k, c in zip(pairs.tolist(), n.tolist()):
            pair_rows[k] = pair_rows.get(k, 0) + c
    methods += [m for m in stats if m not in methods]
    paths = [out / "episodes.parquet"] if episodes.close() else []
    colours = method_colours(methods)
    paths += _figures(run, stats, pair_rows, episodes, methods, colours, out)
    text = _summary_text(manifest, cfg, stats, methods, time.perf_counter() - t_start)
    if manifest.get("availability") and (out / "relations").is_dir():
        more, av_paths = _availability(out, manifest)
        text += more
        paths += av_paths
    if manifest.get("warnings") and (out / "relations").is_dir() and manifest.get("status") == "complete":
        from ..safety.episodes import parse_thresholds
        from .warnings_report import write_warnings_report

        more, w_paths = write_warnings_report(out, parse_thresholds(manifest["warnings"]))
        text += more
        paths += w_paths
    if (out / "control.parquet").is_file():
        from .control_report import write_control_report

        more, c_paths = write_control_report(out)
        text += more
        paths += c_paths
    (out / "summary.md").write_text(text)
    return text, [out / "summary.md"] + paths


def _availability(out: Path, manifest: dict) -> tuple[str, list[Path]]:
    """The run's fleet availability (docs/availability.md): the text (per relation and method,
    each relation's share of the relation-instants, what lies outside the relative-position map,
    per road class for one method) and its tables and map figure (per road class, per map cell)."""
    from ..study import availability as av
    from ..study.run_tables import MAP_DX_BINS_M, MAP_DY_BINS_M
    from .cell_map import cells_figure

    table, sample_s = av.run_availability(out)
    for name in ("availability_road.parquet", "availability_cells.parquet", "availability_cells.png"):
        (out / name).unlink(missing_ok=True)  # no stale table or figure of an earlier report
    if len(table) == 0:
        return (
            "\nAvailability (--availability): no vehicle had a relation"
            " (leader, follower, neighbour, oncoming, crossing)\n",
            [],
        )
    fmt = "{:.3g}".format
    method = "hybrid" if "hybrid" in set(table["method"].astype(str)) else str(table["method"].iloc[0])
    one = table[table["method"].astype(str) == method]
    share = one["relation"].astype(str).value_counts(normalize=True)
    outside = (
        (one["dx_m"] < MAP_DX_BINS_M[0])
        | (one["dx_m"] >= MAP_DX_BINS_M[-1])
        | (one["dy_m"] < MAP_DY_BINS_M[0])
        | (one["dy_m"] >= MAP_DY_BINS_M[-1])
    ).mean()
    road, cells = av.per_road_class(table), av.per_cell(table)
    paths = [out / "availability_road.parquet", out / "availability_cells.parquet"]
    road.to_parquet(paths[0], index=False)
    cells.to_parquet(paths[1], index=False)
    if manifest.get("net_file"):
        from ..cosim.network import lane_shapes
        from .study_report import pooled

        mine = pooled(cells[cells["method"].astype(str) == method], ["cell_x_m", "cell_y_m"])
        title = f"{method}: availability per {av.CELL_M:g} m cell of the ego's position, all relations pooled"
        paths.append(
            cells_figure(mine, lane_shapes(manifest["net_file"]), av.CELL_M, title, out / "availability_cells.png")
        )
    by_road = road[road["method"].astype(str) == method].drop(columns="method")
    return (
        f"\nAvailability (--availability; shares of relation-instants sampled every {sample_s:g} s; cm-level:\n"
        "a fix with predicted std + mobility-induced error < 10 cm; docs/availability.md):\n\n"
        f"```\n{av.fleet_summary(table).to_string(index=False, float_format=fmt)}\n```\n\n"
        "Relation-instants: "
        + ", ".join(f"{r} {100 * share.get(r, 0.0):.1f} %" for r in RELATIONS)
        + f" ({len(one)}); outside the relative-position map (|dx|, |dy| up to 70 m): {100 * outside:.2f} %\n\n"
        f"{method} per road class of the ego's edge (availability_road.parquet; per {av.CELL_M:g} m map cell:\n"
        "availability_cells.parquet, availability_cells.png):\n\n"
        f"```\n{by_road.to_string(index=False, float_format=fmt)}\n```\n"
    ), paths


def _why_empty(manifest: dict) -> str:
    """Why a run has no estimates, from what its manifest recorded."""
    begin, end = manifest.get("begin_s", 0.0), manifest.get("sim_time_s", float("nan"))
    if manifest.get("status") == "failed":
        return f"the run failed: {manifest.get('error', 'see its error message')}"
    if manifest.get("status") == "interrupted" and not manifest.get("rows", {}).get("estimates"):
        return "the run was interrupted before any estimate was written (resume it with vvlp-sumo resume)"
    if not end >= begin:
        return "the VLP span lies outside the scenario: SUMO's simulation ended before --begin"
    if manifest.get("vehicles_seen", 1) == 0:
        return "no vehicle was on the road during the VLP span (before its traffic starts or after it ends: --begin?)"
    if manifest.get("equipped_vehicles", 1) == 0:
        return (
            "no equipped vehicle (penetration 0, every vehicle has vlp.equipped=false, or only classes without "
            "lights: trains, trams, bicycles, ...; a vType's param vlp.lightCount gives them lights, "
            "docs/real_networks.md)"
        )
    return "no pair of equipped vehicles was in view (range, field of view, facing faces, occlusion)"


def _summary_text(manifest: dict, cfg, stats: dict, methods: list[str], report_s: float) -> str:
    begin = manifest.get("vlp_begin_s", manifest.get("begin_s", float("nan")))
    end = manifest.get("vlp_end_s", manifest.get("sim_time_s", float("nan")))
    wall = manifest.get("wall_s", {})
    sumo_s, vlp_s = wall.get("sumo", float("nan")), wall.get("vlp", float("nan"))
    resumed = bool(manifest.get("resumed_unix_s"))
    span = "the last span (the run was resumed: SUMO and VLP since the resume)" if resumed else "the run"
    rate = (end - begin) / (sumo_s + vlp_s) if (sumo_s + vlp_s) > 0 and not resumed else float("nan")
    lines = [
        f"# vvlp-sumo run: {manifest.get('sumocfg', '?')}",
        "",
        f"status: {manifest.get('status')}; VLP from {begin:.1f} s to {end:.1f} s of SUMO time"
        + (" (the recording's span)" if manifest.get("span") == "recorded" else "")
        + "; "
        f"preset {cfg.preset}, {cfg.weather.condition} weather, "
        f"{cfg.daylight.condition.replace('_', ' ')}; seed {manifest.get('seed')}",
        "",
        f"mean face pairs in view per VLP instant {manifest.get('mean_pairs_per_instant', float('nan')):.1f} "
        f"({span}); wall time of {span}: SUMO {sumo_s:.1f} s, VLP {vlp_s:.1f} s"
        + (f" ({rate:.2g} simulated s per wall s)" if np.isfinite(rate) else "")
        + f"; report {report_s:.1f} s",
        "",
    ]
    if manifest.get("replay"):
        pairs = manifest.get("pairs_file")
        lines += [
            f"recorded trajectories replayed exactly from {manifest['replay']}"
            + (f"; only the pairs listed in {pairs} were evaluated" if pairs else ""),
            "",
        ]
    if not stats:
        lines.append(f"No estimates: {_why_empty(manifest)}. No figures were drawn.")
    else:
        table = pd.DataFrame([stats[m].row() for m in methods if m in stats], index=[m for m in methods if m in stats])
        table.index.name = "method"
        lines += [
            "Per method, whole run (availability: share of pair-instants in view with a fix; implausible:",
            "fixes outside what the receiver can see, kept in the tables but not counted; errors of the fixes;",
            f"cm-level share: fixes whose max error over the following period is < {CM_LEVEL_M * 100:.0f} cm):",
            "",
            "```",
            table.to_string(float_format="{:.3g}".format),
            "```",
        ]
    return "\n".join(lines) + "\n"


#: Figure margins (fractions of the figure) that fit the two-line titles and the axis labels.
#: figure margins (fixed: a layout engine costs ~40 % of the drawing); the legend stands in the
#: right margin, off the data
_MARGINS = {"left": 0.09, "right": 0.76, "bottom": 0.11, "top": 0.87}
_FIGSIZE = (9, 4.5)
#: the panels of the error-versus-time figure: the survey's method families, then ours (fused,
#: tracked and registered methods)
FAMILIES = {
    "direct": ("direct_bearing", "direct_range", "hybrid"),
    "differential": ("differential_bearing", "differential_range"),
    "running": ("running_bearing", "running_range"),
}


def _legend_outside(ax) -> None:
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _finish(fig, ax, path: Path, paths: list[Path]) -> None:
    ax.grid(True, which="major", alpha=0.3)
    _legend_outside(ax)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths.append(path)


def _figures(
    run: RunData, stats: dict, pair_rows: dict, episodes: EpisodeStream, methods: list[str], colours: dict, out: Path
) -> list[Path]:
    paths: list[Path] = []
    for name in ("error_cdf.png", "error_vs_distance.png", "error_vs_time.png"):
        (out / name).unlink(missing_ok=True)  # a report without fixes leaves no stale figure
    drawn = [m for m in methods if m in stats and stats[m].max_error.sum()]
    if not drawn:
        return paths
    fig, ax = plt.subplots(figsize=_FIGSIZE)
    fig.subplots_adjust(**_MARGINS)
    for m in drawn:
        h = stats[m].max_error
        cdf = np.cumsum(h) / h.sum()
        keep = slice(int(np.argmax(h > 0)), int(len(h) - np.argmax(h[::-1] > 0)))  # the occupied span
        ax.semilogx(ERROR_EDGES_M[1:][keep], cdf[keep], color=colours[m], label=m.replace("_", " "))
    ax.axvline(CM_LEVEL_M, color="orange", lw=1, ls="--", label=CM_LABEL)
    ax.set(xlabel=ERROR_LABEL, ylabel="CDF over the fixes", title=f"Error CDF per method\n{TX1_NOTE}")
    _finish(fig, ax, out / "error_cdf.png", paths)

    fig, ax = plt.subplots(figsize=_FIGSIZE)
    fig.subplots_adjust(**_MARGINS)
    for m in drawn:
        bins = sorted(stats[m].by_distance)
        med = [_quantile(stats[m].by_distance[b], 0.5) for b in bins]
        x = (np.array(bins) + 0.5) * DISTANCE_BIN_M
        ax.semilogy(x, med, marker=".", color=colours[m], label=m.replace("_", " "))
    ax.axhline(CM_LEVEL_M, color="orange", lw=1, ls="--", label=CM_LABEL)
    ax.set(
        xlabel="distance from RX 1 to TX 1 [m]",
        ylabel="median " + ERROR_LABEL,
        title=f"Error versus distance\n{TX1_NOTE}",
    )
    _finish(fig, ax, out / "error_vs_distance.png", paths)

    top_keys = [k for k, _ in sorted(pair_rows.items(), key=lambda kv: -kv[1])[:1]]
    if top_keys:
        paths.append(_error_vs_time(run, episodes, top_keys[0], drawn, colours, out / "error_vs_time.png"))
    return paths


def _error_vs_time(run: RunData, episodes: EpisodeStream, key: int, drawn: list[str], colours: dict, path: Path):
    """The paper's error over time of the pair in view longest (most OK rows), one panel per
    method family (:data:`FAMILIES`, then the others), so that no panel holds more than a few
    lines; only this pair's rows are read back."""
    bits = _KEY_BITS["method"]
    names = episodes._columns(np.array([key], np.int64) << bits)
    pair = tuple(str(names[k][0]) for k in PAIR)
    sel = []
    for part_path in _parts(run):
        part = _read_part(part_path, PAIR_KEYS + ["time_s", "max_error_m", "reason"])
        mask = (episodes._key(part) >> bits == key) & (part.reason.to_numpy() == Reason.OK)
        sel.append(part[mask].assign(method=lambda f: f.method.astype(str)))
    rows = pd.concat(sel, ignore_index=True)
    known = {m for group in FAMILIES.values() for m in group}
    panels = [(f, [m for m in drawn if m in group]) for f, group in FAMILIES.items()]
    panels.append(("fused, tracked\nand others", [m for m in drawn if m not in known]))
    panels = [(f, ms) for f, ms in panels if ms]
    height = 1.9 * len(panels) + 1.1
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, height), sharex=True, squeeze=False)
    fig.subplots_adjust(left=0.1, right=0.76, bottom=0.5 / height, top=1 - 0.8 / height, hspace=0.2)
    for ax, (family, members) in zip(axes[:, 0], panels):
        lo, hi = CM_LEVEL_M / 10, CM_LEVEL_M * 2  # at least the decade below the cm-level line
        for m in members:
            g = rows[rows.method == m].sort_values("time_s")
            if len(g):
                ax.semilogy(g.time_s, g.max_error_m, lw=0.8, color=colours[m], label=m.replace("_", " "))
                lo, hi = min(lo, g.max_error_m.min()), max(hi, g.max_error_m.max())
        ax.set_ylim(lo / 1.3, hi * 1.3)
        ax.axhline(CM_LEVEL_M, color="orange", lw=1, ls="--", label=CM_LABEL)
        ax.set_ylabel(f"{family}\nerror [m]", fontsize=8)
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # decades only: the labels fit
        ax.grid(True, which="major", alpha=0.3)
        _legend_outside(ax)
    axes[-1, 0].set_xlabel("SUMO time t [s]")
    fig.suptitle(
        "Paper's error (max over the following period) versus time, the pair in view longest:\n"
        f"{pair[0]} ({pair[2]}) sees {pair[1]} ({pair[3]}); {TX1_NOTE}",
        fontsize=9,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
