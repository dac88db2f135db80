"""Classical fixes with differential measurements (survey Table III). Both assume longitudinally
parallel vehicles with TX separation equal to the RX separation L, i.e. TX 2 = TX 1 + (L, 0);
otherwise they are biased (survey ES2/ES3).

* ``differential_bearing`` (Soner & Coleri, tech. report): a_1 = theta_11 - theta_21,
  a_2 = theta_12 - theta_22. With u = x/y, v = L/y: cot a_1 - cot a_2 = -2u... closed form
  u = (cot a_2 - cot a_1) / 2, v = (1 + u^2) / (cot a_1 + u).
* ``differential_range`` (Roberts, PDOA): D_1 = d_11 - d_21, D_2 = d_12 - d_22;
  r = d_11 = (2 L^2 - D_1^2 - D_2^2) / (2 (D_2 - D_1)), x = (L^2 - D_1^2 + 2 r D_1) / (2 L),
  y = sqrt(r^2 - x^2).
"""

from __future__ import annotations

import numpy as np

from .base import Estimator, Fix, PairMeasurements
from .jacobians import BEARING, RANGE, differential_crlb_xy


def _missing(a: np.ndarray) -> np.ndarray:
    return ~np.isfinite(a).reshape(a.shape[0], -1).all(-1)


class DifferentialBearing(Estimator):
    name = "differential_bearing"
    reference = "Soner & Coleri, technical report (differential bearing)"
    needs = "bearings of both TXs at both RXs (parallel vehicles, TX separation = L)"

    def estimate(self, m: PairMeasurements) -> Fix:
        b = m.bearing_rad
        a1, a2 = b[:, 0, 0] - b[:, 1, 0], b[:, 0, 1] - b[:, 1, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            c1, c2 = 1 / np.tan(a1), 1 / np.tan(a2)
            u = (c2 - c1) / 2
            v = (1 + u**2) / (c1 + u)
            y = m.rx_separation_m / v
        return Fix.from_xy(u * y, y, _missing(b), ~(v > 0))

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        return differential_crlb_xy(BEARING, tx1_xy, m.rx_separation_m, m.bearing_std_rad)


class DifferentialRange(Estimator):
    name = "differential_range"
    reference = "Roberts et al. (PDOA, closed form)"
    needs = "ranges of both TXs at both RXs (parallel vehicles, TX separation = L)"

    def estimate(self, m: PairMeasurements) -> Fix:
        d, L = m.range_m, m.rx_separation_m
        d1, d2 = d[:, 0, 0] - d[:, 1, 0], d[:, 0, 1] - d[:, 1, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = (2 * L**2 - d1**2 - d2**2) / (2 * (d2 - d1))
            x = (L**2 - d1**2 + 2 * r * d1) / (2 * L)
            disc = r**2 - x**2
            y = np.sqrt(np.where(disc > 0, disc, np.nan))
        return Fix.from_xy(x, y, _missing(d), ~(disc > 0) | ~(r > 0))

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        return differential_crlb_xy(RANGE, tx1_xy, m.rx_separation_m, m.range_std_m)
