"""SUMO's own Plexe controller as the reference of ours: the same scenario with the followers'
vType switched to carFollowModel CC (compiled into PyPI's SUMO; CLOSED_LOOP.md) and its ACC
selected through the CC parameters (``carFollowModel.ccac`` = 1, ``ccaht`` the time gap,
``ccds`` the cruise speed), the leader driven as our loop drives it (its profile through the
engine lag, :func:`.loop.leader_drive`), the platoon placed as
:func:`.loop.place_platoon` does. CC reads the true gap inside SUMO: a check of our ACC on true
inputs (tests/test_control.py), not a controller to build on.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

from ..cosim.scenarios import config_inputs
from .acc import Acc
from .loop import leader_drive, place_platoon, platoon_members
from .profiles import parse_profile


def cc_acc_speeds(sumocfg: str | Path, h_s: float, duration_s: float) -> pd.DataFrame:
    """time_s (after each step), vehicle, speed_m_s of every platoon member, SUMO's CC ACC
    driving the followers; libsumo in this process (no other simulation may be open)."""
    import libsumo as api

    sumocfg = Path(sumocfg)
    inputs = config_inputs(sumocfg)
    with tempfile.TemporaryDirectory() as tmp:
        routes = Path(tmp) / "cc.rou.xml"
        tree = ET.parse(inputs["route-files"][0])
        for vtype in tree.getroot().iter("vType"):
            if vtype.get("id") == "follower":
                vtype.set("carFollowModel", "CC")
                vtype.set("lanesCount", "1")
                vtype.set("tauEngine", "0.5")
        tree.write(routes)
        quiet = ["--no-step-log", "true", "--no-warnings", "true"]
        api.start(["sumo", "-c", str(sumocfg), "--route-files", str(routes), *quiet])
        try:
            return _drive(api, h_s, duration_s)
        finally:
            api.close()


def _drive(api, h_s: float, duration_s: float) -> pd.DataFrame:
    while not api.vehicle.getIDList():
        api.simulationStep()
    members = platoon_members(api, "the CC reference")
    lead, followers = members[0], members[1:]
    profile = parse_profile(api.vehicle.getParameter(lead, "control.profile"), f"{lead} control.profile")
    t0, dt = api.simulation.getTime(), api.simulation.getDeltaT()
    place_platoon(api, members, Acc(h_s=h_s).spacing_m, profile.speed_m_s(t0))
    for v in followers:  # SUMO's own ACC from here on, its checks on
        api.vehicle.setSpeed(v, -1)
        api.vehicle.setSpeedMode(v, 31)
        for key, value in (("ccac", 1), ("ccaht", h_s), ("ccds", api.vehicle.getMaxSpeed(v))):
            api.vehicle.setParameter(v, f"carFollowModel.{key}", str(value))
    leader = leader_drive(api, lead, profile)
    rows = []
    for _ in range(int(round(duration_s / dt))):
        t = api.simulation.getTime()
        v_next, _ = leader.next_speed(t, api.vehicle.getSpeed(lead), api.vehicle.getAcceleration(lead), dt)
        api.vehicle.setSpeed(lead, v_next)
        api.simulationStep()
        t = api.simulation.getTime()
        rows += [(t, v, api.vehicle.getSpeed(v)) for v in members]
    frame = pd.DataFrame(rows, columns=["time_s", "vehicle", "speed_m_s"])
    return frame.assign(time_s=np.round(frame["time_s"], 9))
