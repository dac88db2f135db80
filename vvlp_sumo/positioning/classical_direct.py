"""Classical fixes with direct measurements, and the survey's hybrid (survey Table III,
Section III-C).

* ``direct_bearing`` - triangulation from theta_11 (RX 1) and theta_21 (RX 2) (Soner, TVT):
  x = y tan theta_11, x - L = y tan theta_21.
* ``direct_range`` - trilateration from d_11 and d_21 (Bechadergue): x = (d_11^2 - d_21^2 + L^2)
  / (2 L), y = sqrt(d_11^2 - x^2).
* ``hybrid`` - the survey's new method: x from triangulation, y from trilateration.
"""

from __future__ import annotations

import numpy as np

from .base import Estimator, Fix, PairMeasurements
from .jacobians import BEARING, RANGE, direct_crlb_xy


def triangulate(theta_1: np.ndarray, theta_2: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, degenerate) from bearings at (0, 0) and (L, 0)."""
    t1, t2 = np.tan(theta_1), np.tan(theta_2)
    denom = t1 - t2
    degenerate = np.abs(denom) < 1e-9  # parallel bearings
    with np.errstate(divide="ignore", invalid="ignore"):
        y = L / denom
    return y * t1, y, degenerate


def trilaterate(d_1: np.ndarray, d_2: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, degenerate) from ranges to (0, 0) and (L, 0); y > 0 root."""
    x = (d_1**2 - d_2**2 + L**2) / (2 * L)
    disc = d_1**2 - x**2
    return x, np.sqrt(np.where(disc > 0, disc, np.nan)), disc <= 0


class DirectBearing(Estimator):
    name = "direct_bearing"
    reference = "Soner & Coleri, IEEE TVT (QRX triangulation)"
    needs = "bearing of TX 1 at both RXs"

    def estimate(self, m: PairMeasurements) -> Fix:
        th1, th2 = m.bearing_rad[:, 0, 0], m.bearing_rad[:, 1, 0]
        x, y, deg = triangulate(th1, th2, m.rx_separation_m)
        return Fix.from_xy(x, y, ~np.isfinite(th1) | ~np.isfinite(th2), deg)

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        s = m.bearing_std_rad
        return direct_crlb_xy(BEARING, tx1_xy, m.rx_separation_m, s[:, 0, 0], s[:, 1, 0])


class DirectRange(Estimator):
    name = "direct_range"
    reference = "Bechadergue et al. (trilateration)"
    needs = "range of TX 1 at both RXs"

    def estimate(self, m: PairMeasurements) -> Fix:
        d1, d2 = m.range_m[:, 0, 0], m.range_m[:, 1, 0]
        x, y, deg = trilaterate(d1, d2, m.rx_separation_m)
        return Fix.from_xy(x, y, ~np.isfinite(d1) | ~np.isfinite(d2), deg)

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        s = m.range_std_m
        return direct_crlb_xy(RANGE, tx1_xy, m.rx_separation_m, s[:, 0, 0], s[:, 1, 0])


class Hybrid(Estimator):
    name = "hybrid"
    reference = "Soner et al., survey Section III-C (new)"
    needs = "bearing and range of TX 1 at both RXs"

    def estimate(self, m: PairMeasurements) -> Fix:
        return self.combine(DirectBearing().estimate(m), DirectRange().estimate(m), m)

    @staticmethod
    def combine(fb: Fix, fr: Fix, m: PairMeasurements) -> Fix:
        """The hybrid fix from the direct-bearing and direct-range fixes of the same pairs."""
        b, r = m.bearing_rad, m.range_m
        missing = ~(
            np.isfinite(b[:, 0, 0]) & np.isfinite(b[:, 1, 0]) & np.isfinite(r[:, 0, 0]) & np.isfinite(r[:, 1, 0])
        )
        return Fix.from_xy(fb.x_m, fr.y_m, missing, (fb.reason != 0) | (fr.reason != 0))

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        """Per axis, the bound of the method each coordinate comes from."""
        return DirectBearing().crlb_xy_m2(tx1_xy, m)[0], DirectRange().crlb_xy_m2(tx1_xy, m)[1]
