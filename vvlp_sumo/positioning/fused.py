"""Ours, beyond the survey: a fused maximum-likelihood estimator using every available bearing and
range of both TXs at both RXs (up to 8 measurements), weighted by their predicted variances.

Unknowns: TX 1 position (x, y), the target's relative heading psi and its TX separation W (not
known to the ego): TX 2 = TX 1 + W (cos psi, -sin psi) (the survey's trajectory convention,
heading from +y toward +x). Gauss-Newton (weighted least squares, the ML estimate for Gaussian
measurement errors) from the closed-form hybrid fix of each TX, at most 20 iterations (a row stops
once its step is below 10 % of a standard deviation; longer steps are backtracked until the
likelihood improves, so far targets converge instead of oscillating).

Weak priors keep the problem well posed when only TX 1 is seen (ours): psi ~ N(0, (30 deg)^2)
and W ~ N(1.6 m, (0.3 m)^2) (passenger-car light separations; paper Table: 1.5-1.6 m). With both
TXs in view the measurements outweigh them by orders of magnitude. It degrades gracefully: any
subset of links that determines TX 1 gives a fix (two bearings, two ranges, or one bearing and one
range of TX 1, from one RX or from both); with fewer, NaN with NO_SECOND_LINK.
"""

from __future__ import annotations

import numpy as np

from ..angles import atan2_near_zero
from ..jit import inline_kernel, kernel
from ..reasons import Reason
from .base import Estimator, Fix, PairMeasurements, fix_reason_at
from .classical_direct import bearing_fix_at, hybrid_fix_at, range_fix_at

PRIOR_HEADING_STD_RAD = np.radians(30.0)
PRIOR_SEPARATION_M = 1.6
PRIOR_SEPARATION_STD_M = 0.3
GN_ITERATIONS = 20
#: Backtracking of the Gauss-Newton step (ours): a step is halved at most this often, and kept
#: once it lowers the negative log-likelihood by ARMIJO times its first-order prediction.
MAX_HALVINGS = 8
ARMIJO = 1e-4
#: Gauss-Newton stops for a row when its step is below 10 % of a standard deviation (Newton
#: decrement 1e-2; ours). Measured on 20 000 noisy face pairs at 3-40 m: the fix then lies within
#: 2e-4 standard deviations of the fully converged ML estimate (its RMS error equal to 1e-7).
STEP_SIGMA2 = 1e-2


@inline_kernel
def bearing_range_fix_at(sin_b, cos_b, d, x_b, x_r):
    """(x, y, reason) of a TX from its bearing (sine, cosine) at the RX at (x_b, 0) and its range
    d from the RX at (x_r, 0) (the same or the other): the point on the bearing's ray at
    distance d from RX_r; NaN coordinates unless OK.

    With the ray p = (x_b + t sin theta, t cos theta) and delta = x_b - x_r, |p - RX_r| = d gives
    t = -delta sin theta + sqrt(d^2 - delta^2 cos^2 theta) (the far root: the only one ahead of
    RX_b whenever d > |delta|, i.e. a target farther than the RX separation); t = d for one RX."""
    delta = x_b - x_r
    disc = d * d - (delta * cos_b) * (delta * cos_b)
    t = -delta * sin_b + (np.sqrt(disc) if disc >= 0 else np.nan)
    x, y = x_b + t * sin_b, t * cos_b
    reason = fix_reason_at(x, y, not (np.isfinite(sin_b) and np.isfinite(d)), not (disc >= 0) or not (t > 0))
    return (x, y, reason) if reason == 0 else (np.nan, np.nan, reason)


#: Single-link-pair starting fixes, tried in this order where the closed forms have none:
#: (RX of the bearing, RX of the range); the same RX first (no root to choose).
_BEARING_RANGE_PAIRS = ((0, 0), (1, 1), (0, 1), (1, 0))


@kernel
def _start_fixes(tan_b, sin_b, cos_b, r, L, tx, out_x, out_y, reason):
    """Each row's start for TX ``tx``: the hybrid fix where it exists, else direct bearing, else
    direct range, else one bearing and one range (:func:`bearing_range_fix_at`, in the order of
    ``_BEARING_RANGE_PAIRS``): a start from any subset of the TX's links that determines it;
    the hybrid's reason where none does. Bearings as tangents, sines and cosines (n, 2, 2)
    [rx, tx], ranges ``r`` (n, 2, 2)."""
    for i in range(L.size):
        t1, t2, d1, d2 = tan_b[i, 0, tx], tan_b[i, 1, tx], r[i, 0, tx], r[i, 1, tx]
        xb, yb, rb = bearing_fix_at(t1, t2, L[i])
        xr, yr, rr = range_fix_at(d1, d2, L[i])
        missing = not (np.isfinite(t1) and np.isfinite(t2) and np.isfinite(d1) and np.isfinite(d2))
        x, y, code = hybrid_fix_at(xb, rb, yr, rr, missing)
        if not np.isfinite(x) and np.isfinite(xb):
            x, y, code = xb, yb, rb
        if not np.isfinite(x) and np.isfinite(xr):
            x, y, code = xr, yr, rr
        if not np.isfinite(x):
            for rx_b, rx_r in _BEARING_RANGE_PAIRS:
                xa, ya, ra = bearing_range_fix_at(
                    sin_b[i, rx_b, tx], cos_b[i, rx_b, tx], r[i, rx_r, tx], L[i] * rx_b, L[i] * rx_r
                )
                if not np.isfinite(x) and np.isfinite(xa):
                    x, y, code = xa, ya, ra
        out_x[i], out_y[i], reason[i] = x, y, code


def _start(m: PairMeasurements) -> tuple[Fix, Fix]:
    """The starting fixes of TX 1 and TX 2 (:func:`_start_fixes`)."""
    n = len(m.bearing_rad)
    L = np.broadcast_to(np.asarray(m.rx_separation_m, float), (n,))
    tan_b = m.bearing_tan
    r = np.asarray(m.range_m, float)
    sc = m.bearing_sin_cos
    fixes = []
    for tx in (0, 1):
        out_x, out_y, reason = np.empty(n), np.empty(n), np.empty(n, np.int8)
        _start_fixes(tan_b, sc[..., 0], sc[..., 1], r, L, tx, out_x, out_y, reason)
        fixes.append(Fix(out_x, out_y, reason))
    return fixes[0], fixes[1]


@inline_kernel
def _bearing_residual(sin_m, cos_m, rel_x, rel_y):
    """The measured bearing m less atan2(rel_x, rel_y), in (-pi, pi], from sin m and cos m: the
    angle from rel to the measured direction, atan2(|rel| sin res, |rel| cos res) (small once
    the iteration is near the fix: :func:`~vvlp_sumo.angles.atan2_near_zero`)."""
    return atan2_near_zero(sin_m * rel_y - cos_m * rel_x, cos_m * rel_y + sin_m * rel_x)


@inline_kernel
def _normal_equations(x, y, psi, w, L, b, bs, r, rs, i, info, grad, with_residual):
    """Fill ``info`` (4, 4) = J^T W J + priors and ``grad`` (4,) = J^T W res + priors of pair i
    at p = (x, y, psi, W), from its 4 bearings ``b[i]`` (as (sin, cos) pairs) and 4 ranges
    ``r[i]`` in (rx, tx) order (r0 t0, r0 t1, r1 t0, r1 t1; NaN where missing: weight 0) with
    predicted stds ``bs``, ``rs``;
    return half the chi-square res^T W res + priors (the negative log-likelihood up to a
    constant; meaningful with ``with_residual``).

    Model: TX 1 at (x, y), TX 2 at (x + W cos psi, y - W sin psi), RX 1 at (0, 0), RX 2 at
    (L, 0); bearing = atan2(rel_x, rel_y) (from the face normal toward +x), range = |rel|.
    TX 1 rows depend on (x, y) only; TX 2 rows also on psi and W."""
    c, s = np.cos(psi), np.sin(psi)
    i00 = i01 = i02 = i03 = i11 = i12 = i13 = i22 = i23 = i33 = 0.0
    g0 = g1 = g2 = g3 = 0.0
    chi2 = 0.0
    for j in range(4):
        tx2, rx2 = j % 2 == 1, j >= 2
        rel_x = x + (w * c if tx2 else 0.0) - (L if rx2 else 0.0)
        rel_y = y - (w * s if tx2 else 0.0)
        inv_r2 = 1.0 / (rel_x * rel_x + rel_y * rel_y)
        d = np.sqrt(rel_x * rel_x + rel_y * rel_y)
        inv_d = 1.0 / d
        # d rel / d psi = (-W s, -W c), d rel / d W = (c, -s) for TX 2 rows (0 for TX 1 rows)
        dpx, dpy, dwx, dwy = (-w * s, -w * c, c, -s) if tx2 else (0.0, 0.0, 0.0, 0.0)
        for kind in range(2):  # 0: bearing, 1: range
            if kind == 0:  # the bearing as (sin, cos)
                meas, std = b[i, j, 0], bs[i, j]
            else:
                meas, std = r[i, j], rs[i, j]
            if not np.isfinite(meas):
                continue
            wt = 1.0 / (std * std)
            if kind == 0:  # bearing = atan2(rel_x, rel_y): gradient (rel_y, -rel_x) / |rel|^2
                gx, gy = rel_y * inv_r2, -rel_x * inv_r2
                res = _bearing_residual(b[i, j, 0], b[i, j, 1], rel_x, rel_y) if with_residual else 0.0
            else:  # range = |rel|: gradient rel / |rel|
                gx, gy = rel_x * inv_d, rel_y * inv_d
                res = meas - d
            j0, j1, j2, j3 = gx, gy, gx * dpx + gy * dpy, gx * dwx + gy * dwy
            w0, w1, w2, w3 = wt * j0, wt * j1, wt * j2, wt * j3
            i00 += w0 * j0
            i01 += w0 * j1
            i11 += w1 * j1
            if tx2:
                i02 += w0 * j2
                i03 += w0 * j3
                i12 += w1 * j2
                i13 += w1 * j3
                i22 += w2 * j2
                i23 += w2 * j3
                i33 += w3 * j3
            chi2 += wt * res * res
            g0 += w0 * res
            g1 += w1 * res
            g2 += w2 * res
            g3 += w3 * res
    i22 += 1.0 / PRIOR_HEADING_STD_RAD**2
    i33 += 1.0 / PRIOR_SEPARATION_STD_M**2
    info[0, 0], info[0, 1], info[0, 2], info[0, 3] = i00, i01, i02, i03
    info[1, 0], info[1, 1], info[1, 2], info[1, 3] = i01, i11, i12, i13
    info[2, 0], info[2, 1], info[2, 2], info[2, 3] = i02, i12, i22, i23
    info[3, 0], info[3, 1], info[3, 2], info[3, 3] = i03, i13, i23, i33
    grad[0], grad[1] = g0, g1
    grad[2] = g2 + (0.0 - psi) / PRIOR_HEADING_STD_RAD**2
    grad[3] = g3 + (PRIOR_SEPARATION_M - w) / PRIOR_SEPARATION_STD_M**2
    return 0.5 * (chi2 + (psi / PRIOR_HEADING_STD_RAD) ** 2 + ((w - PRIOR_SEPARATION_M) / PRIOR_SEPARATION_STD_M) ** 2)


@inline_kernel
def _solve4(a_in, rhs, out, a):
    """out = a_in^-1 rhs for a 4 x 4 system (Gaussian elimination with partial pivoting; ``a``
    (4, 5): scratch)."""
    for i in range(4):
        for j in range(4):
            a[i, j] = a_in[i, j]
        a[i, 4] = rhs[i]
    for col in range(4):
        piv = col
        for i in range(col + 1, 4):
            if abs(a[i, col]) > abs(a[piv, col]):
                piv = i
        if piv != col:
            for j in range(5):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
        if a[col, col] == 0.0:  # singular: the links do not determine the state (e.g. one range
            for j in range(4):  # of TX 1 and a bearing whose predicted std is infinite)
                out[j] = np.nan
            return
        for i in range(col + 1, 4):
            f = a[i, col] / a[col, col]
            for j in range(col, 5):
                a[i, j] -= f * a[col, j]
    for i in range(3, -1, -1):
        acc = a[i, 4]
        for j in range(i + 1, 4):
            acc -= a[i, j] * out[j]
        out[i] = acc / a[i, i]


@kernel
def _gauss_newton(p, ok, b, bs, r, rs, L, iterations, stop_sigma2):
    """Gauss-Newton in place on the rows of p (n, 4) where ``ok``, at most ``iterations`` steps.

    A row stops after a step whose Newton decrement step . grad (its size in standard deviations
    squared) is at most ``stop_sigma2``. Larger steps are backtracked (halved until the
    likelihood improves by the Armijo rule, at most ``MAX_HALVINGS`` times): far targets, whose
    heading and light separation the measurements barely fix, otherwise oscillate. A step that
    ends at W < 0 is mirrored to (psi + pi, -W), the same two TX positions, where that lowers the
    priors' penalty (else the iteration can settle in the mirrored, improbable half-space)."""
    info, grad, step, work = np.empty((4, 4)), np.empty(4), np.empty(4), np.empty((4, 5))
    info_t, grad_t, trial = np.empty((4, 4)), np.empty(4), np.empty(4)
    info_m, grad_m = np.empty((4, 4)), np.empty(4)
    for i in range(p.shape[0]):
        if not ok[i]:
            continue
        cost = _normal_equations(p[i, 0], p[i, 1], p[i, 2], p[i, 3], L[i], b, bs, r, rs, i, info, grad, True)
        for _ in range(iterations):
            _solve4(info, grad, step, work)
            decrement = 0.0
            for a in range(4):
                decrement += step[a] * grad[a]
            if not decrement > stop_sigma2:  # a negligible step (or NaN): take it and stop
                for a in range(4):
                    p[i, a] += step[a]
                break
            t, accepted = 1.0, False
            for _h in range(MAX_HALVINGS + 1):
                for a in range(4):
                    trial[a] = p[i, a] + t * step[a]
                cost_t = _normal_equations(
                    trial[0], trial[1], trial[2], trial[3], L[i], b, bs, r, rs, i, info_t, grad_t, True
                )
                if cost_t <= cost - ARMIJO * t * decrement:
                    accepted = True
                    break
                t *= 0.5
            if not accepted:  # no step improves the likelihood: p is the optimum to round-off
                break
            if trial[3] < 0.0:
                psi_m = trial[2] + np.pi if trial[2] <= 0.0 else trial[2] - np.pi
                cost_m = _normal_equations(
                    trial[0], trial[1], psi_m, -trial[3], L[i], b, bs, r, rs, i, info_m, grad_m, True
                )
                if cost_m < cost_t:
                    trial[2], trial[3], cost_t = psi_m, -trial[3], cost_m
                    info_t, info_m = info_m, info_t
                    grad_t, grad_m = grad_m, grad_t
            for a in range(4):
                p[i, a] = trial[a]
            cost = cost_t
            info, info_t = info_t, info
            grad, grad_t = grad_t, grad


@kernel
def _crlb_xy(p, b, bs, r, rs, L, out_x, out_y):
    """(x, y) block of the inverse Fisher information (with the priors) at p (n, 4), by the
    Schur complement S = A - B D^-1 B^T of the (psi, W) block D (never singular: it holds the
    priors). NaN where the measurements do not determine TX 1: det(I) = det(D) det(S) must stand
    out of round-off against the product of I's diagonal."""
    info, grad = np.empty((4, 4)), np.empty(4)
    for i in range(p.shape[0]):
        _normal_equations(p[i, 0], p[i, 1], p[i, 2], p[i, 3], L[i], b, bs, r, rs, i, info, grad, False)
        det_d = info[2, 2] * info[3, 3] - info[2, 3] * info[3, 2]
        # D^-1 = [[d11, -d01], [-d10, d00]] / det_d;  S = A - B D^-1 B^T
        di00, di01 = info[3, 3] / det_d, -info[2, 3] / det_d
        di10, di11 = -info[3, 2] / det_d, info[2, 2] / det_d
        b00, b01, b10, b11 = info[0, 2], info[0, 3], info[1, 2], info[1, 3]
        s00 = info[0, 0] - (b00 * (di00 * b00 + di01 * b01) + b01 * (di10 * b00 + di11 * b01))
        s01 = info[0, 1] - (b00 * (di00 * b10 + di01 * b11) + b01 * (di10 * b10 + di11 * b11))
        s11 = info[1, 1] - (b10 * (di00 * b10 + di01 * b11) + b11 * (di10 * b10 + di11 * b11))
        det_s = s00 * s11 - s01 * s01
        scale = abs(info[0, 0] * info[1, 1] * info[2, 2] * info[3, 3])
        if np.isfinite(det_s) and det_d * det_s > 1e-12 * scale:
            out_x[i], out_y[i] = s11 / det_s, s00 / det_s
        else:
            out_x[i], out_y[i] = np.nan, np.nan


def _links(m: PairMeasurements):
    """The kernels' link arrays in (rx, tx) order: the bearings as (n, 4, 2) sines and cosines
    (numpy's, once per set of measurements: :attr:`PairMeasurements.bearing_sin_cos`), their
    stds, the ranges and their stds (n, 4), and L (n,)."""
    f = lambda a: np.ascontiguousarray(np.asarray(a, float).reshape(-1, 4))
    n = len(m.bearing_rad)
    return (
        np.ascontiguousarray(m.bearing_sin_cos).reshape(n, 4, 2),
        f(m.bearing_std_rad),
        f(m.range_m),
        f(m.range_std_m),
        np.ascontiguousarray(np.broadcast_to(np.asarray(m.rx_separation_m, float), (n,))),
    )


class Fused(Estimator):
    name = "fused"
    reference = "ours (vvlp-sumo): weighted least squares / ML over all links, Gauss-Newton"
    needs = "any bearings/ranges that determine TX 1 (uses all 8 when available)"

    def estimate_full(self, m: PairMeasurements) -> tuple[Fix, np.ndarray, np.ndarray]:
        """(fix of TX 1, relative heading psi [rad], TX separation W [m])."""
        links = _links(m)
        f1, f2 = _start(m)
        have2 = np.isfinite(f2.x_m) & np.isfinite(f1.x_m)
        psi0 = np.where(have2, np.arctan2(-(f2.y_m - f1.y_m), f2.x_m - f1.x_m), 0.0)
        w0 = np.where(have2, np.hypot(f2.x_m - f1.x_m, f2.y_m - f1.y_m), PRIOR_SEPARATION_M)
        p = np.stack([f1.x_m, f1.y_m, psi0, w0], -1)
        ok = np.isfinite(f1.x_m)
        p[~ok] = [0.0, 5.0, 0.0, PRIOR_SEPARATION_M]  # placeholder start for rows reported as NaN
        _gauss_newton(p, ok, *links, GN_ITERATIONS, STEP_SIGMA2)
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
        out_x, out_y = np.empty(len(p)), np.empty(len(p))
        _crlb_xy(np.ascontiguousarray(p, dtype=float), *_links(m), out_x, out_y)
        return out_x, out_y
