"""Recorded trajectories replayed exactly in a SUMO run (the traffic source for dataset replays).

A scenario ``NAME.sumocfg`` with a file ``NAME.replay.parquet`` beside it (written by
``vvlp-sumo import-interaction``, docs/interaction.md) is a replay: the runner loads SUMO without
the scenario's recorded vehicles as routes (``--route-files`` becomes the background traffic
file ``NAME.background.rou.xml`` if there is one) and, before every SUMO step to time t, calls
:meth:`Replay.before_step` which

- adds each recorded vehicle before the step that reaches its first sample
  (``vehicle.add(..., depart="now")``, speed and lane-change models off),
- moves every recorded vehicle to its pose at t: ``vehicle.moveToXY(..., keepRoute=2)`` (the
  exact position, off the network allowed; the angle given is kept), the box centre interpolated
  linearly between samples (heading unwrapped, so tracks crossing +-pi turn the short way), then
  shifted to SUMO's reference point, the front bumper; heading psi (counter-clockwise from +x)
  -> SUMO angle (degrees clockwise from north),
- removes it before the first step after its last sample.

So the pose read after the step, which the runner labels with SUMO's time t, is the recording at
t. Speeds of moved vehicles come from the recording (SUMO derives them from displacement: 0 in
a vehicle's first step). A ``NAME.pairs.csv`` beside it (``timestamp_ms,ego,target``) restricts
the pairs evaluated: a row admits the pair in the SUMO step that ends in the 100 ms frame
interval (timestamp_ms - 100 ms, timestamp_ms].

Sidecar schema (one row per vehicle and sample, sorted by vehicle then time): ``vehicle`` (SUMO
id), ``type_id``, ``route_id`` (defined in the scenario's additional file), ``t_s`` [s], ``x_m``,
``y_m`` (box centre, map frame = SUMO frame) [m], ``psi_rad`` [rad], ``speed_m_s`` [m/s],
``length_m`` [m].
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import VvlpError

REPLAY_COLUMNS = ("vehicle", "type_id", "route_id", "t_s", "x_m", "y_m", "psi_rad", "speed_m_s", "length_m")
PAIRS_COLUMNS = ("timestamp_ms", "ego", "target")
#: the dataset's frame period [ms]: a pairs row admits its pair over one frame interval
FRAME_MS = 100
_EPS_S = 1e-9


def replay_path(sumocfg: Path) -> Path:
    return sumocfg.with_name(sumocfg.stem + ".replay.parquet")


def sumo_angle_deg(psi_rad: np.ndarray) -> np.ndarray:
    """Heading counter-clockwise from +x [rad] -> SUMO angle: degrees clockwise from north, [0, 360)."""
    return np.mod(90.0 - np.degrees(psi_rad), 360.0)


def heading_rad(sumo_angle_deg: np.ndarray) -> np.ndarray:
    """SUMO angle [deg] -> heading counter-clockwise from +x in (-pi, pi] [rad]."""
    a = np.radians(sumo_angle_deg)
    return np.arctan2(np.cos(a), np.sin(a))


def read_pairs_file(path: Path) -> dict[tuple[str, str], np.ndarray]:
    """``timestamp_ms,ego,target`` rows -> {(ego, target): sorted frame times [ms]} (one-line errors)."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise VvlpError(f"{path}: not a readable pairs CSV ({exc})") from None
    header = [h.strip() for h in rows[0]] if rows else []
    if header != list(PAIRS_COLUMNS):
        raise VvlpError(f"{path}: line 1: header {','.join(header) or '(empty)'}; expected {','.join(PAIRS_COLUMNS)}")
    pairs: dict[tuple[str, str], list[int]] = {}
    for line, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != 3:
            raise VvlpError(f"{path}: line {line}: {len(row)} fields, expected 3 (timestamp_ms,ego,target)")
        try:
            ts = float(row[0])
        except ValueError:
            ts = math.nan
        if not math.isfinite(ts) or ts != round(ts):
            raise VvlpError(f"{path}: line {line}, column timestamp_ms: {row[0]!r} is not a whole number of ms")
        ego, target = row[1].strip(), row[2].strip()
        if not ego or not target or ego == target:
            raise VvlpError(f"{path}: line {line}: expected two different vehicle ids, got {ego!r}, {target!r}")
        pairs.setdefault((ego, target), []).append(int(ts))
    return {k: np.unique(np.array(v, np.int64)) for k, v in pairs.items()}


class Replay:
    """The recorded vehicles of a replay scenario (see module doc)."""

    def __init__(
        self,
        table: pd.DataFrame,
        source: Path,
        pairs_file: Path | None = None,
        route_files: str = "",
    ):
        self.source, self.pairs_file, self.route_files = source, pairs_file, route_files
        #: {(ego, target): frame times [ms]} of the pairs file, or None (all pairs)
        self.pairs = read_pairs_file(pairs_file) if pairs_file is not None else None
        self._vehicles: dict[str, dict] = {}
        for vid, g in table.groupby("vehicle", sort=False):
            t = g["t_s"].to_numpy(float)
            if np.any(np.diff(t) <= 0):
                raise VvlpError(f"{source}: vehicle {vid}: times do not increase")
            self._vehicles[str(vid)] = {
                "t": t,
                "x": g["x_m"].to_numpy(float),
                "y": g["y_m"].to_numpy(float),
                "psi": np.unwrap(g["psi_rad"].to_numpy(float)),
                "speed": g["speed_m_s"].to_numpy(float),
                "half_length": 0.5 * float(g["length_m"].iloc[0]),
                "type": str(g["type_id"].iloc[0]),
                "route": str(g["route_id"].iloc[0]),
            }
        self._order = sorted(self._vehicles, key=lambda v: self._vehicles[v]["t"][0])
        self._next = 0  # next vehicle (in order of first sample) to add
        self._active: list[str] = []
        self.end_s = max((v["t"][-1] for v in self._vehicles.values()), default=-math.inf)
        self.first_s = min((v["t"][0] for v in self._vehicles.values()), default=math.inf)
        #: recorded speeds [m/s] and the poses given to SUMO (front bumper x, y [m], SUMO angle
        #: [deg]) at the latest step's time, by vehicle
        self.speed_m_s: dict[str, float] = {}
        self.pose: dict[str, tuple[float, float, float]] = {}

    @classmethod
    def beside(cls, sumocfg: Path) -> "Replay | None":
        """The replay of ``sumocfg`` if a ``.replay.parquet`` lies beside it, else None."""
        path = replay_path(sumocfg)
        if not path.is_file():
            return None
        try:
            table = pd.read_parquet(path)
        except Exception as exc:  # pyarrow raises several types for a damaged file
            raise VvlpError(f"{path}: not a readable replay table ({exc})") from None
        missing = [c for c in REPLAY_COLUMNS if c not in table.columns]
        if missing:
            raise VvlpError(f"{path}: missing column(s) {', '.join(missing)} (expected {', '.join(REPLAY_COLUMNS)})")
        pairs_file = sumocfg.with_name(sumocfg.stem + ".pairs.csv")
        background = sumocfg.with_name(sumocfg.stem + ".background.rou.xml")
        return cls(
            table,
            path,
            pairs_file if pairs_file.is_file() else None,
            str(background) if background.is_file() else "",
        )

    def pending(self, t_s: float) -> bool:
        """Whether recorded vehicles are still to come or to move after time ``t_s``."""
        return t_s < self.end_s - _EPS_S

    def before_step(self, api, t_next_s: float) -> None:
        """Add, move and remove recorded vehicles so that after the step to ``t_next_s`` each
        present one is at its recorded pose at ``t_next_s``."""
        veh = api.vehicle
        keep = []
        for vid in self._active:
            if self._vehicles[vid]["t"][-1] < t_next_s - _EPS_S:
                veh.remove(vid)
                self.speed_m_s.pop(vid, None)
                self.pose.pop(vid, None)
            else:
                keep.append(vid)
        self._active = keep
        while self._next < len(self._order) and self._vehicles[self._order[self._next]]["t"][0] <= t_next_s + _EPS_S:
            vid = self._order[self._next]
            self._next += 1
            v = self._vehicles[vid]
            if v["t"][-1] < t_next_s - _EPS_S:
                continue  # all of it between two steps: never at a step's time
            veh.add(vid, v["route"], typeID=v["type"], depart="now")
            veh.setSpeedMode(vid, 0)  # no speed model: the recording decides
            veh.setLaneChangeMode(vid, 0)
            self._active.append(vid)
        for vid in self._active:
            v = self._vehicles[vid]
            x, y, psi = (float(np.interp(t_next_s, v["t"], v[k])) for k in ("x", "y", "psi"))
            self.speed_m_s[vid] = float(np.interp(t_next_s, v["t"], v["speed"]))
            xf = x + v["half_length"] * math.cos(psi)  # box centre -> front bumper
            yf = y + v["half_length"] * math.sin(psi)
            self.pose[vid] = (xf, yf, float(sumo_angle_deg(psi)))
            veh.moveToXY(vid, "", -1, *self.pose[vid], keepRoute=2)

    def pair_filter(self, ids: list[str]):
        """:meth:`allowed` over registry indices (``ids``: the registry's names, growing as SUMO's
        vehicles register): the plugin's pair filter (t_s, ego idx, target idx) -> mask."""
        return lambda t_s, ego, target: self.allowed(t_s, [ids[i] for i in ego], [ids[i] for i in target])

    def allowed(self, t_s: float, ego_ids: list[str], target_ids: list[str]) -> np.ndarray:
        """Mask of the (ego, target) pairs a pairs file admits in the step ending at ``t_s``."""
        if self.pairs is None:
            return np.ones(len(ego_ids), bool)
        t_ms = t_s * 1000.0
        out = np.zeros(len(ego_ids), bool)
        for i, key in enumerate(zip(ego_ids, target_ids)):
            frames = self.pairs.get(key)
            if frames is not None:
                j = np.searchsorted(frames, t_ms - 1e-6)  # first frame >= t
                out[i] = j < frames.size and frames[j] - FRAME_MS < t_ms - 1e-6
        return out
