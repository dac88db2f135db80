"""The relative trajectory of our SUMO platoon scenario (ES6/ES7's default): follower ``p2``'s
front receivers and its leader ``p1``'s tail lights over 1 s in the curve.

The SUMO poses (0.1 s steps, linear in between: :class:`vvlp_sumo.cosim.history.PoseHistory`)
are sampled at 1 kHz and put into p1's receiver frame (:func:`vvlp_sumo.relative.from_vehicles`).
The window starts at 32.9 s: the 1 s with the fastest relative motion of that pair over the
run (mean 13.1 m/s = 47 km/h at a 19 m gap, as the leader sweeps across the follower's view in
the curve), close to the survey's platooning trajectory (49.26 km/h mean relative speed, survey
ES6). Scanned once over the whole run (pairs p1/p0, p2/p1, p4/p3: 16.8, 13.1, 12.3 m/s).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..relative import RelativeTrajectory, from_vehicles

EGO, TARGET = "p2", "p1"
BEGIN_S, DURATION_S = 32.9, 1.0
SAMPLE_RATE_HZ = 1000.0


@lru_cache(maxsize=1)
def platoon_trajectory() -> RelativeTrajectory:
    from ..config import preset
    from ..cosim.runner import SumoRun
    from ..cosim.scenarios import resolve_scenario

    # SUMO alone up to the window (warm-up), then steps whose poses the run keeps (no methods,
    # nothing written)
    run = SumoRun(resolve_scenario("platoon"), preset("physics"), [], duration_s=DURATION_S + 0.2, begin_s=BEGIN_S)
    with run:
        run.history.resize(int((DURATION_S + 0.5) / 0.1) + 4)  # every pose of the window
        while run.t_s < BEGIN_S + DURATION_S + 0.1 - 1e-9:
            run.step()
        t = BEGIN_S + np.arange(int(DURATION_S * SAMPLE_RATE_HZ) + 1) / SAMPLE_RATE_HZ
        ix = run.registry.index
        ego = run.history.vehicles_at(t, np.full(t.size, ix[EGO]))
        target = run.history.vehicles_at(t, np.full(t.size, ix[TARGET]))
    return from_vehicles(ego, target, SAMPLE_RATE_HZ)
