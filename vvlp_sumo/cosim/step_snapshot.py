"""Each SUMO step's vehicles and persons into the pose history: registered, placed, parked,
teleports broken off, and the SUMO context (speeds, lanes, edges, leaders) when a table takes it.
What is read of SUMO is :mod:`.fleet_reader`'s; this module decides what a step keeps."""

from __future__ import annotations

import numpy as np

from .fleet_reader import INVALID_POSITION_M, FleetReader
from .history import PoseHistory, Snapshot
from .network import LaneCodes, codes_of


class StepSnapshots:
    """Snapshots of SUMO's fleet into ``history`` through ``reader``. ``context``: read the SUMO
    context of the rows (a table takes it); ``underground``: mark the vehicles in a tunnel
    (buildings block no link between two of them); ``forget(idx)``: called with the vehicles
    SUMO teleported in a step (their pairs' per-pair state restarts); ``row_context``: the
    estimates rows take the context as columns (its lanes and edges as categoricals, else their
    codes)."""

    def __init__(
        self,
        api,
        reader: FleetReader,
        history: PoseHistory,
        lanes: LaneCodes,
        forget,
        context: bool,
        underground: bool,
        row_context: bool = True,
    ):
        self.api, self.reader, self.history, self.lanes = api, reader, history, lanes
        self.registry = history.registry
        self._forget = forget
        self.context, self.underground = context or underground, underground
        self.row_context = row_context
        #: which registered vehicles are parked at the latest snapshot
        self.parked = np.zeros(0, bool)
        #: SUMO persons among the latest snapshot's present "vehicles" (occluders)
        self.persons_present = 0
        #: teleports SUMO reported while VLP ran (each breaks off a vehicle's motion)
        self.teleports = 0

    def take(self, t_s: float):
        """Read SUMO's vehicles now (time ``t_s``) into the history; returns (registry indices
        present, their equipment, the SUMO context of the rows by registry index: empty when no
        table takes it)."""
        ids = self.api.vehicle.getIDList()
        reader = self.reader
        reader.register(ids)
        idx, state, height = reader.poses(ids)
        placed = state[:, 0] != INVALID_POSITION_M
        if not placed.all():  # added in this step, placed at its end (GUI, mid-step): next step
            ids = [v for v, ok in zip(ids, placed) if ok]
            idx, state = idx[placed], state[placed]
            height = None if height is None else height[placed]
        # pedestrians (SUMO's person domain) occlude: present like vehicles without lights
        p_idx, p_state, p_height = reader.persons()
        self.parked = reader.parked_now(ids, idx, state[:, 3])
        self.persons_present = p_idx.size
        if p_idx.size:
            if height is not None:  # (the vehicles' heights are read on any network with z)
                height = np.concatenate([height, p_height])
            idx, state = np.concatenate([idx, p_idx]), np.concatenate([state, p_state])
        self.history.push(Snapshot(t_s, idx, *state.T, *(() if height is None else height.T)))
        self._break_off_teleports()
        equipped = np.asarray(self.registry.equipped, bool)[idx] & ~self.parked[idx]
        if not self.context:
            return idx, equipped, {}  # no table takes the SUMO context: lanes and leaders not read
        ctx = reader.context(ids, idx, state[:, 3], self.lanes, categorical=self.row_context)
        if self.underground:
            ctx["underground"] = self.lanes.in_tunnel(codes_of(ctx["edge"]))
        return idx, equipped, ctx

    def _break_off_teleports(self) -> None:
        """Vehicles SUMO teleported in the latest step (its own lists: a jam's teleport moves a
        vehicle along its route in one step) have no motion across it: their poses before the
        latest snapshot are dropped (no link, fix or relation interpolated over the jump) and
        their pairs' running-fix inputs and tracks restart."""
        sim = self.api.simulation
        moved = set(sim.getStartingTeleportIDList()) | set(sim.getEndingTeleportIDList())
        index = self.registry.index
        idx = np.array(sorted(index[v] for v in moved if v in index), int)
        if idx.size:
            self.teleports += idx.size
            self.history.forget_before_latest(idx)
            self._forget(idx)
