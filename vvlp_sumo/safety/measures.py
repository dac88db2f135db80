"""Surrogate safety measures of a follower (the ego) and the vehicle ahead of it, with the
definitions of SUMO's SSM device (SUMO docs, "Simulation/Output/SSM Device"; checked against
its output in tests/test_warnings.py):

* space gap g [m]: the target's rear bumper to the ego's front bumper (SUMO's
  ``vehicle.getLeader`` distance plus the ego's minGap; SSM's SGAP);
* closing speed dv = v_ego - v_target [m/s] (speeds along the lane);
* TTC = g / dv while dv > 0 (constant speeds assumed), else none (NaN: not closing in);
* DRAC = dv^2 / (2 g) while dv > 0: the deceleration that avoids the collision;
* MDRAC = dv / (2 (TTC - PRT)): the same after a perception-reaction time PRT (SSM's
  ``mdrac.prt``, 1 s); +inf where TTC <= PRT (no deceleration after the reaction helps);
* time gap TGAP = g / v_ego while v_ego > 0 (SSM's TGAP).
"""

from __future__ import annotations

import numpy as np

#: SSM's perception-reaction time for MDRAC (``device.ssm.mdrac.prt``) [s]
MDRAC_PRT_S = 1.0

#: measure name -> unit
MEASURES = {"ttc": "s", "drac": "m/s^2", "mdrac": "m/s^2", "tgap": "s"}


def ttc_s(gap_m, closing_m_s):
    """Time to collision [s]; 0 where the two already overlap (g <= 0: a collision, or SUMO's
    overlapping vehicles at a junction) while closing in; NaN where not closing in (dv <= 0) or
    unknown."""
    gap_m, closing_m_s = np.asarray(gap_m, float), np.asarray(closing_m_s, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(closing_m_s > 0, np.maximum(gap_m, 0.0) / closing_m_s, np.nan)


def drac_m_s2(gap_m, closing_m_s):
    """Deceleration rate to avoid the crash [m/s^2]; +inf where the two overlap (g <= 0) while
    closing in; NaN where not closing in."""
    gap_m, closing_m_s = np.asarray(gap_m, float), np.asarray(closing_m_s, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        drac = np.where(gap_m > 0, 0.5 * closing_m_s**2 / gap_m, np.inf)
        return np.where(closing_m_s > 0, drac, np.nan)


def mdrac_m_s2(gap_m, closing_m_s, prt_s: float = MDRAC_PRT_S):
    """DRAC after a reaction time ``prt_s`` [m/s^2]; +inf where TTC <= prt_s, NaN where not
    closing in."""
    ttc = ttc_s(gap_m, closing_m_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.where(ttc > prt_s, 0.5 * np.asarray(closing_m_s, float) / (ttc - prt_s), np.inf)
    return np.where(np.isnan(ttc), np.nan, value)


def tgap_s(gap_m, ego_speed_m_s):
    """Time gap [s]: the gap over the ego's speed; NaN where the ego stands."""
    gap_m, ego_speed_m_s = np.asarray(gap_m, float), np.asarray(ego_speed_m_s, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ego_speed_m_s > 0, gap_m / ego_speed_m_s, np.nan)


def all_measures(gap_m, closing_m_s, ego_speed_m_s) -> dict[str, np.ndarray]:
    """Every measure of :data:`MEASURES` by name."""
    return {
        "ttc": ttc_s(gap_m, closing_m_s),
        "drac": drac_m_s2(gap_m, closing_m_s),
        "mdrac": mdrac_m_s2(gap_m, closing_m_s),
        "tgap": tgap_s(gap_m, ego_speed_m_s),
    }
