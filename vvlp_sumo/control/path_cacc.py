"""The PATH CACC (Rajamani, *Vehicle Dynamics and Control*, 2nd ed., 2012, eq. 7.39; Plexe's
CACC, CLOSED_LOOP.md): a constant spacing s with the predecessor's and the platoon leader's
commands and speeds over the V2V link,

    u = a1 u_p + a2 u_L + a3 (v - v_p) + a4 (v - v_L) + a5 (s - g)

a1 = 1 - C1, a2 = C1, a3 = -(2 xi - C1 (xi + sqrt(xi^2 - 1))) omega_n,
a4 = -(xi + sqrt(xi^2 - 1)) omega_n C1, a5 = -omega_n^2; C1 = 0.5, xi = 1, omega_n = 0.2 s^-1,
s = 5 m. The gap gain omega_n^2 = 0.04 s^-2 is small: gap noise barely matters. Without the link
it falls back to ACC with h = 1.2 s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .acc import Acc


@dataclass(frozen=True)
class PathCacc:
    c1: float = 0.5
    xi: float = 1.0
    omega_n_per_s: float = 0.2
    spacing_m_: float = 5.0
    fallback: Acc = field(default_factory=lambda: Acc(h_s=1.2))

    def gains(self) -> tuple[float, float, float, float, float]:
        root = np.sqrt(self.xi**2 - 1)
        a3 = -(2 * self.xi - self.c1 * (self.xi + root)) * self.omega_n_per_s
        a4 = -(self.xi + root) * self.omega_n_per_s * self.c1
        return 1 - self.c1, self.c1, a3, a4, -(self.omega_n_per_s**2)

    def command(self, s, v_des_m_s) -> np.ndarray:
        a1, a2, a3, a4, a5 = self.gains()
        u = (
            a1 * s.u_pred_m_s2
            + a2 * s.u_lead_m_s2
            + a3 * (s.v_m_s - s.v_pred_m_s)
            + a4 * (s.v_m_s - s.v_lead_m_s)
            + a5 * (self.spacing_m_ - s.gap_m)
        )
        return np.where(np.isfinite(u), u, self.fallback.command(s, v_des_m_s))

    def spacing_m(self, v_m_s) -> np.ndarray:
        return np.full(np.shape(v_m_s), self.spacing_m_)
