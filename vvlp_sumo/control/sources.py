"""What a follower measures of its predecessor: the gap and the predecessor's speed, from one
source per run (CLOSED_LOOP.md's baselines and VLP), and how a measurement reaches the
controller (latency, sample-and-hold, age).

Sources (each a new measurement when it has one, NaN otherwise; arrays over the followers):

``truth``
    SUMO's bumper gap and speeds, every step.
``radar``
    range noise N(0, max(std_m, rel x gap)), the relative speed measured directly (Doppler) with
    noise N(0, speed_std_m_s), a new value every ``period_s``, out to 250 m (defaults: 0.1 m,
    0.13 m/s, 60 ms: Bosch LRR3's range accuracy, the 0.12-0.14 m/s and 50-80 ms of
    CLOSED_LOOP.md).
``v2v``
    the predecessor's GNSS position and speed in a beacon every ``period_s`` (10 Hz), lost with
    probability ``loss``; the gap is the difference of the two GNSS positions along the road, each
    with an error N(0, position_std_m) drawn afresh per beacon (1.5 m: the middle of the 1-3 m of
    CLOSED_LOOP.md; independent draws, no GNSS bias), the speed with N(0, speed_std_m_s).
``vlp:METHOD``
    the run's VLP pipeline: METHOD's fix of the predecessor's TX 1 in the follower's front
    receiver frame, whose along-axis coordinate is the bumper gap (receivers and lights sit on
    the bumpers); the predecessor's speed from the follower's own plus the gap's rate: a
    tracked method's track velocity, else the difference of two successive fixes one VLP period
    apart (none without both). No fix (out of view, below threshold, occluded): no measurement.
    ``vlp:oracle`` is the fix a perfect receiver would make (the true TX 1 of the pairs in view).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..errors import VvlpError
from ..reasons import Reason

#: the radar's range [m] (Bosch LRR3, Continental ARS30x: 250 m)
RADAR_RANGE_M = 250.0


@dataclass
class World:
    """One instant's truth of the followers (arrays in platoon order): SUMO's time, speeds,
    accelerations, the predecessor's registry index (-1: none), bumper gap (NaN: none) and speed."""

    t_s: float
    v_m_s: np.ndarray
    a_m_s2: np.ndarray
    follower_index: np.ndarray
    pred_index: np.ndarray
    gap_m: np.ndarray
    v_pred_m_s: np.ndarray


@dataclass
class Measured:
    """What reached (or would reach) the controller: gap [m], predecessor speed [m/s] and the
    instant each describes [s]; NaN where there is no measurement."""

    gap_m: np.ndarray
    v_pred_m_s: np.ndarray
    t_s: np.ndarray

    @classmethod
    def none(cls, n: int) -> Measured:
        return cls(np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan))


class TruthSource:
    def measure(self, world: World, run) -> Measured:
        return Measured(world.gap_m.copy(), world.v_pred_m_s.copy(), np.full(len(world.gap_m), world.t_s))


@dataclass
class _Periodic:
    """A source with a new value every ``period_s`` (from the first instant on); ``_draw``
    gives (gap, predecessor speed, measured) of the followers at a new value."""

    period_s: float
    seed: int = 0
    _next_s: float | None = field(default=None, init=False, repr=False)
    _rng: np.random.Generator | None = field(default=None, init=False, repr=False)

    def measure(self, world: World, run) -> Measured:
        n = len(world.gap_m)
        if self._rng is None:
            self._rng = np.random.default_rng(self.seed)
        if self._next_s is not None and world.t_s < self._next_s - 1e-9:
            return Measured.none(n)
        self._next_s = world.t_s + self.period_s if self._next_s is None else self._next_s + self.period_s
        gap, v_pred, ok = self._draw(world, self._rng)
        return Measured(np.where(ok, gap, np.nan), np.where(ok, v_pred, np.nan), np.where(ok, world.t_s, np.nan))


@dataclass
class RadarSource(_Periodic):
    period_s: float = 0.06
    std_m: float = 0.1
    rel: float = 0.0
    speed_std_m_s: float = 0.13

    def _draw(self, world: World, rng: np.random.Generator):
        g, n = world.gap_m, len(world.gap_m)
        with np.errstate(invalid="ignore"):
            seen = np.isfinite(g) & (g <= RADAR_RANGE_M)
        std = np.maximum(self.std_m, self.rel * np.nan_to_num(g))
        gap = g + std * rng.standard_normal(n)
        closing = world.v_pred_m_s - world.v_m_s + self.speed_std_m_s * rng.standard_normal(n)
        return gap, world.v_m_s + closing, seen


@dataclass
class V2vSource(_Periodic):
    period_s: float = 0.1
    position_std_m: float = 1.5
    speed_std_m_s: float = 0.1
    loss: float = 0.0

    def _draw(self, world: World, rng: np.random.Generator):
        n = len(world.gap_m)
        got = np.isfinite(world.gap_m) & (rng.random(n) >= self.loss)
        gnss = self.position_std_m * (rng.standard_normal(n) - rng.standard_normal(n))  # predecessor's - own
        return world.gap_m + gnss, world.v_pred_m_s + self.speed_std_m_s * rng.standard_normal(n), got


@dataclass
class VlpSource:
    method: str
    _prev: dict = field(default_factory=dict, repr=False)

    def measure(self, world: World, run) -> Measured:
        n = len(world.gap_m)
        out = Measured.none(n)
        cur = run.plugin.current
        pairs = cur.get("pairs")
        if pairs is None or not len(pairs.ego) or cur.get("time_s") is None:
            return out
        t = float(cur["time_s"])
        row = _pair_rows(pairs, world.follower_index, world.pred_index)
        have = row >= 0
        if self.method == "oracle":
            y = np.where(have, cur["tx1_xy_m"][np.maximum(row, 0), 1], np.nan) if cur["tx1_xy_m"] is not None else None
            vy = None
        else:
            fix = cur["fixes"].get(self.method)
            if fix is None:
                return out
            ok = have & (fix.reason[np.maximum(row, 0)] == Reason.OK)
            y = np.where(ok, fix.y_m[np.maximum(row, 0)], np.nan)
            vel = cur.get("velocity", {}).get(self.method)
            vy = np.where(ok, vel[1][np.maximum(row, 0)], np.nan) if vel is not None else None
        if y is None:
            return out
        if vy is None:  # successive fixes one period apart: the gap's rate
            period = run.clock.period_s
            pairs_now = zip(world.follower_index, world.pred_index)
            prev = np.array([self._prev.get(key, (np.nan, np.nan)) for key in pairs_now])
            fresh = np.abs(t - prev[:, 1] - period) < 1e-6
            vy = np.where(fresh, (y - prev[:, 0]) / period, np.nan)
        for f, p, value in zip(world.follower_index, world.pred_index, y):
            if np.isfinite(value):
                self._prev[(f, p)] = (value, t)
        v_pred = world.v_m_s + vy
        both = np.isfinite(y) & np.isfinite(v_pred)
        return Measured(np.where(both, y, np.nan), np.where(both, v_pred, np.nan), np.where(both, t, np.nan))


def _pair_rows(pairs, ego: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The row of each (ego front, target rear) pair in ``pairs`` (-1: not in view)."""
    rows = {
        (e, g): i
        for i, (e, g, ef, gf) in enumerate(zip(pairs.ego, pairs.target, pairs.ego_face, pairs.target_face))
        if ef == 0 and gf == 1
    }
    return np.array([rows.get((e, g), -1) for e, g in zip(ego, target)], np.int64)


@dataclass
class Delivery:
    """A source's measurements as the controller gets them: ``latency_s`` later (whole steps),
    each held until the next (sample-and-hold); ``age_s`` the time since the instant the held one
    describes (inf: none yet). A measurement is of one predecessor: when a follower's
    predecessor changes (a car cuts in, the predecessor changes lanes), what is held or on its
    way of the previous one is dropped, so the controller never drives on another car's gap."""

    latency_s: float
    dt_s: float
    n: int
    _queue: deque = field(default_factory=deque, repr=False)
    held: Measured | None = None

    def __post_init__(self):
        self._delay = int(round(self.latency_s / self.dt_s))
        self.held = Measured.none(self.n)
        self._held_of = np.full(self.n, -1)  # the predecessor (registry index) each held value is of

    def push(self, m: Measured, pred_index: np.ndarray) -> Measured:
        """Take this step's measurement of the predecessors ``pred_index`` (registry indices,
        -1: none); returns the held one after the latency."""
        self._queue.append((m, np.asarray(pred_index).copy()))
        changed = self._held_of != pred_index
        for name in ("gap_m", "v_pred_m_s", "t_s"):
            getattr(self.held, name)[changed] = np.nan
        self._held_of = np.asarray(pred_index).copy()
        if len(self._queue) <= self._delay:
            return self.held
        arrived, of = self._queue.popleft()
        new = np.isfinite(arrived.gap_m) & (of == pred_index)
        for name in ("gap_m", "v_pred_m_s", "t_s"):
            getattr(self.held, name)[new] = getattr(arrived, name)[new]
        return self.held

    def age_s(self, t_s: float) -> np.ndarray:
        return np.where(np.isfinite(self.held.t_s), t_s - self.held.t_s, np.inf)


def parse_source(text: str, seed: int, methods: list[str]):
    """``truth``, ``radar[:std=..,rel=..,speed_std=..,period=..]``, ``v2v[:std=..,speed_std=..,
    period=..,loss=..]`` or ``vlp:METHOD`` (one of the run's ``methods``, or ``oracle``) as a
    source; one-line errors otherwise."""
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind == "truth" and not rest:
        return TruthSource()
    if kind == "vlp":
        method = rest.strip()
        if method != "oracle" and method not in methods:
            known = ", ".join([*methods, "oracle"])
            raise VvlpError(f"--source {text!r}: expected vlp:METHOD with a method of the run ({known})")
        return VlpSource(method)
    keys = {
        "radar": {"std": "std_m", "rel": "rel", "speed_std": "speed_std_m_s", "period": "period_s"},
        "v2v": {"std": "position_std_m", "speed_std": "speed_std_m_s", "period": "period_s", "loss": "loss"},
    }
    if kind not in keys:
        raise VvlpError(f"--source {text!r}: unknown source {kind!r}; expected truth, radar, v2v or vlp:METHOD")
    values = parse_params(rest, keys[kind], f"--source {text!r}")
    if "loss" in values and not 0 <= values["loss"] < 1:
        raise VvlpError(f"--source {text!r}: loss must lie in [0, 1)")
    if values.get("period_s", 1.0) <= 0:
        raise VvlpError(f"--source {text!r}: period must be positive")
    return (RadarSource if kind == "radar" else V2vSource)(seed=seed, **values)


def parse_params(text: str, names: dict[str, str], where: str) -> dict[str, float]:
    """``"k=v,k=v"`` with keys of ``names`` (key -> field) as {field: float}; one-line errors
    for an unknown key or a value that is not a finite number >= 0."""
    out = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        key, eq, value = (s.strip() for s in item.partition("="))
        if not eq or key not in names:
            known = ", ".join(names)
            raise VvlpError(f"{where}: unknown parameter {item!r}; expected KEY=VALUE with KEY one of {known}")
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not (np.isfinite(number) and number >= 0):
            raise VvlpError(f"{where}: {key}={value!r} is not a non-negative number")
        out[names[key]] = number
    return out
