"""Running fixes with direct measurements (survey Table III): one RX (RX 1) and one TX (TX 1),
two consecutive measurements, and the TX's displacement D = d_v (cos alpha_v, sin alpha_v)
relative to the receiver between them, reported over VLC (Soner, PIMRC; tech. report).
alpha_v is counter-clockwise from the face frame's +x axis; the fix is for the later instant.

* ``running_bearing``: p_1 = s_1 u(theta_1), p_1 - D = s_0 u(theta_0), u(t) = (sin t, cos t).
* ``running_range``: |p_1| = d_1, |p_1 - D| = d_0; of the two circle intersections the one with
  y > 0, and if both are in front, the one with the larger y (documented choice: a range-only
  running fix cannot tell them apart).
"""

from __future__ import annotations

import numpy as np

from ..reasons import Reason
from .base import Estimator, Fix, PairMeasurements
from .jacobians import BEARING, RANGE, running_crlb_xy


def _displacement(m: PairMeasurements) -> tuple[np.ndarray, np.ndarray]:
    return m.displacement_xy_m


def _no_baseline(m: PairMeasurements) -> np.ndarray:
    """A reported displacement within 3 sigma of zero carries no baseline for the fix."""
    return np.abs(m.displacement_m) < 3 * m.displacement_std_m


class RunningBearing(Estimator):
    name = "running_bearing"
    reference = "Soner & Coleri, IEEE PIMRC (running fix, bearing)"
    needs = "two consecutive bearings of TX 1 at RX 1 and the reported displacement"

    def estimate(self, m: PairMeasurements) -> Fix:
        t0, t1 = m.prev_bearing_rad[:, 0, 0], m.bearing_rad[:, 0, 0]
        dx, dy = _displacement(m)
        det = np.sin(t0 - t1)  # det [u1, -u0]
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = (-dx * np.cos(t0) + np.sin(t0) * dy) / det
        missing = ~np.isfinite(t0) | ~np.isfinite(t1) | ~np.isfinite(dx)
        return Fix.from_xy(
            s1 * np.sin(t1), s1 * np.cos(t1), missing, (np.abs(det) < 1e-9) | ~(s1 > 0) | _no_baseline(m)
        )

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        return running_crlb_xy(BEARING, tx1_xy, *_displacement(m), m.bearing_std_rad[:, 0, 0])


class RunningRange(Estimator):
    name = "running_range"
    reference = "Soner & Coleri, technical report (running fix, range)"
    needs = "two consecutive ranges of TX 1 at RX 1 and the reported displacement"

    def estimate(self, m: PairMeasurements) -> Fix:
        r0, r1 = m.prev_range_m[:, 0, 0], m.range_m[:, 0, 0]
        dx, dy = _displacement(m)
        dd = np.hypot(dx, dy)
        with np.errstate(divide="ignore", invalid="ignore"):
            ux, uy = dx / dd, dy / dd
            a = (r1**2 - r0**2 + dd**2) / (2 * dd)
            disc = r1**2 - a**2
            survey = m.running_range_root == "survey_plus_clipped"
            if survey:  # cos(psi) = a / r1 clipped to [-1, 1]: where the circles miss, p = +-r1 u
                a = r1 * np.clip(a / r1, -1.0, 1.0)
                b = np.sqrt(np.maximum(r1**2 - a**2, 0.0))
            else:
                b = np.sqrt(np.where(disc > 0, disc, np.nan))
        # the intersections: the displacement's direction turned by +psi (counter-clockwise) or -psi
        cand = [(a * ux - s * b * uy, a * uy + s * b * ux) for s in (1.0, -1.0)]
        pick_first = np.ones_like(a, bool) if survey else cand[0][1] >= cand[1][1]
        x = np.where(pick_first, cand[0][0], cand[1][0])
        y = np.where(pick_first, cand[0][1], cand[1][1])
        missing = ~np.isfinite(r0) | ~np.isfinite(r1) | ~np.isfinite(dd)
        no_meet = np.zeros_like(missing) if survey else ~(disc > 0)
        baseline = (dd > 0) & ~_no_baseline(m)
        fix = Fix.from_xy(x, y, missing, no_meet | ~baseline)
        # circles that do not meet across a baseline: NO_INTERSECTION
        fix.reason[no_meet & baseline & ~missing & (fix.reason == Reason.DEGENERATE_GEOMETRY)] = Reason.NO_INTERSECTION
        return fix

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        return running_crlb_xy(RANGE, tx1_xy, *_displacement(m), m.range_std_m[:, 0, 0])
