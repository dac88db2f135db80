"""Ours, beyond the survey: a constant-velocity Kalman filter over successive fixes of a pair.

The survey identifies the mobility-induced error (the target moves while an estimate is the
latest one) as the second main error source. A fix describes the TX at its measurement window's
middle; the filter estimates position and relative velocity there and extrapolates to any later
instant, so between estimates the ego uses a moving prediction instead of a stale fix.

Model: state (x, y, v_x, v_y) in the receiver-face frame, white-noise acceleration with std
``accel_std_m_s2`` per axis (default 10 m/s^2: emergency braking, and the kinks of lane-change
paths, source: ordinary vehicle dynamics; not fitted to any scenario), measurement noise the
fix's per-axis CRLB. Missing fixes (NaN) only predict. Vectorised over pairs; one Python step per
estimate.
"""

from __future__ import annotations

import numpy as np

DEFAULT_ACCEL_STD_M_S2 = 10.0
#: Initial velocity uncertainty [m/s] (relative speeds of vehicles in view).
INITIAL_SPEED_STD_M_S = 20.0


def track_constant_velocity(
    t_s: np.ndarray,
    x_m: np.ndarray,
    y_m: np.ndarray,
    var_x_m2: np.ndarray,
    var_y_m2: np.ndarray,
    accel_std_m_s2: float = DEFAULT_ACCEL_STD_M_S2,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Filtered (x, y, v_x, v_y) at the fix times ``t_s`` (n_est,) for fixes (n_pairs, n_est).

    The two axes are independent (diagonal measurement noise), so each is a 2-state filter.
    Before a pair's first fix the outputs are NaN.
    """
    out = []
    for z, r in ((x_m, var_x_m2), (y_m, var_y_m2)):
        n, k_total = z.shape
        r = np.broadcast_to(r, z.shape)
        pos = np.full(n, np.nan)
        vel = np.zeros(n)
        p11 = np.full(n, np.inf)
        p12 = np.zeros(n)
        p22 = np.full(n, INITIAL_SPEED_STD_M_S**2)
        pos_out, vel_out = np.full(z.shape, np.nan), np.full(z.shape, np.nan)
        q = accel_std_m_s2**2
        for k in range(k_total):
            if k:
                dt = t_s[k] - t_s[k - 1]
                pos = pos + dt * vel
                p11, p12, p22 = (
                    p11 + 2 * dt * p12 + dt**2 * p22 + q * dt**4 / 4,
                    p12 + dt * p22 + q * dt**3 / 2,
                    p22 + q * dt**2,
                )
            have = np.isfinite(z[:, k])
            first = have & ~np.isfinite(pos)
            pos = np.where(first, z[:, k], pos)
            p11 = np.where(first, r[:, k], p11)
            upd = have & ~first
            s = p11 + r[:, k]
            k1, k2 = p11 / s, p12 / s
            innov = np.where(upd, z[:, k] - pos, 0.0)
            pos, vel = pos + np.where(upd, k1 * innov, 0.0), vel + np.where(upd, k2 * innov, 0.0)
            p11, p12, p22 = (
                np.where(upd, (1 - k1) * p11, p11),
                np.where(upd, (1 - k1) * p12, p12),
                np.where(upd, p22 - k2 * p12, p22),
            )
            pos_out[:, k], vel_out[:, k] = pos, np.where(np.isfinite(pos), vel, np.nan)
        out += [pos_out, vel_out]
    return out[0], out[2], out[1], out[3]
