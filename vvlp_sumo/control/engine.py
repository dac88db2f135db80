"""The drivetrain between a controller's command and the vehicle: Plexe's first-order lag
(CLOSED_LOOP.md; SUMO's ``FirstOrderLagModel`` of carFollowModel CC, whose discrete form and
limits these are, so that the reference check against SUMO's own ACC is exact).

With step dt and time constant tau, the acceleration follows the command u as
a_k = alpha u_k + (1 - alpha) a_{k-1}, alpha = dt / (tau + dt), clipped to [-decel, accel]
(the vType's limits); the speed then moves by a_k dt and never below 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Plexe's engine time constant (carFollowModel CC ``tauEngine``) [s]
TAU_S = 0.5


@dataclass(frozen=True)
class FirstOrderLag:
    """The lag ``tau_s`` [s] and the vType's acceleration limits [m/s^2] (arrays per vehicle or
    scalars)."""

    accel_m_s2: np.ndarray | float
    decel_m_s2: np.ndarray | float
    tau_s: float = TAU_S

    def next_speed(self, speed_m_s, accel_m_s2, command_m_s2, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(speed after the step [m/s], the acceleration applied [m/s^2]) from the speed and
        acceleration now (SUMO's, the latter (v_k - v_{k-1}) / dt) and the command. A command
        that would reverse the vehicle within the step asks for stopping only."""
        v = np.asarray(speed_m_s, float)
        u = (np.maximum(0.0, v + np.asarray(command_m_s2, float) * dt_s) - v) / dt_s
        alpha = dt_s / (self.tau_s + dt_s)
        a = np.minimum(self.accel_m_s2, np.maximum(-self.decel_m_s2, alpha * u + (1 - alpha) * np.asarray(accel_m_s2)))
        return np.maximum(0.0, v + a * dt_s), a
