"""Ploeg's CACC (Ploeg, Scheepers, van Nunen, van de Wouw, Nijmeijer, ITSC 2011; Plexe's
PLOEG, CLOSED_LOOP.md): the command's rate

    du/dt = (1 / h) (-u + k_p (g - r - h v) + k_d (v_p - v - h a) + u_p)

integrated over the step (u_k = u_{k-1} + dt du/dt), with the predecessor's command u_p over
the V2V link; h = 0.5 s, k_p = 0.2 s^-2, k_d = 0.7 s^-1, r = 2 m. Without the link (lost, or a
predecessor outside the platoon) it falls back to ACC with h = 1.2 s, as Ploeg et al. (T-ITS
2015) degrade to ACC.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .acc import STANDSTILL_M, Acc


@dataclass(frozen=True)
class Ploeg:
    h_s: float = 0.5
    kp_per_s2: float = 0.2
    kd_per_s: float = 0.7
    standstill_m: float = STANDSTILL_M
    fallback: Acc = field(default_factory=lambda: Acc(h_s=1.2))

    def command(self, s, v_des_m_s) -> np.ndarray:
        rate = (
            -s.u_prev_m_s2
            + self.kp_per_s2 * (s.gap_m - self.standstill_m - self.h_s * s.v_m_s)
            + self.kd_per_s * (s.v_pred_m_s - s.v_m_s - self.h_s * s.a_m_s2)
            + s.u_pred_m_s2
        ) / self.h_s
        u = s.u_prev_m_s2 + rate * s.dt_s
        return np.where(np.isfinite(u), u, self.fallback.command(s, v_des_m_s))

    def spacing_m(self, v_m_s) -> np.ndarray:
        return self.standstill_m + self.h_s * np.asarray(v_m_s, float)
