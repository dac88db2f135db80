"""QRX (quadrant photodiode behind a lens) angular response and its monotone inverse.

The QRX splits the incident power of a link over its quadrants A, B, C, D. The horizontal
imbalance phi_h = ((C+D) - (A+B)) / (A+B+C+D) is a monotone function f of the horizontal angle
of arrival theta_h (PHYSICS.md 3). The default f is the survey authors' ray-traced table for the
plano-convex design (``data/qrx_plano_convex_survey2023.csv``); it saturates at
|theta_h| >= 54 deg, so the usable bearing FoV is +-53 deg.

Quadrant shares (SURVEY_PRESET.md 6): A = B = (1 - phi_h)/4, C = D = (1 + phi_h)/4 of the link
power (vertical imbalance is not modelled: it does not enter the horizontal bearing).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..errors import VvlpError
from ..jit import inline_kernel, kernel
from ..reasons import Reason

SHIPPED_TABLES = {"plano_convex_survey2023": "qrx_plano_convex_survey2023.csv"}


@dataclass(frozen=True, eq=False)
class QrxResponse:
    """Response table phi_h(theta_h) with a monotone interpolant and its exact inverse."""

    angle_rad: np.ndarray
    imbalance: np.ndarray
    interpolation: str
    usable_fov_rad: float

    @cached_property
    def _usable(self) -> tuple[np.ndarray, np.ndarray]:
        keep = np.abs(self.angle_rad) <= self.usable_fov_rad + 1e-12
        return self.angle_rad[keep], self.imbalance[keep]

    @cached_property
    def _pchip(self) -> PchipInterpolator:
        return PchipInterpolator(self.angle_rad, self.imbalance, extrapolate=False)

    @cached_property
    def _cubics(self) -> np.ndarray:
        """(4, m - 1) coefficients of every table interval as a cubic in theta - angle_rad[j]:
        PCHIP's, or for linear interpolation (0, 0, secant slope, left value)."""
        if self.interpolation == "linear":
            slope = np.diff(self.imbalance) / np.diff(self.angle_rad)
            zero = np.zeros_like(slope)
            return np.ascontiguousarray(np.stack([zero, zero, slope, self.imbalance[:-1]]))
        return np.ascontiguousarray(self._pchip.c)

    @cached_property
    def _usable_cubics(self) -> np.ndarray:
        """(4, m - 1) the coefficients of the intervals inside the usable FoV (``_usable``)."""
        first = int(np.searchsorted(self.angle_rad, self._usable[0][0]))
        return np.ascontiguousarray(self._cubics[:, first:])

    @cached_property
    def _usable_buckets(self) -> np.ndarray:
        """For :func:`angle_at`'s interval search: the usable imbalance range cut into 4 buckets
        per table interval, each bucket's first interval (the one holding its lower end)."""
        f = self._usable[1]
        starts = f[0] + (f[-1] - f[0]) * np.arange(4 * (f.size - 1)) / (4 * (f.size - 1))
        return np.clip(np.searchsorted(f, starts, side="right") - 1, 0, f.size - 2).astype(np.int64)

    @cached_property
    def tables(self) -> tuple:
        """What the compiled kernels take (:func:`slope_at`, :func:`angle_at`): (angle_rad,
        cubics, slope_left_closed, usable angle_rad, usable imbalance, usable cubics,
        usable buckets, usable_fov_rad). A linear table's slope at a break is its left
        interval's (as a searchsorted lookup gives it); PCHIP's is continuous there."""
        a, f = self._usable
        return (
            self.angle_rad,
            self._cubics,
            self.interpolation != "linear",
            a,
            f,
            self._usable_cubics,
            self._usable_buckets,
            self.usable_fov_rad,
        )

    def imbalance_of(self, theta_rad: np.ndarray) -> np.ndarray:
        """phi_h = f(theta_h); clamped to the table's end values outside the table."""
        theta = np.clip(np.asarray(theta_rad, float), self.angle_rad[0], self.angle_rad[-1])
        if self.interpolation == "linear":
            return np.interp(theta, self.angle_rad, self.imbalance)
        return _eval_cubics(theta, self.angle_rad, self._cubics, 0, True)

    def slope_per_rad(self, theta_rad: np.ndarray) -> np.ndarray:
        """d phi_h / d theta_h [1/rad] (for error propagation to the bearing); the end
        intervals' slopes outside the table."""
        theta = np.clip(np.asarray(theta_rad, float), self.angle_rad[0], self.angle_rad[-1])
        return _eval_cubics(theta, self.angle_rad, self._cubics, 1, self.interpolation != "linear")

    def in_fov(self, theta_rad: np.ndarray) -> np.ndarray:
        """True where |theta_h| is inside the usable FoV."""
        return np.abs(theta_rad) <= self.usable_fov_rad

    def angle_of(self, imbalance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """theta_h = f^-1(phi_h) inside the usable FoV; NaN with OUT_OF_FOV outside
        (:func:`angle_at`)."""
        phi = np.ascontiguousarray(imbalance, float)
        theta = np.empty(phi.shape)
        _, _, _, a, f, c, buckets, _ = self.tables
        _angles(phi.reshape(-1), a, f, c, buckets, theta.reshape(-1))
        reason = np.where(np.isnan(theta), Reason.OUT_OF_FOV, Reason.OK).astype(np.int8)
        return (theta, reason) if theta.ndim else (theta[()], reason[()])

    def quadrant_shares(self, theta_rad: np.ndarray) -> np.ndarray:
        """Shares of the link power on quadrants (A, B, C, D), shape (..., 4), summing to 1."""
        return self.quadrant_powers(1.0, theta_rad)

    def quadrant_powers(self, power: np.ndarray | float, theta_rad: np.ndarray) -> np.ndarray:
        """``power`` (same shape as theta, or a scalar) split over the quadrants (A, B, C, D):
        power times :meth:`quadrant_shares`, shape (..., 4)."""
        phi = np.asarray(self.imbalance_of(theta_rad), float)
        p = np.broadcast_to(np.asarray(power, float), phi.shape)
        out = np.empty(phi.shape + (4,))
        _quadrant_split(np.ascontiguousarray(p).reshape(-1), phi.reshape(-1), out.reshape(-1, 4))
        return out


@inline_kernel
def quadrant_split_at(power, phi):
    """(A = B, C = D) of ``power`` with horizontal imbalance phi_h: power (1 -+ phi) / 4
    (SURVEY_PRESET.md 6; /4 a power of 2: the same as the shares times the power)."""
    return power * (1.0 - phi) / 4.0, power * (1.0 + phi) / 4.0


@kernel
def _quadrant_split(power, phi, out):
    for i in range(phi.size):
        out[i, 0], out[i, 2] = quadrant_split_at(power[i], phi[i])
        out[i, 1], out[i, 3] = out[i, 0], out[i, 2]


def _eval_cubics(x: np.ndarray, breaks: np.ndarray, c: np.ndarray, derivative: int, left_closed: bool) -> np.ndarray:
    """The piecewise cubic (breaks, c) or its first derivative at x (inside [breaks[0],
    breaks[-1]]), same shape as x (:func:`cubic_at`)."""
    x = np.ascontiguousarray(x, float)
    out = np.empty(x.shape)
    _eval_cubics_kernel(x.reshape(-1), breaks, c, derivative, left_closed, out.reshape(-1))
    return out if out.ndim else out[()]


@kernel
def _eval_cubics_kernel(x, breaks, c, derivative, left_closed, out):
    for k in range(x.size):
        out[k] = cubic_at(x[k], breaks, c, derivative, left_closed)


@inline_kernel
def cubic_at(v, breaks, c, derivative, left_closed):
    """The piecewise cubic (breaks, c) (coefficients (4, m) in v - breaks[j]) or its first
    derivative at v (inside [breaks[0], breaks[-1]]; NaN for NaN). Interval j with breaks[j]
    <= v < breaks[j + 1] (``left_closed``; the last interval holds its right end) or breaks[j]
    < v <= breaks[j + 1] (the first holds its left end), found from a uniform-spacing guess
    moved to the right interval (one step on a uniform table, any increasing table works), then
    Horner on c[:, j]."""
    if not np.isfinite(v):
        return np.nan
    m = breaks.size - 1
    x0, step = breaks[0], (breaks[m] - breaks[0]) / m
    j = min(max(int((v - x0) / step), 0), m - 1)
    if left_closed:
        while j > 0 and v < breaks[j]:
            j -= 1
        while j < m - 1 and v >= breaks[j + 1]:
            j += 1
    else:
        while j > 0 and v <= breaks[j]:
            j -= 1
        while j < m - 1 and v > breaks[j + 1]:
            j += 1
    t = v - breaks[j]
    if derivative == 0:
        return ((c[0, j] * t + c[1, j]) * t + c[2, j]) * t + c[3, j]
    return (3.0 * c[0, j] * t + 2.0 * c[1, j]) * t + c[2, j]


@inline_kernel
def slope_at(theta, tables):
    """d phi_h / d theta_h at ``theta`` [rad] from :attr:`QrxResponse.tables` (clamped to the
    table: the end intervals' slopes outside it), as :meth:`QrxResponse.slope_per_rad`."""
    breaks, c, left_closed = tables[0], tables[1], tables[2]
    v = min(max(theta, breaks[0]), breaks[breaks.size - 1]) if np.isfinite(theta) else theta
    return cubic_at(v, breaks, c, 1, left_closed)


@inline_kernel
def angle_at(p, a, f, c, buckets):
    """theta = f^-1(p) [rad] on the usable table (angles ``a``, imbalances ``f`` strictly
    increasing, cubics ``c``, ``buckets`` of :attr:`QrxResponse.tables`), NaN outside [f[0],
    f[-1]] (or for NaN).

    The interval j holding p (f[j] <= p < f[j + 1]: from its bucket's first interval);
    a linear piece (no quadratic or cubic term) is inverted exactly as linear interpolation with
    the axes swapped; a cubic one by Newton steps on its cubic, kept inside the interval, from
    its series reversion (third order), until a step moves theta by at most 1e-8 of the
    interval (the next would move it by ~1e-16: converged; 1-3 steps, 2.1 on average over the
    shipped table, at most 6)."""
    m = len(f)
    if not (p >= f[0] and p <= f[m - 1]):
        return np.nan
    if p == f[m - 1]:
        return a[m - 1]
    k = min(int((p - f[0]) / (f[m - 1] - f[0]) * buckets.size), buckets.size - 1)
    j = buckets[k]
    while j > 0 and p < f[j]:  # (the bucket's rounding)
        j -= 1
    while j < m - 2 and p >= f[j + 1]:
        j += 1
    h = a[j + 1] - a[j]
    c0, c1, c2, c3 = c[0, j], c[1, j], c[2, j], c[3, j]
    if c0 == 0.0 and c1 == 0.0:
        return h / (f[j + 1] - f[j]) * (p - f[j]) + a[j]
    if c2 > 0.0:  # the cubic's series reversion to third order: dx = t (1 - r1 t + (2 r1^2 - r0) t^2)
        t, r1, r0 = (p - c3) / c2, c1 / c2, c0 / c2
        dx = min(max(t * (1.0 - r1 * t + (2.0 * r1 * r1 - r0) * t * t), 0.0), h)
    else:  # a flat start of the interval: the chord
        dx = (p - f[j]) / (f[j + 1] - f[j]) * h
    for _ in range(6):
        new = min(max(dx - (((c0 * dx + c1) * dx + c2) * dx + c3 - p) / ((3 * c0 * dx + 2 * c1) * dx + c2), 0.0), h)
        converged = abs(new - dx) <= 1e-8 * h  # quadratic convergence: the next step is below 1e-16
        dx = new
        if converged:
            break
    return a[j] + dx


@kernel
def _angles(phi, a, f, c, buckets, out):
    for k in range(phi.size):
        out[k] = angle_at(phi[k], a, f, c, buckets)


def read_response_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a response table CSV with columns ``angle_deg, imbalance`` (``#`` comments)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError:
        raise VvlpError(f"{path}: cannot read QRX response table") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines or [c.strip() for c in lines[0].split(",")] != ["angle_deg", "imbalance"]:
        raise VvlpError(f"{path}: QRX response table needs the header 'angle_deg,imbalance'")
    try:
        data = np.array([[float(c) for c in ln.split(",")] for ln in lines[1:]])
    except ValueError as exc:
        raise VvlpError(f"{path}: malformed QRX response row ({exc})") from None
    if data.ndim != 2 or data.shape[1] != 2 or data.shape[0] < 3:
        raise VvlpError(f"{path}: QRX response table needs at least 3 rows of 2 numbers")
    return data[:, 0], data[:, 1]


def make_qrx_response(qrx_cfg) -> QrxResponse:
    """The response a :class:`~vvlp_sumo.config.QrxConfig` describes (shipped name or a path)."""
    name = qrx_cfg.response_table
    if name in SHIPPED_TABLES:
        with resources.as_file(resources.files(__package__) / "data" / SHIPPED_TABLES[name]) as p:
            angle_deg, phi = read_response_csv(p)
    else:
        angle_deg, phi = read_response_csv(name)
    fov = np.radians(qrx_cfg.usable_fov_deg)
    angle = np.radians(angle_deg)
    if not np.all(np.diff(angle) > 0):
        raise VvlpError(f"{name}: angle_deg must be strictly increasing")
    inside = np.abs(angle) <= fov + 1e-12
    if angle[0] > -fov + 1e-12 or angle[-1] < fov - 1e-12:
        raise VvlpError(
            f"{name}: table does not cover the usable FoV +-{qrx_cfg.usable_fov_deg:g} deg (qrx.usable_fov_deg)"
        )
    if not np.all(np.diff(phi[inside]) > 0):
        raise VvlpError(
            f"{name}: imbalance is not strictly increasing inside the usable FoV "
            f"+-{qrx_cfg.usable_fov_deg:g} deg; lower qrx.usable_fov_deg"
        )
    return QrxResponse(angle, phi, qrx_cfg.response_interpolation, fov)
