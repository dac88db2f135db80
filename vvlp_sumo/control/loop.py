"""The control loop of a run: each SUMO step, before SUMO moves, every follower of the platoon
gets its measurement (its source through latency and sample-and-hold), its controller's command
passes the engine lag, and SUMO is told the speed to drive (``vehicle.setSpeed`` with speed mode
0: no SUMO safety checks, so an unsafe command can end in a collision, which SUMO records).

The platoon: the vehicles whose ``control.role`` parameter is ``leader`` (one) or ``follower``,
in the order of their position at the start. The leader drives its speed profile
(``control.profile`` or ``--leader``) through the same engine lag (:class:`.profiles.Leader`).
Each follower follows whatever vehicle SUMO sees ahead (``vehicle.getLeader`` within 250 m: a
car that cuts in becomes its predecessor, and what was held of the previous one is dropped,
:class:`.sources.Delivery`); the CACCs' link carries the predecessor's last command and
the leader's speed and command when the predecessor is a member (a beacon every
``Link.period_s``, lost with ``Link.loss``, given up after ``Link.timeout_s``). Until
``begin_s`` the followers keep their speed (every source has had a first measurement by then).

An outage (the held measurement older than ``Outage.max_age_s``) is met by the policy: ``hold``
(drive on the stale values: no fallback), ``coast`` (the gap extrapolated at the last relative
speed), ``fallback`` (coasting, and ACC with the longer time gap ``fallback_h_s``), ``brake``
(brake at ``brake_m_s2``, default the vehicle's ``decel``, until a measurement comes back).
Coasting and the fallback give up after ``coast_limit_s``: the predecessor then counts as not
seen, and the cruise control drives until a measurement comes back (VLP sees 50 m: a
predecessor beyond is re-acquired once the follower has closed in).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import VvlpError
from .acc import RANGE_M, Acc
from .engine import TAU_S, FirstOrderLag
from .profiles import Leader, Profile, parse_profile
from .sources import Delivery, Measured, World, parse_params, parse_source

#: a controlled run's longest step [s]: the engine lag's time constant over 10 (the discrete lag
#: and the controllers' Euler steps stay close to their continuous forms; Plexe steps 0.01 s)
MAX_STEP_S = TAU_S / 10
#: when the followers start to follow if the scenario does not say (``control.begin``) [s]
BEGIN_S = 1.0
MODES = ("start", "normal", "held", "coast", "fallback", "brake", "cruise")


@dataclass(frozen=True)
class Outage:
    policy: str = "coast"
    max_age_s: float = 0.2
    fallback_h_s: float = 2.0
    brake_m_s2: float | None = None
    #: coasting (and the fallback) gives up after this long [s]: the predecessor counts as not
    #: seen (the cruise control drives until a measurement comes back)
    coast_limit_s: float = 2.0


def parse_outage(text: str) -> Outage:
    """``hold``, ``coast[:age=S,limit=S]``, ``fallback[:h=S,age=S,limit=S]`` or
    ``brake[:decel=A,age=S]``."""
    policy, _, rest = text.partition(":")
    policy = policy.strip().lower()
    keys = {"age": "max_age_s"} | ({"h": "fallback_h_s"} if policy == "fallback" else {})
    keys |= {"limit": "coast_limit_s"} if policy in ("coast", "fallback") else {}
    keys |= {"decel": "brake_m_s2"} if policy == "brake" else {}
    if policy not in ("hold", "coast", "fallback", "brake"):
        raise VvlpError(f"--outage {text!r}: unknown policy {policy!r}; expected hold, coast, fallback or brake")
    values = parse_params(rest, keys, f"--outage {text!r}")
    if values.get("fallback_h_s", 1.0) <= 0 or values.get("brake_m_s2", 1.0) <= 0:
        raise VvlpError(f"--outage {text!r}: h and decel must be positive")
    return Outage(policy, **values)


@dataclass(frozen=True)
class Link:
    period_s: float = 0.1
    loss: float = 0.0
    timeout_s: float = 0.5


@dataclass
class Inputs:
    """A controller's inputs over the followers (NaN: not known)."""

    v_m_s: np.ndarray
    a_m_s2: np.ndarray
    gap_m: np.ndarray
    v_pred_m_s: np.ndarray
    u_prev_m_s2: np.ndarray
    u_pred_m_s2: np.ndarray
    v_lead_m_s: np.ndarray
    u_lead_m_s2: np.ndarray
    dt_s: float


def platoon_members(api, where) -> list[str]:
    """The platoon among the vehicles in: the one with ``control.role`` ``leader``, then those
    with ``follower`` from the front back; one-line errors (``where``: the scenario) without
    exactly one leader or without followers."""
    present = api.vehicle.getIDList()
    roles = {v: api.vehicle.getParameter(v, "control.role") for v in present}
    leaders = [v for v in present if roles[v] == "leader"]
    followers = [v for v in present if roles[v] == "follower"]
    if len(leaders) != 1:
        raise VvlpError(f"{where}: a controlled run needs one vehicle with control.role=leader, found {len(leaders)}")
    if not followers:
        raise VvlpError(f"{where}: a controlled run needs vehicles with control.role=follower behind the leader")
    return [leaders[0], *sorted(followers, key=lambda v: -api.vehicle.getLanePosition(v))]


def leader_drive(api, lead: str, profile: Profile) -> Leader:
    """The leader ``lead`` driving ``profile`` through the engine lag with its vType's limits."""
    return Leader(profile, FirstOrderLag(api.vehicle.getAccel(lead), api.vehicle.getDecel(lead)))


def place_platoon(api, members: list[str], spacing_m, speed_m_s: float) -> None:
    """Move the followers (``members[1:]``) onto the leader's lane behind it, each ``spacing_m(v)``
    bumper to bumper behind the one ahead, all at ``speed_m_s`` (speed mode 0: SUMO's checks off)
    and keeping their lane (lane-change mode 0: SUMO would otherwise move a follower aside for a
    merging car; Plexe fixes its platoon's lane too)."""
    lead = members[0]
    lane, pos = api.vehicle.getLaneID(lead), api.vehicle.getLanePosition(lead)
    gap = float(np.asarray(spacing_m(speed_m_s)).ravel()[0])
    for ahead, v in zip(members, members[1:]):
        pos -= api.vehicle.getLength(ahead) + gap
        if pos < api.vehicle.getLength(v):
            raise VvlpError(f"{v}: no room behind the leader for the platoon at {gap:.1f} m gaps (start it further on)")
        api.vehicle.moveTo(v, lane, pos)
    for v in members:
        api.vehicle.setSpeedMode(v, 0)
        api.vehicle.setLaneChangeMode(v, 0)
        api.vehicle.setSpeed(v, speed_m_s)


@dataclass
class ControlLoop:
    """The per-step hook of a :class:`vvlp_sumo.cosim.runner.SumoRun` (``before_step``,
    ``after_step``); :meth:`table` the rows it drove."""

    controller: object
    source_text: str
    methods: list[str]
    seed: int = 0
    profile: Profile | None = None
    latency_s: float = 0.0
    outage: Outage = field(default_factory=Outage)
    link: Link = field(default_factory=Link)
    blackout_s: tuple[float, float] | None = None
    begin_s: float | None = None
    options: dict = field(default_factory=dict)
    members: list[str] = field(default_factory=list, init=False)
    collisions: list[tuple] = field(default_factory=list, init=False)
    _rows: list = field(default_factory=list, init=False, repr=False)

    def __post_init__(self):
        self.source = parse_source(self.source_text, self.seed, self.methods)
        self._link_rng = np.random.default_rng(self.seed + 1)

    # -------------------------------------------------------------- the platoon
    def prepare(self, run) -> bool:
        """Find the platoon (False while no vehicle is in yet: the platoon is among the first
        vehicles SUMO inserts), check the step, and place the followers behind the leader at the
        controller's spacing at the leader's speed (Plexe starts its platoons so), all driving
        at that speed; before VLP starts."""
        api = run.sumo
        present = api.vehicle.getIDList()
        if not present and api.simulation.getMinExpectedNumber() > 0:
            return False  # (not inserted yet)
        self.members = platoon_members(api, run.sumocfg)
        lead, followers = self.members[0], self.members[1:]
        dt = api.simulation.getDeltaT()
        if dt > MAX_STEP_S + 1e-12:
            raise VvlpError(
                f"{run.sumocfg}: step length {dt:g} s is too long for the controllers (at most {MAX_STEP_S:g} s, "
                "the engine lag over 10; the shipped control scenarios step 0.01 s)"
            )
        if self.profile is None:
            text = api.vehicle.getParameter(lead, "control.profile")
            text = text or f"constant:mean={api.vehicle.getSpeed(lead)}"
            self.profile = parse_profile(text, f"{lead} control.profile")
        if self.begin_s is None:
            text = api.vehicle.getParameter(lead, "control.begin")
            self.begin_s = float(text) if text else BEGIN_S
        place_platoon(api, self.members, self.controller.spacing_m, self.profile.speed_m_s(run.t_s))
        n = len(followers)
        # the followers' constants: the vType's limits, minGap and cruise speed (maxSpeed)
        per_car = lambda get: np.array([get(v) for v in followers], float)
        self.engine = FirstOrderLag(per_car(api.vehicle.getAccel), per_car(api.vehicle.getDecel))
        self.leader = leader_drive(api, lead, self.profile)
        self._min_gap_m, self._v_des_m_s = per_car(api.vehicle.getMinGap), per_car(api.vehicle.getMaxSpeed)
        self.delivery = Delivery(self.latency_s, dt, n)
        self.u_prev = np.zeros(len(self.members))  # each member's latest command (the beacon's u)
        self._beacon = np.full((n, 4), np.nan)  # per follower: u_pred, v_lead, u_lead, time
        self._next_beacon_s = run.t_s
        self.dt_s = dt
        return True

    # -------------------------------------------------------------- each step
    def before_step(self, run) -> None:
        api, t, dt = run.sumo, run.t_s, self.dt_s
        present = set(api.vehicle.getIDList())
        if not all(v in present for v in self.members):
            return  # a member left (its route ended): the loop stops driving
        members = self.members
        lead, followers = members[0], members[1:]
        v_all = np.array([api.vehicle.getSpeed(v) for v in members])
        a_all = np.array([api.vehicle.getAcceleration(v) for v in members])
        v_lead_next, u_lead = self.leader.next_speed(t, v_all[0], a_all[0], dt)
        api.vehicle.setSpeed(lead, v_lead_next)
        world = self._world(run, followers, v_all[1:], a_all[1:])
        blacked = self.blackout_s is not None and self.blackout_s[0] <= t < self.blackout_s[1]
        measured = self.source.measure(world, run)
        held = self.delivery.push(Measured.none(len(followers)) if blacked else measured, world.pred_index)
        age = self.delivery.age_s(t)
        inputs, mode = self._inputs(world, held, age, members, v_all, a_all, t)
        u = np.asarray(self.controller.command(inputs, self._v_des_m_s), float)
        u, mode = self._policy(u, inputs, mode)
        if t < self.begin_s - 1e-9:
            u, mode = np.zeros(len(followers)), np.full(len(followers), "start", object)
            v_next = world.v_m_s.copy()
        else:
            v_next, _ = self.engine.next_speed(world.v_m_s, world.a_m_s2, u, dt)
        for v, s in zip(followers, v_next):
            api.vehicle.setSpeed(v, float(s))
        self.u_prev[0] = u_lead
        self.u_prev[1:] = (np.maximum(0.0, world.v_m_s + u * dt) - world.v_m_s) / dt
        self._record(t, members, v_all, a_all, world, held, age, u, mode)

    def after_step(self, run) -> None:
        for c in run.sumo.simulation.getCollisions():
            self.collisions.append((run.sumo.simulation.getTime(), c.collider, c.victim, c.type))

    def _world(self, run, followers, v, a) -> World:
        api = run.sumo
        pred_id, gap = [], []
        for f, min_gap in zip(followers, self._min_gap_m):
            found = api.vehicle.getLeader(f, RANGE_M)
            if found and found[0]:
                pred_id.append(found[0])
                gap.append(found[1] + min_gap)  # getLeader leaves the minGap out
            else:
                pred_id.append("")
                gap.append(np.nan)
        index = run.registry.index
        v_pred = np.array([api.vehicle.getSpeed(p) if p else np.nan for p in pred_id])
        self._pred_ids = pred_id
        return World(
            run.t_s,
            v,
            a,
            np.array([index[f] for f in followers]),
            np.array([index.get(p, -1) if p else -1 for p in pred_id]),
            np.array(gap, float),
            v_pred,
        )

    def _inputs(self, world: World, held: Measured, age, members, v_all, a_all, t):
        n = len(world.v_m_s)
        stale = age > self.outage.max_age_s + 1e-9
        gap, v_pred = held.gap_m.copy(), held.v_pred_m_s.copy()
        mode = np.where(stale, "held", "normal").astype(object)
        if self.outage.policy in ("coast", "fallback", "brake"):  # extrapolate at the last relative speed
            finite = np.isfinite(age)
            gap[finite] += (v_pred[finite] - world.v_m_s[finite]) * age[finite]
            mode[stale] = "coast"
        if self.outage.policy in ("coast", "fallback"):  # given up: the predecessor is not seen
            lost = age > self.outage.coast_limit_s + 1e-9
            gap[lost], v_pred[lost] = np.nan, np.nan
        mode[~np.isfinite(gap)] = "cruise"
        # the link: the predecessor's command, the leader's speed and command, when the
        # predecessor is a member, a beacon every link period
        position = {v: i for i, v in enumerate(members)}
        if t >= self._next_beacon_s - 1e-9:
            self._next_beacon_s += self.link.period_s
            got = self._link_rng.random(n) >= self.link.loss
            for i, p in enumerate(self._pred_ids):
                if got[i] and p in position:
                    self._beacon[i] = (self.u_prev[position[p]], v_all[0], self.u_prev[0], t)
        lost = ~(t - self._beacon[:, 3] <= self.link.timeout_s + 1e-9)
        beacon = np.where(lost[:, None], np.nan, self._beacon)
        inputs = Inputs(world.v_m_s, world.a_m_s2, gap, v_pred, self.u_prev[1:].copy(), *beacon[:, :3].T, self.dt_s)
        return inputs, mode

    def _policy(self, u, inputs: Inputs, mode):
        out = self.outage
        if out.policy == "fallback":
            safer = Acc(h_s=out.fallback_h_s).command(inputs, self._v_des_m_s)
            u = np.where(mode == "coast", safer, u)
            mode = np.where(mode == "coast", "fallback", mode)
        elif out.policy == "brake":
            decel = out.brake_m_s2 or self.engine.decel_m_s2
            u = np.where(mode == "coast", -decel, u)
            mode = np.where(mode == "coast", "brake", mode)
        return u, mode

    # -------------------------------------------------------------- output
    def _record(self, t, members, v_all, a_all, world, held, age, u, mode) -> None:
        n = len(members)
        self._rows.append(
            {
                "time_s": np.full(n, t),
                "vehicle": np.array(members, object),
                "position": np.arange(n),
                "speed_m_s": v_all,
                "accel_m_s2": a_all,
                "command_m_s2": np.r_[self.u_prev[0], u],
                "predecessor": np.array(["", *self._pred_ids], object),
                "gap_true_m": np.r_[np.nan, world.gap_m],
                "gap_meas_m": np.r_[np.nan, held.gap_m],
                "v_pred_true_m_s": np.r_[np.nan, world.v_pred_m_s],
                "v_pred_meas_m_s": np.r_[np.nan, held.v_pred_m_s],
                "age_s": np.r_[np.nan, age],
                "mode": np.array(["leader", *mode], object),
            }
        )

    def table(self) -> pd.DataFrame:
        """One row per step and member (docs/control.md): the state at the step's start and what
        was commanded for the step."""
        if not self._rows:
            return pd.DataFrame()
        frame = pd.DataFrame({k: np.concatenate([r[k] for r in self._rows]) for k in self._rows[0]})
        frame["mode"] = pd.Categorical(frame["mode"], categories=["leader", *MODES])
        return frame

    def collisions_table(self) -> pd.DataFrame:
        """SUMO's collisions of the run: time_s (after the step), collider, victim, type."""
        return pd.DataFrame(self.collisions, columns=["time_s", "collider", "victim", "type"])

    def write(self, out_dir) -> None:
        """control.parquet, control_collisions.parquet and control_run.json (what drove: the
        options, the leader's profile, when following began, the step, the members) in the run
        folder."""
        out = Path(out_dir)
        self.table().to_parquet(out / "control.parquet", index=False)
        self.collisions_table().to_parquet(out / "control_collisions.parquet", index=False)
        facts = {
            **self.options,
            "profile": self.profile.text if self.profile else None,
            "begin_s": self.begin_s,
            "step_s": getattr(self, "dt_s", None),
            "members": self.members,
        }
        (out / "control_run.json").write_text(json.dumps(facts, indent=1))


def build_loop(
    control: str,
    methods: list[str],
    seed: int = 0,
    source: str = "truth",
    latency_s: float = 0.0,
    outage: str = "coast",
    leader: str | None = None,
    blackout: str | None = None,
    link: str = "",
) -> ControlLoop:
    """A :class:`ControlLoop` from the command line's texts (``--control``, ``--source``,
    ``--source-latency``, ``--outage``, ``--leader``, ``--blackout A-B``, ``--link
    period=..,loss=..``), each checked with a one-line error; the texts are kept in
    :attr:`ControlLoop.options` (control_run.json)."""
    from .controllers import parse_controller

    if not (np.isfinite(latency_s) and latency_s >= 0):
        raise VvlpError(f"--source-latency {latency_s:g}: expected a non-negative number of seconds")
    window = None
    if blackout:
        lo, sep, hi = blackout.partition("-")
        try:
            window = (float(lo), float(hi))
        except ValueError:
            window = None
        if not sep or window is None or not window[0] < window[1]:
            raise VvlpError(f"--blackout {blackout!r}: expected START-END in seconds, START < END (e.g. 10-12)")
    link_values = parse_params(link, {"period": "period_s", "loss": "loss", "timeout": "timeout_s"}, f"--link {link!r}")
    if not 0 <= link_values.get("loss", 0.0) < 1 or link_values.get("period_s", 1.0) <= 0:
        raise VvlpError(f"--link {link!r}: expected period > 0 and loss in [0, 1)")
    options = {"control": control, "source": source, "source_latency_s": latency_s, "outage": outage,
               "leader": leader, "blackout": blackout, "link": link}  # fmt: skip
    return ControlLoop(
        parse_controller(control),
        source,
        methods,
        seed=seed,
        profile=parse_profile(leader, "--leader") if leader else None,
        latency_s=latency_s,
        outage=parse_outage(outage),
        link=Link(**link_values),
        blackout_s=window,
        options=options,
    )
