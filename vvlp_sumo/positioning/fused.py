"""Ours, beyond the survey: a fused maximum-likelihood estimator using every available bearing and
range of both TXs at both RXs (up to 8 measurements), weighted by their predicted variances.

Unknowns: TX 1 position (x, y), the target's relative heading psi and its TX separation W (not
known to the ego): TX 2 = TX 1 + W (cos psi, -sin psi) (the survey's trajectory convention,
heading from +y toward +x). Gauss-Newton (weighted least squares, the ML estimate for Gaussian
measurement errors) from the closed-form hybrid fix of each TX, at most 6 iterations (a row stops
once its step is below 10 % of a standard deviation).

Weak priors keep the problem well posed when only TX 1 is seen (ours): psi ~ N(0, (30 deg)^2)
and W ~ N(1.6 m, (0.3 m)^2) (passenger-car light separations; paper Table: 1.5-1.6 m). With both
TXs in view the measurements outweigh them by orders of magnitude. It degrades gracefully: any
subset of links that determines TX 1 gives a fix; with fewer, NaN with NO_SECOND_LINK.
"""

from __future__ import annotations

import numpy as np

from ..containers import take_rows
from ..reasons import Reason
from .base import Estimator, Fix, PairMeasurements
from .classical_direct import DirectBearing, DirectRange, Hybrid

PRIOR_HEADING_STD_RAD = np.radians(30.0)
PRIOR_SEPARATION_M = 1.6
PRIOR_SEPARATION_STD_M = 0.3
GN_ITERATIONS = 6
#: Gauss-Newton stops for a row when its step is below 10 % of a standard deviation (Newton
#: decrement 1e-2; ours). Measured on 20 000 noisy face pairs at 3-40 m: the fix then lies within
#: 2e-4 standard deviations of the fully converged ML estimate (its RMS error equal to 1e-7).
STEP_SIGMA2 = 1e-2


def _swap_tx(m: PairMeasurements) -> PairMeasurements:
    """The same measurements with TX 1 and TX 2 exchanged (to fix TX 2 with the TX 1 methods)."""
    f = lambda a: a[:, :, ::-1]  # noqa: E731
    return PairMeasurements(f(m.bearing_rad), f(m.bearing_std_rad), f(m.range_m), f(m.range_std_m),
                            m.rx_separation_m, f(m.prev_bearing_rad), f(m.prev_range_m),
                            m.displacement_m, m.displacement_angle_rad)


def _first_fix(m: PairMeasurements) -> Fix:
    """Hybrid where it exists, else direct bearing, else direct range."""
    fix = Hybrid().estimate(m)
    for alt in (DirectBearing(), DirectRange()):
        f2 = alt.estimate(m)
        use = ~np.isfinite(fix.x_m) & np.isfinite(f2.x_m)
        fix = Fix(np.where(use, f2.x_m, fix.x_m), np.where(use, f2.y_m, fix.y_m), np.where(use, f2.reason, fix.reason))
    return fix


def _model(p: np.ndarray, L: np.ndarray):
    """Predicted bearings and ranges (n, 4) in (rx, tx) order and the Jacobian (n, 8, 4) of the
    8 measurements (4 bearings, then 4 ranges) with respect to (x, y, psi, W)."""
    x, y, psi, w = p.T
    c, s = np.cos(psi), np.sin(psi)
    qx = np.stack([x, x + w * c, x, x + w * c], -1)   # TX x per (rx, tx) row: r0 t0, r0 t1, r1 t0, r1 t1
    rx_x = np.stack([np.zeros_like(L), np.zeros_like(L), L, L], -1)
    rel_x = qx - rx_x
    rel_y = np.stack([y, y - w * s, y, y - w * s], -1)
    r2 = rel_x**2 + rel_y**2
    d = np.sqrt(r2)
    jac = np.zeros((p.shape[0], 8, 4))
    jac[:, :4, 0], jac[:, :4, 1] = rel_y / r2, -rel_x / r2          # d bearing / d (x, y)
    jac[:, 4:, 0], jac[:, 4:, 1] = rel_x / d, rel_y / d              # d range / d (x, y)
    # TX 2 rows also move with psi and W: d(qx, qy)/d psi = (-W s, -W c), d/d W = (c, -s)
    t2 = slice(1, 4, 2)                         # the TX 2 rows (r0 t1, r1 t1); as ranges: 5, 7
    ry, rx_, rr2, dd = rel_y[:, t2], rel_x[:, t2], r2[:, t2], d[:, t2]
    ws, wc = (w * s)[:, None], (w * c)[:, None]
    jac[:, t2, 2] = (-ry * ws + rx_ * wc) / rr2
    jac[:, t2, 3] = (ry * c[:, None] + rx_ * s[:, None]) / rr2
    jac[:, 5::2, 2] = (-rx_ * ws - ry * wc) / dd
    jac[:, 5::2, 3] = (rx_ * c[:, None] - ry * s[:, None]) / dd
    return np.arctan2(rel_x, rel_y), d, jac


def _normal_equations(p, m: PairMeasurements, with_residual: bool = True):
    bearing, rng, jac = _model(p, m.rx_separation_m)
    n = p.shape[0]
    wb = np.where(np.isfinite(m.bearing_rad), 1.0 / m.bearing_std_rad**2, 0.0).reshape(n, 4)
    wr = np.where(np.isfinite(m.range_m), 1.0 / m.range_std_m**2, 0.0).reshape(n, 4)
    w = np.concatenate([wb, wr], axis=1)
    info = (jac * w[..., None]).transpose(0, 2, 1) @ jac  # J^T W J (matmul: ~5x einsum)
    info[:, 2, 2] += 1.0 / PRIOR_HEADING_STD_RAD**2
    info[:, 3, 3] += 1.0 / PRIOR_SEPARATION_STD_M**2
    if not with_residual:
        return info, None
    res_b = np.mod(np.nan_to_num(m.bearing_rad).reshape(n, 4) - bearing + np.pi, 2 * np.pi) - np.pi  # wrapped
    res_r = np.nan_to_num(m.range_m).reshape(n, 4) - rng
    res = np.concatenate([res_b, res_r], axis=1)
    grad = ((w * res)[:, None, :] @ jac)[:, 0]  # J^T W r
    grad[:, 2] += (0.0 - p[:, 2]) / PRIOR_HEADING_STD_RAD**2
    grad[:, 3] += (PRIOR_SEPARATION_M - p[:, 3]) / PRIOR_SEPARATION_STD_M**2
    return info, grad


class Fused(Estimator):
    name = "fused"
    reference = "ours (vvlp-sumo): weighted least squares / ML over all links, Gauss-Newton"
    needs = "any bearings/ranges that determine TX 1 (uses all 8 when available)"

    def estimate_full(self, m: PairMeasurements) -> tuple[Fix, np.ndarray, np.ndarray]:
        """(fix of TX 1, relative heading psi [rad], TX separation W [m])."""
        f1, f2 = _first_fix(m), _first_fix(_swap_tx(m))
        have2 = np.isfinite(f2.x_m) & np.isfinite(f1.x_m)
        psi0 = np.where(have2, np.arctan2(-(f2.y_m - f1.y_m), f2.x_m - f1.x_m), 0.0)
        w0 = np.where(have2, np.hypot(f2.x_m - f1.x_m, f2.y_m - f1.y_m), PRIOR_SEPARATION_M)
        p = np.stack([f1.x_m, f1.y_m, psi0, w0], -1)
        ok = np.isfinite(f1.x_m)
        p[~ok] = [0.0, 5.0, 0.0, PRIOR_SEPARATION_M]  # placeholder start for rows reported as NaN
        active = np.flatnonzero(ok)
        sub = take_rows(m, active)  # the measurements of the active rows, shrunk as rows stop
        for _ in range(GN_ITERATIONS):  # Gauss-Newton; a row stops once its step is negligible
            if active.size == 0:
                break
            info, grad = _normal_equations(p[active], sub)
            step = np.linalg.solve(info, grad[..., None])[..., 0]
            p[active] += step
            # Newton decrement step^T I step = step . grad: the step's size in standard deviations
            # squared; below STEP_SIGMA2 the next step cannot move the fix by a visible amount
            going = np.sum(step * grad, axis=1) > STEP_SIGMA2
            if not going.all():
                active, sub = active[going], take_rows(sub, np.flatnonzero(going))
        fix = Fix.from_xy(p[:, 0], p[:, 1], ~ok, np.zeros(len(p), bool))
        fix = Fix(fix.x_m, fix.y_m, np.where(ok, fix.reason, f1.reason).astype(np.int8))
        good = fix.reason == Reason.OK
        return fix, np.where(good, p[:, 2], np.nan), np.where(good, p[:, 3], np.nan)

    def estimate(self, m: PairMeasurements) -> Fix:
        return self.estimate_full(m)[0]

    def crlb_xy_m2(self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None):
        """(x, y) block of the inverse Fisher information (with the priors) at the truth."""
        if tx2_xy is None:
            tx2_xy = tx1_xy + [PRIOR_SEPARATION_M, 0.0]
        d = tx2_xy - tx1_xy
        p = np.column_stack([tx1_xy, np.arctan2(-d[:, 1], d[:, 0]), np.hypot(d[:, 0], d[:, 1])])
        info, _ = _normal_equations(p, m, with_residual=False)
        # (x, y) block of the inverse by the Schur complement S = A - B D^-1 B^T of the (psi, W)
        # block D (never singular: it holds the priors), written out for 2 x 2 blocks
        a, b, dd = info[:, :2, :2], info[:, :2, 2:], info[:, 2:, 2:]
        det_d = dd[:, 0, 0] * dd[:, 1, 1] - dd[:, 0, 1] * dd[:, 1, 0]
        d_inv = np.stack([np.stack([dd[:, 1, 1], -dd[:, 0, 1]], -1),
                          np.stack([-dd[:, 1, 0], dd[:, 0, 0]], -1)], 1) / det_d[:, None, None]
        s = a - b @ d_inv @ b.transpose(0, 2, 1)
        det_s = s[:, 0, 0] * s[:, 1, 1] - s[:, 0, 1] * s[:, 1, 0]
        # rows whose measurements do not determine TX 1 have no bound (NaN): det(I) = det(D) det(S)
        # must stand out of round-off against the product of I's diagonal
        scale = np.abs(info[:, 0, 0] * info[:, 1, 1] * info[:, 2, 2] * info[:, 3, 3])
        with np.errstate(invalid="ignore"):
            usable = np.isfinite(det_s) & (det_d * det_s > 1e-12 * scale)
        safe = np.where(usable, det_s, 1.0)
        return np.where(usable, s[:, 1, 1] / safe, np.nan), np.where(usable, s[:, 0, 0] / safe, np.nan)
