"""Jacobians and Cramer-Rao bounds of the position estimators (for a method of one's own too).

Frame: the receiver-face frame (RX 1 at (0, 0), RX 2 at (L, 0), y along the face normal). A
gradient is the pair (d/dx, d/dy) of one measurement with respect to TX 1's position;
:func:`fisher_crlb` turns two independent Gaussian measurements into the bound.

The formulas are per-element compiled helpers (``*_at``); the array functions here and the
built-in methods' bounds (:func:`direct_crlb_xy`, :func:`differential_crlb_xy`,
:func:`running_crlb_xy`: one compiled pass over the rows, no temporaries) are loops over them.
"""

from __future__ import annotations

import numpy as np

from ..jit import inline_kernel, kernel

#: gradient kinds of the kernels
BEARING, RANGE = 0, 1


@inline_kernel
def gradient_at(kind, x, y, rx_x):
    """d(measurement) / d(x, y) of a TX at (x, y) seen from an RX at (rx_x, 0): the bearing
    theta = atan2(x - rx_x, y) [rad/m] (``kind`` BEARING) or the range [1] (RANGE)."""
    dx = x - rx_x
    r2 = dx * dx + y * y
    if kind == BEARING:
        return y / r2, -dx / r2
    d = np.sqrt(r2)
    return dx / d, y / d


@inline_kernel
def fisher_crlb_at(a, b, c, d, var_1, var_2):
    """diag((J^T W J)^-1) for (x, y) from two independent Gaussian measurements with gradients
    (a, b) and (c, d) and variances var_1, var_2 (the 2 x 2 case written out)."""
    i00 = a * a / var_1 + c * c / var_2
    i01 = a * b / var_1 + c * d / var_2
    i11 = b * b / var_1 + d * d / var_2
    det = i00 * i11 - i01 * i01
    return i11 / det, i00 / det


@kernel
def _gradients(kind, x, y, rx_x, out_x, out_y):
    for i in range(x.size):
        out_x[i], out_y[i] = gradient_at(kind, x[i], y[i], rx_x[i])


@kernel
def _fisher(a, b, c, d, var_1, var_2, out_x, out_y):
    for i in range(a.size):
        out_x[i], out_y[i] = fisher_crlb_at(a[i], b[i], c[i], d[i], var_1[i], var_2[i])


def _flat(*arrays) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """The broadcast shape of ``arrays`` and each as a contiguous flat float array of it."""
    parts = np.broadcast_arrays(*(np.asarray(a, float) for a in arrays))
    return parts[0].shape, [np.ascontiguousarray(p).reshape(-1) for p in parts]


def _gradient(kind: int, x, y, rx_x) -> tuple[np.ndarray, np.ndarray]:
    shape, (x, y, rx) = _flat(x, y, rx_x)
    gx, gy = np.empty(x.size), np.empty(x.size)
    _gradients(kind, x, y, rx, gx, gy)
    return gx.reshape(shape), gy.reshape(shape)


def bearing_gradient(x, y, rx_x):
    """d theta / d(x, y) [rad/m] for a TX at (x, y) seen from an RX at (rx_x, 0), as a pair of
    arrays (theta = atan2(x - rx_x, y))."""
    return _gradient(BEARING, x, y, rx_x)


def range_gradient(x, y, rx_x):
    """d range / d(x, y) [1] for a TX at (x, y) seen from an RX at (rx_x, 0), as a pair of arrays."""
    return _gradient(RANGE, x, y, rx_x)


def difference_gradient(row_a, row_b):
    """The gradient of the difference of two measurements (pairs of arrays)."""
    return row_a[0] - row_b[0], row_a[1] - row_b[1]


def fisher_crlb(row_1, row_2, var_1: np.ndarray, var_2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CRLB diag for (x, y) from two independent Gaussian measurements with gradients
    ``row_k`` = (d/dx, d/dy) (each a pair of (n,) arrays) and variances ``var_k`` (n,):
    diag((J^T W J)^-1), W = diag(1/var) (:func:`fisher_crlb_at`)."""
    shape, parts = _flat(*row_1, *row_2, var_1, var_2)
    out_x, out_y = np.empty(parts[0].size), np.empty(parts[0].size)
    _fisher(*parts, out_x, out_y)
    return out_x.reshape(shape), out_y.reshape(shape)


def _rows(a, n: int) -> np.ndarray:
    """``a`` (a scalar or (n,)) as (n,) floats (kernels take strided views as they are)."""
    a = np.asarray(a, float)
    return np.broadcast_to(a, (n,)) if a.ndim == 0 else a


def direct_crlb_xy(kind: int, tx1_xy: np.ndarray, L, std_1: np.ndarray, std_2: np.ndarray):
    """(var x, var y) [m^2] of a classical direct fix of TX 1 at ``tx1_xy`` (n, 2) from one
    measurement of ``kind`` at each RX (RX 1 at 0, RX 2 at L; stds ``std_1``, ``std_2``)."""
    tx1_xy = np.asarray(tx1_xy, float)
    n = len(tx1_xy)
    out_x, out_y = np.empty(n), np.empty(n)
    _direct_crlb(kind, tx1_xy[:, 0], tx1_xy[:, 1], _rows(L, n), _rows(std_1, n), _rows(std_2, n), out_x, out_y)
    return out_x, out_y


def differential_crlb_xy(kind: int, tx1_xy: np.ndarray, L, stds: np.ndarray):
    """(var x, var y) [m^2] of a classical differential fix: the differences RX 1 - RX 2 of TX
    1 at ``tx1_xy`` and of TX 2 at TX 1 + (L, 0) (the parallel-vehicle model), their variances
    the sums of the two links' (``stds`` (n, 2, 2) [rx, tx])."""
    tx1_xy = np.asarray(tx1_xy, float)
    n = len(tx1_xy)
    out_x, out_y = np.empty(n), np.empty(n)
    _differential_crlb(kind, tx1_xy[:, 0], tx1_xy[:, 1], _rows(L, n), np.asarray(stds, float), out_x, out_y)
    return out_x, out_y


def running_crlb_xy(kind: int, tx1_xy: np.ndarray, dx: np.ndarray, dy: np.ndarray, std: np.ndarray):
    """(var x, var y) [m^2] of a running fix at RX 1: TX 1 at ``tx1_xy`` - (dx, dy) at the
    previous instant and at ``tx1_xy`` now, both measurements with the std ``std`` (the
    previous one's taken equal to the current one's: the same geometry to first order over one
    period)."""
    tx1_xy = np.asarray(tx1_xy, float)
    n = len(tx1_xy)
    out_x, out_y = np.empty(n), np.empty(n)
    _running_crlb(kind, tx1_xy[:, 0], tx1_xy[:, 1], _rows(dx, n), _rows(dy, n), _rows(std, n), out_x, out_y)
    return out_x, out_y


@kernel
def _direct_crlb(kind, x, y, L, std_1, std_2, out_x, out_y):
    for i in range(x.size):
        a, b = gradient_at(kind, x[i], y[i], 0.0)
        c, d = gradient_at(kind, x[i], y[i], L[i])
        out_x[i], out_y[i] = fisher_crlb_at(a, b, c, d, std_1[i] * std_1[i], std_2[i] * std_2[i])


@kernel
def _differential_crlb(kind, x, y, L, stds, out_x, out_y):
    for i in range(x.size):
        a1, b1 = gradient_at(kind, x[i], y[i], 0.0)
        a2, b2 = gradient_at(kind, x[i], y[i], L[i])
        c1, d1 = gradient_at(kind, x[i] + L[i], y[i], 0.0)
        c2, d2 = gradient_at(kind, x[i] + L[i], y[i], L[i])
        var_1 = stds[i, 0, 0] * stds[i, 0, 0] + stds[i, 1, 0] * stds[i, 1, 0]
        var_2 = stds[i, 0, 1] * stds[i, 0, 1] + stds[i, 1, 1] * stds[i, 1, 1]
        out_x[i], out_y[i] = fisher_crlb_at(a1 - a2, b1 - b2, c1 - c2, d1 - d2, var_1, var_2)


@kernel
def _running_crlb(kind, x, y, dx, dy, std, out_x, out_y):
    for i in range(x.size):
        a, b = gradient_at(kind, x[i] - dx[i], y[i] - dy[i], 0.0)
        c, d = gradient_at(kind, x[i], y[i], 0.0)
        out_x[i], out_y[i] = fisher_crlb_at(a, b, c, d, std[i] * std[i], std[i] * std[i])
