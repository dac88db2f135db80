"""Jacobians and Cramer-Rao bounds of the position estimators (for a method of one's own too).

Frame: the receiver-face frame (RX 1 at (0, 0), RX 2 at (L, 0), y along the face normal). A
gradient is the pair of arrays (d/dx, d/dy) of one measurement with respect to TX 1's position;
:func:`fisher_crlb` turns two independent Gaussian measurements into the bound.
"""

from __future__ import annotations

import numpy as np


def bearing_gradient(x, y, rx_x):
    """d theta / d(x, y) [rad/m] for a TX at (x, y) seen from an RX at (rx_x, 0), as a pair of
    arrays (theta = atan2(x - rx_x, y))."""
    r2 = (x - rx_x) ** 2 + y**2
    return y / r2, -(x - rx_x) / r2


def range_gradient(x, y, rx_x):
    """d range / d(x, y) [1] for a TX at (x, y) seen from an RX at (rx_x, 0), as a pair of arrays."""
    d = np.hypot(x - rx_x, y)
    return (x - rx_x) / d, y / d


def difference_gradient(row_a, row_b):
    """The gradient of the difference of two measurements (pairs of arrays)."""
    return row_a[0] - row_b[0], row_a[1] - row_b[1]


def fisher_crlb(row_1, row_2, var_1: np.ndarray, var_2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CRLB diag for (x, y) from two independent Gaussian measurements with gradients
    ``row_k`` = (d/dx, d/dy) (each a pair of (n,) arrays) and variances ``var_k`` (n,):
    diag((J^T W J)^-1), W = diag(1/var), written out for the 2 x 2 case."""
    (a, b), (c, d) = row_1, row_2
    i00 = a * a / var_1 + c * c / var_2
    i01 = a * b / var_1 + c * d / var_2
    i11 = b * b / var_1 + d * d / var_2
    det = i00 * i11 - i01 * i01
    with np.errstate(divide="ignore", invalid="ignore"):
        return i11 / det, i00 / det
