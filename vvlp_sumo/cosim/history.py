"""Vehicle registry and pose history: truth at any instant between SUMO steps.

SUMO's motion is piecewise linear within a step, so poses are interpolated linearly between
the snapshots taken after each ``simulationStep`` (angles along the shorter arc). A vehicle has
a pose at time t only if it was present in both bracketing snapshots.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..geometry import Vehicles


@dataclass
class Registry:
    """Per-vehicle constants, indexed by a dense integer id assigned at first sight."""

    index: dict = field(default_factory=dict)
    ids: list = field(default_factory=list)
    length_m: list = field(default_factory=list)
    width_m: list = field(default_factory=list)
    light_height_m: list = field(default_factory=list)
    light_inset_m: list = field(default_factory=list)
    equipped: list = field(default_factory=list)
    #: (front lights on, rear lights on) per vehicle by day (the lights policy or vlp.lights)
    lights: list = field(default_factory=list)
    #: whether the vehicle's lights are set by vlp.lights (then also at night)
    lights_fixed: list = field(default_factory=list)
    #: lights per face (vehicle_classes): 2 (ego and target), 1 (a target with TX 1 only), 0
    light_count: list = field(default_factory=list)
    _lit: tuple | None = field(default=None, repr=False)
    _arrays: tuple | None = field(default=None, repr=False)
    _light_counts: np.ndarray | None = field(default=None, repr=False)

    def add(
        self,
        vid: str,
        length_m: float,
        width_m: float,
        height_m: float,
        inset_m: float,
        equipped: bool,
        lights: tuple[bool, bool] = (True, True),
        lights_fixed: bool = False,
        light_count: int = 2,
    ) -> int:
        if vid in self.index:
            return self.index[vid]
        self.index[vid] = len(self.ids)
        self.ids.append(vid)
        self.length_m.append(length_m)
        self.width_m.append(width_m)
        self.light_height_m.append(height_m)
        self.light_inset_m.append(inset_m)
        self.equipped.append(equipped)
        self.lights.append(tuple(lights))
        self.lights_fixed.append(lights_fixed)
        self.light_count.append(light_count)
        return self.index[vid]

    def light_counts(self) -> np.ndarray:
        """(n,) lights per face of every registered vehicle; the list becomes an array again only
        after vehicles were added (the plugin asks every step)."""
        if self._light_counts is None or len(self._light_counts) != len(self.light_count):
            self._light_counts = np.asarray(self.light_count, np.int8)
        return self._light_counts

    def lit(self, night: bool) -> np.ndarray:
        """(n, 2 faces) bool: whether each vehicle's front / rear lights are on (at night all
        are, but those set by vlp.lights); rebuilt only after vehicles were added."""
        key = (len(self.lights), night)
        if self._lit is None or self._lit[0] != key:
            day = np.asarray(self.lights, bool).reshape(-1, 2)
            self._lit = (key, day | ~np.asarray(self.lights_fixed, bool)[:, None] if night else day)
        return self._lit[1]

    def arrays(self, idx: np.ndarray) -> tuple[np.ndarray, ...]:
        """(length, width, light height, light inset) [m] of vehicles ``idx``; the lists become
        arrays again only after vehicles were added."""
        if self._arrays is None or len(self._arrays[0]) != len(self.ids):
            sizes = (self.length_m, self.width_m, self.light_height_m, self.light_inset_m)
            self._arrays = tuple(np.asarray(a, float) for a in sizes)
        return tuple(a[idx] for a in self._arrays)


@dataclass(frozen=True)
class Snapshot:
    time_s: float
    idx: np.ndarray  # registry indices present
    x_m: np.ndarray
    y_m: np.ndarray
    angle_rad: np.ndarray
    speed_m_s: np.ndarray
    #: SUMO's z at the front bumper [m] and the road's slope along the heading [rad] (None: 0)
    z_m: np.ndarray | None = None
    slope_rad: np.ndarray | None = None

    @property
    def has_height(self) -> bool:
        return self.z_m is not None


#: the pose history's state columns
STATE = ("x", "y", "angle", "speed", "z", "slope")


class PoseHistory:
    """The last ``keep`` snapshots; :meth:`vehicles_at` interpolates between them."""

    def __init__(self, registry: Registry, keep: int):
        self.registry = registry
        self.snaps: deque[Snapshot] = deque(maxlen=max(2, keep))
        self._cache: tuple[np.ndarray, np.ndarray] | None = None

    def resize(self, keep: int) -> None:
        """Hold the last ``keep`` snapshots (at least 2)."""
        self.snaps = deque(self.snaps, maxlen=max(2, keep))
        self._cache = None

    def push(self, snap: Snapshot) -> None:
        self.snaps.append(snap)
        self._cache = None

    def forget_before_latest(self, idx: np.ndarray) -> None:
        """Drop vehicles ``idx`` from every snapshot but the latest: their motion broke off
        there (a teleport), so no pose between an earlier snapshot and the latest one is known
        and nothing is interpolated across the jump."""
        idx = np.asarray(idx)
        if idx.size == 0 or len(self.snaps) < 2:
            return
        latest = self.snaps[-1]
        kept = []
        for snap in list(self.snaps)[:-1]:
            keep = ~np.isin(snap.idx, idx)
            per_vehicle = {f.name: getattr(snap, f.name) for f in dataclasses.fields(snap) if f.name != "time_s"}
            kept.append(dataclasses.replace(snap, **{k: a if a is None else a[keep] for k, a in per_vehicle.items()}))
        self.snaps = deque(kept + [latest], maxlen=self.snaps.maxlen)
        self._cache = None

    def _dense_all(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (k,), states (k, n, c)), rebuilt once after each push: c = len(STATE) columns
        where a snapshot carries heights, else the first four (a flat network: no z to carry)."""
        n = len(self.registry.ids)
        if self._cache is None or self._cache[1].shape[1] != n:
            width = len(STATE) if self.has_height else 4
            dense = np.stack([self._dense(s, n, width) for s in self.snaps])
            self._cache = (np.array([s.time_s for s in self.snaps]), dense)
        return self._cache

    @property
    def snapshot_times_s(self) -> np.ndarray:
        """Times of the snapshots held [s] (where the interpolated truth can bend)."""
        return np.array([s.time_s for s in self.snaps])

    @property
    def span_s(self) -> tuple[float, float]:
        return (self.snaps[0].time_s, self.snaps[-1].time_s) if self.snaps else (np.nan, np.nan)

    def _dense(self, snap: Snapshot, n: int, width: int) -> np.ndarray:
        out = np.full((n, width), np.nan)
        columns = [snap.x_m, snap.y_m, snap.angle_rad, snap.speed_m_s]
        if width > 4:
            zero = np.zeros(len(snap.idx))
            columns += [zero if snap.z_m is None else snap.z_m, zero if snap.slope_rad is None else snap.slope_rad]
        out[snap.idx] = np.column_stack(columns)
        return out

    @property
    def has_height(self) -> bool:
        """Whether any snapshot held carries heights (a network with z)."""
        return any(s.has_height for s in self.snaps)

    def state_at(self, t_s: np.ndarray, idx: np.ndarray, extrapolate_s: float = 0.0) -> np.ndarray:
        """(m, c) x, y, angle, speed (and, where the snapshots carry heights, z and slope:
        :data:`STATE`) of vehicles ``idx`` at times ``t_s`` (m,); NaN if unknown.
        Up to ``extrapolate_s`` after the latest snapshot, poses continue along the last step's
        motion (for the survey's running-fix convention, which needs a pose just ahead)."""
        times, dense = self._dense_all()  # (k,), (k, n, c)
        k, f, outside = _bracket(times, t_s, np.shape(idx), extrapolate_s)
        a, b = dense[k, idx], dense[k + 1, idx]
        out = a + (b - a) * f[:, None]
        d_ang = np.mod(b[:, 2] - a[:, 2] + np.pi, 2 * np.pi) - np.pi  # shortest turn
        out[:, 2] = a[:, 2] + d_ang * f
        # at a snapshot's own time its pose is known even where the other snapshot has none (a
        # vehicle's last instant before it leaves, its first after it enters): a + (b - a) 0 is
        # NaN for b NaN
        at_a, at_b = f == 0.0, f == 1.0
        out[at_a], out[at_b] = a[at_a], b[at_b]
        out[outside] = np.nan
        return out

    def known_at(self, t_s, idx: np.ndarray) -> np.ndarray:
        """(m,) whether vehicles ``idx`` have a pose at times ``t_s`` (m,) or one time: where
        :meth:`state_at` is finite, read off the two snapshots around each time (no pose
        interpolated)."""
        times, dense = self._dense_all()
        k, f, outside = _bracket(times, t_s, np.shape(idx))
        a, b = np.isfinite(dense[k, idx, 0]), np.isfinite(dense[k + 1, idx, 0])
        known = np.where(f == 0.0, a, np.where(f == 1.0, b, a & b))  # (a snapshot's own time: its pose)
        return known & ~outside

    def vehicles_at(self, t_s, idx: np.ndarray, extrapolate_s: float = 0.0) -> Vehicles:
        st = self.state_at(t_s, idx, extrapolate_s)
        length, width, height, inset = self.registry.arrays(idx)
        if st.shape[1] == 4:
            return Vehicles(st[:, 0], st[:, 1], st[:, 2], length, width, height, inset)
        return Vehicles(st[:, 0], st[:, 1], st[:, 2], length, width, height, inset, st[:, 4], st[:, 5])


def _bracket(times: np.ndarray, t_s, shape: tuple, extrapolate_s: float = 0.0):
    """For times ``t_s`` (one, or one per row of ``shape``) among the snapshots' ``times``: the
    snapshot before each (k, with k + 1 after it), the fraction of the way to the next (0 at a
    snapshot's own time), and whether it lies outside the snapshots (up to ``extrapolate_s``
    after the latest is inside)."""
    t_s = np.broadcast_to(np.asarray(t_s, float), shape)
    k = np.clip(np.searchsorted(times, t_s, side="right") - 1, 0, len(times) - 2)
    t0, t1 = times[k], times[k + 1]
    f = np.where(t1 > t0, (t_s - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0)
    outside = (t_s < times[0] - 1e-9) | (t_s > times[-1] + extrapolate_s + 1e-9)
    return k, f, outside
