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

from ..jit import inline_kernel, kernel
from ..reasons import Reason
from .base import Estimator, Fix, PairMeasurements, fix_reason_at
from .jacobians import BEARING, RANGE, direct_crlb_xy

_DEGENERATE, _NO_INTERSECTION = int(Reason.DEGENERATE_GEOMETRY), int(Reason.NO_INTERSECTION)


@inline_kernel
def bearing_fix_at(tan_1, tan_2, L):
    """(x, y, reason) of triangulation from the bearings' tangents at (0, 0) and (L, 0):
    x = y tan theta_1, x - L = y tan theta_2; DEGENERATE_GEOMETRY for parallel bearings
    (|tan_1 - tan_2| < 1e-9) or a fix not in front; NaN coordinates unless OK."""
    denom = tan_1 - tan_2
    y = L / denom
    x = y * tan_1
    reason = fix_reason_at(x, y, not (np.isfinite(tan_1) and np.isfinite(tan_2)), abs(denom) < 1e-9)
    return (x, y, reason) if reason == 0 else (np.nan, np.nan, reason)


@inline_kernel
def range_fix_at(d_1, d_2, L):
    """(x, y, reason) of trilateration from the ranges to (0, 0) and (L, 0), the y > 0 root:
    x = (d_1^2 - d_2^2 + L^2) / (2 L), y = sqrt(d_1^2 - x^2); NO_INTERSECTION where the circles
    do not meet (d_1^2 - x^2 <= 0); NaN coordinates unless OK."""
    x = (d_1 * d_1 - d_2 * d_2 + L * L) / (2 * L)
    disc = d_1 * d_1 - x * x
    y = np.sqrt(disc) if disc > 0 else np.nan
    missing = not (np.isfinite(d_1) and np.isfinite(d_2))
    reason = fix_reason_at(x, y, missing, False)
    if reason == _DEGENERATE and not missing and np.isfinite(x) and disc <= 0:
        reason = _NO_INTERSECTION
    return (x, y, reason) if reason == 0 else (np.nan, np.nan, reason)


@inline_kernel
def hybrid_fix_at(x_b, reason_b, y_r, reason_r, missing):
    """(x, y, reason) of the hybrid: x of the bearing fix, y of the range fix (their reasons
    ``reason_b``, ``reason_r``); ``missing`` unless all four of TX 1's links are there; the
    range fix's NO_INTERSECTION where the bearing fix exists."""
    reason = fix_reason_at(x_b, y_r, missing, reason_b != 0 or reason_r != 0)
    if reason == _DEGENERATE and reason_b == 0 and reason_r == _NO_INTERSECTION:
        reason = _NO_INTERSECTION
    return (x_b, y_r, reason) if reason == 0 else (np.nan, np.nan, reason)


@kernel
def _direct_fixes(method, tan_b, d, L, out_x, out_y, reason):
    """Row by row, TX 1's fix of ``method`` (0 direct bearing, 1 direct range, 2 hybrid) from
    the bearings' tangents ``tan_b`` and ranges ``d`` (n, 2) [rx] of TX 1."""
    for i in range(L.size):
        if method == 0:
            out_x[i], out_y[i], reason[i] = bearing_fix_at(tan_b[i, 0], tan_b[i, 1], L[i])
        elif method == 1:
            out_x[i], out_y[i], reason[i] = range_fix_at(d[i, 0], d[i, 1], L[i])
        else:
            xb, _, rb = bearing_fix_at(tan_b[i, 0], tan_b[i, 1], L[i])
            _, yr, rr = range_fix_at(d[i, 0], d[i, 1], L[i])
            missing = not (
                np.isfinite(tan_b[i, 0]) and np.isfinite(tan_b[i, 1]) and np.isfinite(d[i, 0]) and np.isfinite(d[i, 1])
            )
            out_x[i], out_y[i], reason[i] = hybrid_fix_at(xb, rb, yr, rr, missing)


def _direct(method: int, m: PairMeasurements) -> Fix:
    """:func:`_direct_fixes` of TX 1."""
    n = len(m.bearing_rad)
    tan_b = m.bearing_tan[:, :, 0] if method != 1 else np.empty((n, 2))
    d = np.asarray(m.range_m[:, :, 0], float) if method != 0 else np.empty((n, 2))
    L = np.broadcast_to(np.asarray(m.rx_separation_m, float), (n,))
    out_x, out_y, reason = np.empty(n), np.empty(n), np.empty(n, np.int8)
    _direct_fixes(method, tan_b, d, L, out_x, out_y, reason)
    return Fix(out_x, out_y, reason)


class DirectBearing(Estimator):
    name = "direct_bearing"
    reference = "Soner & Coleri, IEEE TVT (QRX triangulation)"
    needs = "bearing of TX 1 at both RXs"

    def estimate(self, m: PairMeasurements) -> Fix:
        return _direct(0, m)

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        s = m.bearing_std_rad
        return direct_crlb_xy(BEARING, tx1_xy, m.rx_separation_m, s[:, 0, 0], s[:, 1, 0])


class DirectRange(Estimator):
    name = "direct_range"
    reference = "Bechadergue et al. (trilateration)"
    needs = "range of TX 1 at both RXs"

    def estimate(self, m: PairMeasurements) -> Fix:
        return _direct(1, m)

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        s = m.range_std_m
        return direct_crlb_xy(RANGE, tx1_xy, m.rx_separation_m, s[:, 0, 0], s[:, 1, 0])


class Hybrid(Estimator):
    name = "hybrid"
    reference = "Soner et al., survey Section III-C (new)"
    needs = "bearing and range of TX 1 at both RXs"

    def estimate(self, m: PairMeasurements) -> Fix:
        return _direct(2, m)

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        """Per axis, the bound of the method each coordinate comes from."""
        return DirectBearing().crlb_xy_m2(tx1_xy, m)[0], DirectRange().crlb_xy_m2(tx1_xy, m)[1]
