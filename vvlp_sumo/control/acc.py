"""Adaptive cruise control with a constant time gap (Rajamani, *Vehicle Dynamics and Control*,
2nd ed., 2012, eq. 6.18; Plexe's ACC, CLOSED_LOOP.md):

    u = -(1 / h) (v - v_p + lambda (h v + r - g))

with the follower's speed v, the predecessor's v_p and the bumper gap g as the follower
measures them; h the time gap [s], r the standstill distance (2 m), lambda = 0.1 s^-1. A cruise
control u_cc = -k_p (v - v_des), |u_cc| <= 1.5 m/s^2 (k_p = 1 s^-1; Rajamani eq. 5.5 with no
integral term) takes over beyond the radar range (250 m), without a measured predecessor, or
where it asks for less. String stable for h > 2 (delay + tau) (Xiao, Darbha, Gao 2008): about
h > 1.0 s with the 0.5 s engine lag.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Plexe's defaults: lambda [1/s], standstill distance [m], cruise gain [1/s], cruise limit
#: [m/s^2], the range beyond which the cruise control drives [m]
LAMBDA_PER_S = 0.1
STANDSTILL_M = 2.0
CRUISE_KP_PER_S = 1.0
CRUISE_LIMIT_M_S2 = 1.5
RANGE_M = 250.0


@dataclass(frozen=True)
class Acc:
    """ACC with time gap ``h_s`` toward the cruise speed ``v_des_m_s``."""

    h_s: float = 1.2
    lambda_per_s: float = LAMBDA_PER_S
    standstill_m: float = STANDSTILL_M

    def command(self, s, v_des_m_s) -> np.ndarray:
        """u [m/s^2] per follower from a :class:`.loop.Inputs` ``s``."""
        return acc_command(s.v_m_s, s.v_pred_m_s, s.gap_m, v_des_m_s, self.h_s, self.lambda_per_s, self.standstill_m)

    def spacing_m(self, v_m_s) -> np.ndarray:
        """The desired bumper gap at speed v (the spacing error's reference)."""
        return self.standstill_m + self.h_s * np.asarray(v_m_s, float)


def cruise_command(v_m_s, v_des_m_s) -> np.ndarray:
    """The cruise control's u [m/s^2]."""
    u = -CRUISE_KP_PER_S * (np.asarray(v_m_s, float) - v_des_m_s)
    return np.clip(u, -CRUISE_LIMIT_M_S2, CRUISE_LIMIT_M_S2)


def acc_command(v_m_s, v_pred_m_s, gap_m, v_des_m_s, h_s, lambda_per_s=LAMBDA_PER_S, standstill_m=STANDSTILL_M):
    """ACC's u [m/s^2], the cruise control's where it asks for less, the predecessor is beyond
    the range or not measured (NaN gap)."""
    v, g = np.asarray(v_m_s, float), np.asarray(gap_m, float)
    u_acc = -(v - np.asarray(v_pred_m_s, float) + lambda_per_s * (h_s * v + standstill_m - g)) / h_s
    u_cc = cruise_command(v, v_des_m_s)
    with np.errstate(invalid="ignore"):
        cruise = ~np.isfinite(u_acc) | (g > RANGE_M) | (u_cc < u_acc)
    return np.where(cruise, u_cc, u_acc)
