"""What the run reads of SUMO's vehicles and persons: each vehicle's registry entry (size,
lights, equipment: once, at first sight) and every step's poses, parked vehicles and persons.

Equipment and light geometry come from SUMO ``<param>`` of the vehicle or its vType:
``vlp.equipped`` (true/false), ``vlp.lightHeight`` [m], ``vlp.lightInset`` [m], ``vlp.lightCount``;
vehicles without ``vlp.equipped`` are equipped with probability ``penetration`` (deterministic
per vehicle id and seed). Lights follow the configuration's lights policy
(:class:`vvlp_sumo.config.LightsConfig`) unless ``vlp.lights`` (on, off, front, rear) says
otherwise.
"""

from __future__ import annotations

import itertools
import math
import operator
import zlib

import numpy as np
import pandas as pd

from ..config import Config
from ..errors import VvlpError
from .history import Registry
from .vehicle_classes import lights_per_face

#: What SUMO reports as the position of a vehicle not placed yet (TraCI INVALID_DOUBLE_VALUE)
INVALID_POSITION_M = -1073741824.0
#: Default light height [m] (paper Table: ego lights at 1.1 m; same for targets: no height offset).
DEFAULT_LIGHT_HEIGHT_M = 1.1
#: Default inset of the lights from the vehicle's side [m]: a 1.8 m wide SUMO car then has a
#: 1.5 m light separation (paper Table: target width L = 1.5 m).
DEFAULT_LIGHT_INSET_M = 0.15


#: ``vlp.lights`` values: (front lights on, rear lights on)
LIGHTS_PARAM = {"on": (True, True), "off": (False, False), "front": (True, False), "rear": (False, True)}


def _param(api, vid: str, type_id: str, key: str) -> str:
    value = api.vehicle.getParameter(vid, key)
    return value if value != "" else api.vehicletype.getParameter(type_id, key)


def _float_param(text: str, default: float, what: str, vid: str) -> float:
    if text == "":
        return default
    try:
        value = float(text)
    except ValueError:
        raise VvlpError(f"vehicle {vid}: param {what}={text!r}: expected a number in metres") from None
    if not math.isfinite(value) or value < 0:
        raise VvlpError(f"vehicle {vid}: param {what}={text!r}: expected a non-negative number")
    return value


class FleetReader:
    """Reads SUMO's vehicles (libsumo's ``vehicle`` and ``person`` domains of ``api``) into the
    run's ``registry``; ``replay``: a replay whose recorded speeds and poses override SUMO's."""

    def __init__(self, api, registry: Registry, cfg: Config, seed: int, penetration: float, replay=None, gui=None):
        self.api, self.registry, self.cfg = api, registry, cfg
        self.seed, self.penetration, self.replay, self.gui = seed, penetration, replay, gui
        self.min_gap_m: list[float] = []  # SUMO's minGap of each registered vehicle [m]
        #: whether a vehicle has been seen above or below z = 0: the network has heights
        self.has_height = False

    def equipped(self, vid: str, type_id: str) -> bool:
        text = _param(self.api, vid, type_id, "vlp.equipped").strip().lower()
        if text in ("true", "1", "yes"):
            return True
        if text in ("false", "0", "no"):
            return False
        if text:
            raise VvlpError(f"vehicle {vid}: param vlp.equipped={text!r}: expected true or false")
        u = np.random.default_rng([self.seed, zlib.crc32(vid.encode())]).random()
        return bool(u < self.penetration)

    def lights(self, vid: str, type_id: str) -> tuple[tuple[bool, bool], bool]:
        """((front on, rear on) by day, set by ``vlp.lights``): that param if set (day and night),
        else the lights policy (config.LightsConfig; at night every light is on): on with
        probability ``day_on_share`` (deterministic per vehicle id and seed, independent of
        the equipment draw), else the daytime running lights."""
        text = _param(self.api, vid, type_id, "vlp.lights").strip().lower()
        if text:
            if text not in LIGHTS_PARAM:
                raise VvlpError(f"vehicle {vid}: param vlp.lights={text!r}: expected one of {', '.join(LIGHTS_PARAM)}")
            return LIGHTS_PARAM[text], True
        policy = self.cfg.lights
        u = np.random.default_rng([self.seed, zlib.crc32(vid.encode()), 1]).random()
        if u < policy.day_on_share:
            return (True, True), False
        return (policy.daytime_running_lights == "front", False), False

    def register(self, ids) -> None:
        """Registry entries (sizes, lights, equipment) of vehicles seen for the first time."""
        ls = self.api
        veh = ls.vehicle
        index = self.registry.index
        for vid in ids:
            if vid not in index:
                type_id = veh.getTypeID(vid)
                width = veh.getWidth(vid)
                count = lights_per_face(veh.getVehicleClass(vid), _param(ls, vid, type_id, "vlp.lightCount"), vid)
                # a single light sits on the centre line (inset half the width)
                inset = 0.5 * width if count == 1 else DEFAULT_LIGHT_INSET_M
                self.registry.add(
                    vid,
                    veh.getLength(vid),
                    width,
                    _float_param(
                        _param(ls, vid, type_id, "vlp.lightHeight"), DEFAULT_LIGHT_HEIGHT_M, "vlp.lightHeight", vid
                    ),
                    _float_param(_param(ls, vid, type_id, "vlp.lightInset"), inset, "vlp.lightInset", vid),
                    self.equipped(vid, type_id) and count > 0,
                    *self.lights(vid, type_id),
                    count,
                )
                self.min_gap_m.append(veh.getMinGap(vid))  # a vType constant: read once

    def poses(self, ids) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(registry indices, (n, 4) x, y, angle [rad], speed, and (n, 2) z [m] and slope [rad]
        or None on a flat network) of vehicles ``ids`` now."""
        veh = self.api.vehicle
        # map() over the ids: the per-vehicle reads without a Python frame per vehicle
        idx = np.fromiter(map(self.registry.index.__getitem__, ids), int, len(ids))
        xyz = np.fromiter(itertools.chain.from_iterable(map(veh.getPosition3D, ids)), float, 3 * len(ids))
        xyz = xyz.reshape(-1, 3)
        xy = xyz[:, :2]
        height = None
        if self.has_height or np.any(xyz[:, 2] != 0.0):
            # a network with z (tunnels, bridges, ramps): the heights and the road's slope,
            # read from the first vehicle above z = 0 on
            self.has_height = True
            slope = np.radians(np.fromiter(map(veh.getSlope, ids), float, len(ids)))
            height = np.column_stack([xyz[:, 2], slope])
        angle = np.radians(np.fromiter(map(veh.getAngle, ids), float, len(ids)))
        speeds = np.fromiter(map(veh.getSpeed, ids), float, len(ids))
        if self.replay is not None:  # moved vehicles: the recorded speed (SUMO's is from displacement)
            recorded = self.replay.speed_m_s
            speeds = np.array([recorded.get(vid, s) for vid, s in zip(ids, speeds)], float)
            if self.gui:
                # mid-step (after executeMove) SUMO has not applied moveToXY's exact pose yet (it
                # does at the step's end, where the GUI draws it): take the pose it was given
                for j, vid in enumerate(ids):
                    if vid in self.replay.pose:
                        xf, yf, angle_deg = self.replay.pose[vid]
                        xy[j], angle[j] = (xf, yf), math.radians(angle_deg)
        return idx, np.column_stack([xy, angle, speeds]), height

    def persons(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(registry indices, (k, 4) x, y, angle [rad], speed, (k, 2) z and slope 0) of SUMO's
        persons now: registered as ``person:<id>`` with their SUMO length and width, no lights
        (occluders only)."""
        api = self.api.person
        if api.getIDCount() == 0:
            return np.zeros(0, int), np.zeros((0, 4)), np.zeros((0, 2))
        pids = api.getIDList()
        reg = self.registry
        for pid in pids:
            key = f"person:{pid}"
            if key not in reg.index:
                reg.add(key, api.getLength(pid), api.getWidth(pid), 0.0, 0.0, False, (False, False), True, 0)
                self.min_gap_m.append(0.0)
        idx = np.fromiter((reg.index[f"person:{pid}"] for pid in pids), int, len(pids))
        xyz = np.fromiter(itertools.chain.from_iterable(map(api.getPosition3D, pids)), float, 3 * len(pids))
        xyz = xyz.reshape(-1, 3)
        angle = np.radians(np.fromiter(map(api.getAngle, pids), float, len(pids)))
        speed = np.fromiter(map(api.getSpeed, pids), float, len(pids))
        placed = xyz[:, 0] != INVALID_POSITION_M
        state = np.column_stack([xyz[:, :2], angle, speed])[placed]
        return idx[placed], state, np.column_stack([xyz[:, 2], np.zeros(len(pids))])[placed]

    def parked_now(self, ids, idx: np.ndarray, speed_m_s: np.ndarray) -> np.ndarray:
        """(registered vehicles,) bool: parked now (SUMO's parking stop: off the lane), asked of
        SUMO for the vehicles standing still only, and only where parked vehicles are left out
        (``lights.parked = "off"``; else none counts as parked)."""
        parked = np.zeros(len(self.registry.ids), bool)
        still = np.flatnonzero(speed_m_s == 0.0) if self.cfg.lights.parked == "off" else np.zeros(0, int)
        if still.size:
            veh = self.api.vehicle
            # SUMO's stop state, bit 1: parking (what TraCI's isStoppedParking tests, read without
            # its Python layers: a city has hundreds of vehicles standing at every step)
            state = np.fromiter(map(veh.getStopState, (ids[j] for j in still.tolist())), np.int64, still.size)
            parked[idx[still]] = (state & 2) == 2
        return parked

    def context(self, ids, idx: np.ndarray, speed_m_s: np.ndarray, lanes, categorical: bool = True) -> dict:
        """The SUMO context of the present vehicles ``ids`` (registry indices ``idx``, the
        vehicles first, persons after), by registry index: speed [m/s], lane and edge (codes of
        ``lanes``, :class:`.network.LaneCodes`, -1: none; as categoricals over its lanes and
        edges with ``categorical``, where a table takes them as columns), SUMO's leader within
        the receivers' range (-1: none) and the bumper-to-bumper gap to it [m]."""
        veh = self.api.vehicle
        n = len(self.registry.ids)
        v_idx = idx[: len(ids)]  # the vehicles (persons follow them): the context is theirs
        speed = np.full(n, np.nan)
        speed[idx] = speed_m_s
        lane = np.full(n, -1)
        lane[v_idx] = lanes.codes(list(map(veh.getLaneID, ids)))
        edge = lanes.edge_of(lane)
        if categorical:
            lane_dtype, edge_dtype = lanes.dtypes()
            lane = pd.Categorical.from_codes(lane, dtype=lane_dtype)
            edge = pd.Categorical.from_codes(edge, dtype=edge_dtype)
        # SUMO's leader on the lane ahead and the bumper-to-bumper gap to it (getLeader's distance
        # excludes the follower's minGap: SUMO's TraCI vehicle reference)
        index = self.registry.index
        leader, leader_gap = np.full(n, -1), np.full(n, np.nan)
        # (libsumo's getLeader gives None where there is none, else (leader id, distance [m]))
        found = list(map(veh.getLeader, ids, itertools.repeat(self.cfg.qrx.max_range_m)))
        some = np.flatnonzero(np.fromiter(map(bool, found), bool, len(found)))
        hits = list(itertools.compress(found, found))
        lead = np.fromiter(map(index.get, map(operator.itemgetter(0), hits), itertools.repeat(-1)), int, len(hits))
        distance_m = np.fromiter(map(operator.itemgetter(1), hits), float, len(hits))
        known = lead >= 0
        has = v_idx[some[known]]
        leader[has] = lead[known]
        leader_gap[has] = distance_m[known] + np.asarray(self.min_gap_m)[has]
        return {"speed_m_s": speed, "lane": lane, "edge": edge, "leader": leader, "leader_gap_m": leader_gap}
