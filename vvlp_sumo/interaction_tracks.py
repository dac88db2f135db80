"""Reader of INTERACTION-dataset track files: one tidy per-agent time series, or a one-line error.

Layouts (the dataset's documentation and devkit; ``../shared/data/README.md`` sums them up):

- recorded track files ``vehicle_tracks_NNN.csv``: ``track_id, frame_id, timestamp_ms,
  agent_type, x, y, vx, vy, psi_rad, length, width`` (11 columns);
- pedestrian files ``pedestrian_tracks_NNN.csv``: the first 8 of those (no heading, no size;
  track ids are strings such as ``P1``);
- the v1.2 prediction layout: a leading ``case_id`` (written as a float) before the 11 columns;
  every case has its own clock, and pedestrian rows leave ``psi_rad, length, width`` empty;
- older segmented files with an extra ``agent_role`` column (ignored).

Units and frame: x, y [m] are the box centre in the map frame, vx, vy [m/s], psi_rad [rad]
counter-clockwise from +x in (-pi, pi], length, width [m], 10 Hz frames with
``timestamp_ms = 100 * frame_id``.

Validation names the file, the line (1 = header) and the column: missing columns, a wrong number
of fields, non-numeric values, duplicate (case, track, frame) rows, timestamps that are not
``100 * frame_id``, time not increasing along a track, psi outside (-pi, pi] (by more than the
rounding of the printed value), non-positive sizes, coordinates beyond ``MAX_COORDINATE_M`` and
velocities beyond ``MAX_VELOCITY_M_S`` (no road frame is that large: a unit or column mix-up).
Jumps implying impossible speeds are warnings, not errors (recordings have glitches; the replay
keeps them).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import VvlpError

VEHICLE_COLUMNS = (
    "track_id",
    "frame_id",
    "timestamp_ms",
    "agent_type",
    "x",
    "y",
    "vx",
    "vy",
    "psi_rad",
    "length",
    "width",
)
PEDESTRIAN_COLUMNS = VEHICLE_COLUMNS[:8]
#: the dataset's frame period [ms] (10 Hz: timestamp_ms = 100 * frame_id)
FRAME_MS = 100
#: agent types that carry no lights (kept as occluders, see docs/interaction.md)
PEDESTRIAN_TYPES = ("pedestrian/bicycle", "pedestrian", "bicycle")
#: A displacement faster than this between two samples is reported as a jump [m/s] (the same
#: bound as the plugin's "a vehicle that moved faster jumped": 360 km/h, above any road vehicle).
MAX_PLAUSIBLE_SPEED_M_S = 100.0
#: Largest |x|, |y| accepted [m]: UTM northings stay below 1e7 m (the equator-to-pole distance),
#: and the dataset's map frames are local, a few km at most; beyond it a file is not in metres.
MAX_COORDINATE_M = 1.0e7
#: Largest |vx|, |vy| accepted [m/s]: ten times the jump warning's bound, far above any vehicle.
MAX_VELOCITY_M_S = 10.0 * MAX_PLAUSIBLE_SPEED_M_S
#: Footprint given to pedestrians/bicycles, which the files give no size [m]: SUMO's default
#: pedestrian vType (length 0.215 m, width 0.478 m; SUMO documentation, "Vehicle Type Parameter
#: Defaults") rounded up to a 0.5 m square, since the class also holds cyclists seen end-on.
PEDESTRIAN_SIZE_M = 0.5

#: The tidy table's columns (one row per agent and sample, sorted by agent then time).
TIDY_COLUMNS = (
    "agent",  # unique id within the import: the track id (str)
    "case_id",  # v1.2 case number, NaN for recorded track files
    "agent_type",
    "frame_id",
    "timestamp_ms",
    "t_s",  # timestamp_ms / 1000 [s]
    "x_m",  # box centre, map frame [m]
    "y_m",
    "psi_rad",  # heading, counter-clockwise from +x, (-pi, pi] [rad]
    "speed_m_s",  # hypot(vx, vy) [m/s]
    "vx_m_s",
    "vy_m_s",
    "length_m",
    "width_m",
    "lights",  # False for pedestrians/bicycles (occluders without lights)
)


@dataclass
class Tracks:
    """The tidy per-agent time series of one or more track files, and what reading them noticed."""

    table: pd.DataFrame
    sources: list[str]
    layout: str
    warnings: list[str] = field(default_factory=list)

    @property
    def cases(self) -> list[float]:
        return sorted(self.table["case_id"].dropna().unique().tolist())

    def select(self, case: float | None = None, start_ms: int | None = None, end_ms: int | None = None) -> "Tracks":
        """The rows of one case and/or a time interval [start_ms, end_ms] (inclusive)."""
        t = self.table
        keep = np.ones(len(t), bool)
        if case is not None:
            if case not in self.cases:
                raise VvlpError(
                    f"{', '.join(self.sources)}: no case {case:g}; the file has cases "
                    f"{', '.join(f'{c:g}' for c in self.cases) or '(none: not a v1.2 prediction file)'}"
                )
            keep &= t["case_id"].to_numpy() == case
        if start_ms is not None:
            keep &= t["timestamp_ms"].to_numpy() >= start_ms
        if end_ms is not None:
            keep &= t["timestamp_ms"].to_numpy() <= end_ms
        if not keep.any():
            raise VvlpError(f"{', '.join(self.sources)}: no samples in the selected case/time interval")
        return Tracks(t[keep].reset_index(drop=True), self.sources, self.layout, list(self.warnings))


def _fail(path: Path, line: int | None, column: str | None, what: str) -> VvlpError:
    where = str(path) + (f": line {line}" if line is not None else "") + (f", column {column}" if column else "")
    return VvlpError(f"{where}: {what}")


def _layout(path: Path, header: list[str]) -> tuple[str, tuple[str, ...]]:
    """(layout name, required columns) from the header."""
    names = set(header)
    if "case_id" in names:
        return "v1.2 prediction (case_id)", ("case_id",) + VEHICLE_COLUMNS
    if names & {"psi_rad", "length", "width"}:
        return ("segmented (agent_role)" if "agent_role" in names else "recorded track file"), VEHICLE_COLUMNS
    return "pedestrian track file", PEDESTRIAN_COLUMNS


def _numbers(path: Path, rows: list[list[str]], col: int, name: str, allow_empty: np.ndarray | None = None):
    """Column ``col`` as floats; a non-numeric (or, unless allowed, empty) cell is an error."""
    text = [r[col].strip() for r in rows]
    values = pd.to_numeric(pd.Series(text, dtype=object), errors="coerce").to_numpy(float)
    bad = ~np.isfinite(values)
    if allow_empty is not None:
        bad &= ~(allow_empty & (np.array(text, dtype=object) == ""))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        shown = text[i] if text[i] else "(empty)"
        raise _fail(path, i + 2, name, f"{shown!r} is not a finite number")
    return values, text


def _decimals(text: str) -> int:
    """Digits after the decimal point as printed (for the rounding tolerance of psi)."""
    mantissa = text.lower().split("e")[0]
    return len(mantissa.split(".")[1]) if "." in mantissa else 0


def read_track_file(path: str | Path) -> Tracks:
    """One track file of any published layout as a tidy table (see TIDY_COLUMNS)."""
    path = Path(path)
    header, rows = _read_rows(path)
    layout, required = _layout(path, header)
    col = {name: header.index(name) for name in required}
    agent_type = np.array([r[col["agent_type"]].strip() for r in rows], dtype=object)
    track = np.array([r[col["track_id"]].strip() for r in rows], dtype=object)
    empty_track = np.flatnonzero(track == "")
    if empty_track.size:
        raise _fail(path, int(empty_track[0]) + 2, "track_id", "empty track id")
    num, psi_text = _numeric_columns(path, rows, col, light_less=np.isin(agent_type, PEDESTRIAN_TYPES))
    _check_frames(path, rows, col, num)
    psi = _heading_rad(path, num["psi_rad"], psi_text)
    for name in ("length", "width"):
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero(num[name] <= 0)
        if bad.size:
            raise _fail(path, int(bad[0]) + 2, name, f"{num[name][bad[0]]:g} m: expected a positive size")
    frame = pd.DataFrame(
        {
            "agent": track,
            "case_id": num["case_id"],
            "agent_type": agent_type,
            "frame_id": num["frame_id"].astype(np.int64),
            "timestamp_ms": num["timestamp_ms"].astype(np.int64),
            "x_m": num["x"],
            "y_m": num["y"],
            "psi_rad": psi,
            "vx_m_s": num["vx"],
            "vy_m_s": num["vy"],
            "length_m": num["length"],
            "width_m": num["width"],
            "line": np.arange(2, len(rows) + 2),
        }
    )
    _check_unique_frames(path, frame)
    warnings = _check_time_and_jumps(path, frame)
    frame = frame.sort_values(["case_id", "agent", "timestamp_ms"], kind="stable", na_position="first")
    frame = _fill_light_less(frame)
    frame["t_s"] = frame["timestamp_ms"] / 1000.0
    frame["speed_m_s"] = np.hypot(frame["vx_m_s"], frame["vy_m_s"])
    frame["lights"] = ~frame["agent_type"].isin(PEDESTRIAN_TYPES)
    return Tracks(frame[list(TIDY_COLUMNS)].reset_index(drop=True), [str(path)], layout, warnings)


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """(header, data rows) of a track file: a UTF-8 CSV whose header has a layout's columns and
    whose rows (blank lines dropped) have as many fields as the header."""
    if not path.is_file():
        raise VvlpError(f"{path}: no such track file")
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            rows = list(reader)
    except UnicodeDecodeError:
        raise VvlpError(f"{path}: not a text CSV file (not UTF-8)") from None
    except csv.Error as exc:
        raise VvlpError(f"{path}: not a readable CSV file ({exc})") from None
    if not header or header == [""]:
        raise _fail(path, 1, None, "empty file; expected a header line with the INTERACTION columns")
    layout, required = _layout(path, header)
    missing = [c for c in required if c not in header]
    if missing:
        what = f"missing column(s) {', '.join(missing)} for the {layout} layout (expected {', '.join(required)})"
        raise _fail(path, 1, None, what)
    rows = [r for r in rows if any(cell.strip() for cell in r)]  # blank lines are not rows
    if not rows:
        raise _fail(path, 2, None, "no data rows after the header")
    for i, r in enumerate(rows):
        if len(r) != len(header):
            raise _fail(path, i + 2, None, f"{len(r)} fields, expected {len(header)} (as in the header)")
    return header, rows


def _numeric_columns(path: Path, rows, col: dict, light_less: np.ndarray) -> tuple[dict, list[str]]:
    """(column -> float array, the heading's text per row): positions and velocities within
    their limits; case_id, psi_rad, length and width NaN where the layout lacks them (and on
    the light-less agents' rows that leave them empty)."""
    n = len(rows)
    num = {}
    for name in ("frame_id", "timestamp_ms", "x", "y", "vx", "vy"):
        num[name] = _numbers(path, rows, col[name], name)[0]
    for name, limit, unit in (
        ("x", MAX_COORDINATE_M, "m"),
        ("y", MAX_COORDINATE_M, "m"),
        ("vx", MAX_VELOCITY_M_S, "m/s"),
        ("vy", MAX_VELOCITY_M_S, "m/s"),
    ):
        beyond = np.flatnonzero(np.abs(num[name]) > limit)
        if beyond.size:
            i = int(beyond[0])
            shown = rows[i][col[name]].strip()
            raise _fail(path, i + 2, name, f"{shown!r} {unit}: expected |{name}| <= {limit:g} {unit}")
    if "case_id" in col:
        num["case_id"] = _numbers(path, rows, col["case_id"], "case_id")[0]
    else:
        num["case_id"] = np.full(n, np.nan)
    psi_text = [""] * n
    for name in ("psi_rad", "length", "width"):
        if name in col:  # v1.2 pedestrian rows leave these empty
            num[name], text = _numbers(path, rows, col[name], name, allow_empty=light_less)
            if name == "psi_rad":
                psi_text = text
        else:
            num[name] = np.full(n, np.nan)
    return num, psi_text


def _check_frames(path: Path, rows, col: dict, num: dict) -> None:
    """Frame ids and timestamps whole numbers, the timestamp FRAME_MS per frame (10 Hz)."""
    for name in ("frame_id", "timestamp_ms"):
        frac = np.flatnonzero(num[name] != np.round(num[name]))
        if frac.size:
            raise _fail(path, int(frac[0]) + 2, name, f"{rows[frac[0]][col[name]]!r} is not a whole number")
    off = np.flatnonzero(num["timestamp_ms"] != FRAME_MS * num["frame_id"])
    if off.size:
        i = int(off[0])
        raise _fail(
            path,
            i + 2,
            "timestamp_ms",
            f"{num['timestamp_ms'][i]:.0f} is not {FRAME_MS} * frame_id ({FRAME_MS * num['frame_id'][i]:.0f}): "
            "expected 10 Hz frames",
        )


def _heading_rad(path: Path, psi: np.ndarray, psi_text: list[str]) -> np.ndarray:
    """The heading in (-pi, pi] [rad]: a value outside it by more than its printed rounding is
    an error; -pi as rounded in the file becomes +pi."""
    tol = np.array([0.5 * 10.0 ** -_decimals(s) if s else 0.0 for s in psi_text])
    with np.errstate(invalid="ignore"):
        out_of_range = (psi > math.pi + tol) | (psi <= -math.pi - tol)
    if out_of_range.any():
        i = int(np.flatnonzero(out_of_range)[0])
        raise _fail(path, i + 2, "psi_rad", f"{psi_text[i]} is outside (-pi, pi]")
    psi = np.where(psi <= -math.pi, psi + 2 * math.pi, psi)
    return np.where(psi > math.pi, psi - 2 * math.pi, psi)


def _check_unique_frames(path: Path, frame: pd.DataFrame) -> None:
    """No track with the same frame twice (in one case)."""
    dup = frame.duplicated(["case_id", "agent", "frame_id"], keep="first").to_numpy()
    if dup.any():
        i = int(np.flatnonzero(dup)[0])
        case = frame["case_id"].iloc[i]
        raise _fail(
            path,
            i + 2,
            "frame_id",
            f"track {frame['agent'].iloc[i]} has frame {frame['frame_id'].iloc[i]} twice"
            + (f" in case {case:g}" if np.isfinite(case) else ""),
        )


def _check_time_and_jumps(path: Path, frame: pd.DataFrame) -> list[str]:
    """Time must increase along each track (in file order); implausible jumps are warnings."""
    warnings = []
    case = frame["case_id"].fillna(-1.0).to_numpy()
    agent = frame["agent"].to_numpy()
    same = (case[1:] == case[:-1]) & (agent[1:] == agent[:-1])
    t = frame["timestamp_ms"].to_numpy()
    back = np.flatnonzero(same & (t[1:] <= t[:-1]))
    if back.size:
        i = int(back[0]) + 1
        raise _fail(
            path,
            i + 2,
            "timestamp_ms",
            f"track {agent[i]}: time {t[i]} ms does not increase after {t[i - 1]} ms on the line before",
        )
    dt = (t[1:] - t[:-1]) / 1000.0
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.hypot(np.diff(frame["x_m"].to_numpy()), np.diff(frame["y_m"].to_numpy())) / dt
    jumps = np.flatnonzero(same & (speed > MAX_PLAUSIBLE_SPEED_M_S))
    for i in jumps[:5]:
        warnings.append(
            f"{path}: line {i + 3}: track {agent[i + 1]} moves {speed[i] * dt[i]:.2f} m in {dt[i]:.1f} s "
            f"({speed[i]:.0f} m/s, above {MAX_PLAUSIBLE_SPEED_M_S:.0f} m/s): a jump in the recording?"
        )
    if jumps.size > 5:
        warnings.append(f"{path}: {jumps.size - 5} more such jumps")
    return warnings


def _fill_light_less(frame: pd.DataFrame) -> pd.DataFrame:
    """Pedestrians/bicycles: a fixed footprint, and a heading along their velocity (kept from
    the previous sample while standing still, 0 if they never move) where the file has none."""
    frame = frame.copy()
    light_less = frame["agent_type"].isin(PEDESTRIAN_TYPES).to_numpy()
    for name in ("length_m", "width_m"):
        frame.loc[light_less & frame[name].isna().to_numpy(), name] = PEDESTRIAN_SIZE_M
    need = light_less & frame["psi_rad"].isna().to_numpy()
    if need.any():
        moving = np.hypot(frame["vx_m_s"], frame["vy_m_s"]).to_numpy() > 0.1  # [m/s]: standing below
        heading = np.where(moving, np.arctan2(frame["vy_m_s"], frame["vx_m_s"]), np.nan)
        filled = pd.Series(heading, index=frame.index).groupby([frame["case_id"].fillna(-1), frame["agent"]]).ffill()
        frame.loc[need, "psi_rad"] = filled[need].fillna(0.0).to_numpy()
    return frame


def read_tracks(paths: list[str | Path]) -> Tracks:
    """Several track files of one recording (e.g. its vehicle and pedestrian files) as one table.
    Track ids must not repeat across the files (ids restart per file: import such files apart)."""
    parts = [read_track_file(p) for p in paths]
    if len(parts) == 1:
        return parts[0]
    seen: dict[str, str] = {}
    for part in parts:
        for agent in part.table["agent"].unique():
            if agent in seen:
                raise VvlpError(
                    f"{part.sources[0]}: track id {agent} is also in {seen[agent]} (ids restart in every file): "
                    "import these files separately"
                )
            seen[agent] = part.sources[0]
    if len({np.isnan(p.table["case_id"]).all() for p in parts}) > 1:
        raise VvlpError(f"{', '.join(str(p) for p in paths)}: cannot mix v1.2 case files with recorded track files")
    return Tracks(
        pd.concat([p.table for p in parts], ignore_index=True),
        [s for p in parts for s in p.sources],
        " + ".join(p.layout for p in parts),
        [w for p in parts for w in p.warnings],
    )
