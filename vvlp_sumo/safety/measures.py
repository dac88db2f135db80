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


def box_measures(
    centre_xy_m, velocity_xy_m_s, heading_rad, ego_size_m, target_size_m, prt_s: float = MDRAC_PRT_S
) -> dict[str, np.ndarray]:
    """The measures of a target that is not the ego's leader (crossing, oncoming, on an adjacent
    lane ahead): both vehicles as rectangles that keep their velocities (ours; SSM's crossing
    measures use the junction's conflict areas, which a receiver does not see).

    In the ego's vehicle frame (x right, y ahead, origin at the ego's centre): the target's
    centre ``centre_xy_m`` (n, 2), its velocity relative to the ego ``velocity_xy_m_s`` (n, 2),
    its heading relative to the ego's ``heading_rad`` (n,) (clockwise, as SUMO's angles: the
    target drives along (sin h, cos h)); sizes (length, width) [m] as (n, 2).

    * gap_m: the separating-axis gap, the largest separation of the two rectangles'
      projections on their four edge normals (Ericson, "Real-Time Collision Detection", 2005,
      sect. 4.4); the bumper gap for two vehicles in line; negative where they overlap;
    * closing_m_s: the relative speed |v| (the leader's closing speed for two in line);
    * TTC: the first instant the rectangles touch moving at their velocities, from the same four
      projections (each is an interval of time; the rectangles touch where all four overlap:
      the separating-axis test of moving boxes, Ericson sect. 5.5.8); NaN if they never do; 0
      where they overlap while their centres close in;
    * DRAC = |v| / (2 TTC) and MDRAC = |v| / (2 (TTC - PRT)): the deceleration of the relative
      motion that stops it before contact (for two in line SSM's dv^2 / (2 g) and its MDRAC);
    * TGAP: NaN (a time headway is a follower's measure)."""
    p = np.asarray(centre_xy_m, float).reshape(-1, 2)
    v = np.asarray(velocity_xy_m_s, float).reshape(-1, 2)
    h = np.asarray(heading_rad, float).ravel()
    ego = np.asarray(ego_size_m, float).reshape(-1, 2) / 2  # half length, half width
    tgt = np.asarray(target_size_m, float).reshape(-1, 2) / 2
    ahead, right = np.stack([np.sin(h), np.cos(h)], -1), np.stack([np.cos(h), -np.sin(h)], -1)
    axes = (np.broadcast_to([1.0, 0.0], p.shape), np.broadcast_to([0.0, 1.0], p.shape), ahead, right)
    lo, hi = np.zeros(len(p)), np.full(len(p), np.inf)
    gap = np.full(len(p), -np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for a in axes:
            dot = lambda b, a=a: b[:, 0] * a[:, 0] + b[:, 1] * a[:, 1]
            radius = ego[:, 1] * np.abs(a[:, 0]) + ego[:, 0] * np.abs(a[:, 1])  # ego: width across x
            radius += tgt[:, 0] * np.abs(dot(ahead)) + tgt[:, 1] * np.abs(dot(right))
            c, s = dot(p), dot(v)
            gap = np.maximum(gap, np.abs(c) - radius)
            # |c + s t| <= radius over [t0, t1] (all t where s = 0 and |c| <= radius, else none)
            t0, t1 = (-radius - c) / s, (radius - c) / s
            t0, t1 = np.where(s > 0, t0, t1), np.where(s > 0, t1, t0)
            still = s == 0
            t0 = np.where(still, np.where(np.abs(c) <= radius, -np.inf, np.inf), t0)
            t1 = np.where(still, np.where(np.abs(c) <= radius, np.inf, -np.inf), t1)
            lo, hi = np.maximum(lo, t0), np.minimum(hi, t1)
        speed = np.hypot(v[:, 0], v[:, 1])
        ttc = np.where(lo <= hi, lo, np.nan)
        overlapping = gap <= 0
        approaching = (p[:, 0] * v[:, 0] + p[:, 1] * v[:, 1]) < 0
        ttc = np.where(overlapping, np.where(approaching, 0.0, np.nan), ttc)
        drac = np.where(ttc > 0, 0.5 * speed / ttc, np.inf)
        mdrac = np.where(ttc > prt_s, 0.5 * speed / (ttc - prt_s), np.inf)
    known = np.isfinite(ttc)
    return {
        "gap_m": gap,
        "closing_m_s": speed,
        "ttc": ttc,
        "drac": np.where(known, drac, np.nan),
        "mdrac": np.where(known, mdrac, np.nan),
        "tgap": np.full(len(p), np.nan),
    }
