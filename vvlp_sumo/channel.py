"""Optical channel: received power per quadrant, weather attenuation, delay, noise and SNR.

All functions are vectorised over links (structure of arrays). A link is one TX seen by one
receiver; geometry is given in the *receiver-face frame* (PHYSICS.md 1): origin at the receiver,
x lateral (toward the face's second receiver), y along the face's outward normal, z up.

Models and their sources:

* Received power, ``solid_angle`` (PHYSICS.md 2, paper Eq. 3 for a point source):
  P_r = I(h, v) A_rx cos(psi) / d^2, psi the incidence angle at the aperture.
* Received power, ``survey_planar_corners`` (SURVEY_PRESET.md 3): planar-angle corner
  approximation of the survey's simulator, without the incidence cosine.
* Weather: factor 10^(-a d / 10), a in dB/m (paper Table), d the 3-D distance.
* Delay: tau = d / c (paper Eq. 4), d 3-D (``physics``) or horizontal (survey).
* Noise: paper Eq. (5) per quadrant in the effective band B_eff, as a one-sided PSD
  N0 = sigma^2 / B_eff, per-sample variance N0 f_s / 2 (PHYSICS.md 4); or the survey
  simulator's per-sample variance K_P P + K_0 (SURVEY_PRESET.md 7).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .config import Config
from .constants import BOLTZMANN_J_PER_K, ELEMENTARY_CHARGE_C
from .errors import ConfigError
from .jit import inline_kernel, kernel
from .optics.qrx import QrxResponse, cubic_at, make_qrx_response, quadrant_split_at
from .optics.tx_patterns import LambertianPattern, TabulatedPattern, make_pattern
from .reasons import Reason


@dataclass(frozen=True, eq=False)
class ChannelModel:
    """A configuration with its TX pattern and QRX response built once (files read once)."""

    cfg: Config
    pattern: LambertianPattern | TabulatedPattern
    qrx: QrxResponse

    @classmethod
    def from_config(cls, cfg: Config) -> "ChannelModel":
        if cfg.qrx.power_model == "survey_planar_corners" and cfg.tx.pattern != "lambertian":
            raise ConfigError("qrx.power_model = 'survey_planar_corners' needs tx.pattern = 'lambertian'")
        return cls(cfg, make_pattern(cfg.tx), make_qrx_response(cfg.qrx))


@dataclass(frozen=True)
class LinkGeometry:
    """Links in the receiver-face frame (arrays of n links).

    ``tx_xyz_m``: TX position relative to the receiver [m], shape (n, 3).
    ``tx_boresight``: unit boresight of the TX in the same frame: (n, 2) horizontal (flat road,
    A1), or (n, 3) where the frames are the vehicles' own, pitched with the road
    (:func:`~vvlp_sumo.geometry.face_pair_geometry`; its z the tilt between the two vehicles'
    pitches). A tail light facing the receiver of a parallel follower has boresight (0, -1).
    """

    tx_xyz_m: np.ndarray
    tx_boresight: np.ndarray

    @cached_property
    def _frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(distance, boresight_cos, bearing) in one compiled pass (:func:`_geometry_arrays`)
        and numpy's arctan2 (SIMD), once per geometry: every stage asks for them."""
        tx = np.asarray(self.tx_xyz_m, float)
        shape = tx.shape[:-1]
        bore = np.asarray(self.tx_boresight, float)
        bore = np.broadcast_to(bore, shape + bore.shape[-1:]).reshape(-1, bore.shape[-1])
        n = bore.shape[0]
        distance, boresight_cos, xy = np.empty(n), np.empty(n), np.empty((2, n))
        _geometry_arrays(tx.reshape(-1, 3), bore, distance, boresight_cos, xy)
        return distance.reshape(shape), boresight_cos.reshape(shape), np.arctan2(xy[0], xy[1]).reshape(shape)

    @property
    def distance_m(self) -> np.ndarray:
        """3-D TX-RX distance [m]."""
        return self._frame[0]

    @property
    def bearing_rad(self) -> np.ndarray:
        """Horizontal angle of arrival theta = atan2(x, y) [rad] (paper Eq. 4)."""
        return self._frame[2]

    def tx_frame_angles_rad(self) -> tuple[np.ndarray, np.ndarray]:
        """(h, v) of the TX->RX direction in the lamp's H-V frame (see optics.tx_patterns).

        The lamp's lateral axis is b x z (horizontal in the receiver's frame) over its length
        b_h = |(b_x, b_y)|, its up axis lateral x b = (-b_x b_z / b_h, -b_y b_z / b_h, b_h): z
        for a horizontal boresight. (With pitched frames, the lamp's roll about its boresight
        relative to the receiver's frame, second order in pitch times yaw, is neglected.)"""
        # the angles of the (unnormalised) TX->RX vector -tx_xyz: atan2 needs no unit vector
        t, b = self.tx_xyz_m, self.tx_boresight
        x, y, z = t[..., 0], t[..., 1], t[..., 2]
        fwd = -(x * b[..., 0] + y * b[..., 1])  # along the boresight (sums over a length-2 axis
        lat = -(x * b[..., 1] - y * b[..., 0])  # are slow in numpy); lateral: along b x z_up
        if b.shape[-1] == 2:
            return np.arctan2(lat, fwd), np.arctan2(-z, np.hypot(lat, fwd))
        b_h = np.hypot(b[..., 0], b[..., 1])
        up = -(z * b_h + fwd * b[..., 2] / b_h)
        fwd = fwd - z * b[..., 2]
        lat = lat / b_h
        return np.arctan2(lat, fwd), np.arctan2(up, np.hypot(lat, fwd))

    @property
    def boresight_cos(self) -> np.ndarray:
        """cos phi of the TX->RX direction off the TX's boresight: its component
        along the boresight over the distance (= cos h cos v of :meth:`tx_frame_angles_rad`)."""
        return self._frame[1]

    @property
    def tx_heading_from_y_rad(self) -> np.ndarray:
        """Target heading relative to the face normal, from +y toward +x [rad]: the angle of the
        TX's *back* direction (-boresight). 0 for a parallel leading vehicle's tail light."""
        return np.arctan2(-self.tx_boresight[..., 0], -self.tx_boresight[..., 1])


def facing_geometry(tx_xyz_m: np.ndarray) -> LinkGeometry:
    """Links whose TXs face the receiver face squarely (boresight -y: parallel vehicles)."""
    tx = np.atleast_2d(np.asarray(tx_xyz_m, dtype=float))
    bore = np.broadcast_to(np.array([0.0, -1.0]), tx.shape[:-1] + (2,))
    return LinkGeometry(tx, bore)


# Survey simulator's normalisation of the planar corner model [deg^2] per integer Lambertian
# order (SURVEY_PRESET.md 3). Other orders: the disk integral 2 pi int_0^90 r cos^m(r) dr (ours).
SURVEY_PLANAR_NORM_DEG2 = {11: 1769.303, 3: 3666.131, 1: 7575.257}


def _planar_norm_deg2(order: float) -> float:
    if order in SURVEY_PLANAR_NORM_DEG2:
        return SURVEY_PLANAR_NORM_DEG2[int(order)]
    r = np.linspace(0.0, 90.0, 20001)
    return float(2 * np.pi * np.trapezoid(r * np.cos(np.radians(r)) ** order, r))


def _survey_planar_power_w(geom: LinkGeometry, power_w: float, order: float, side_m: float) -> np.ndarray:
    """SURVEY_PRESET.md 3: P = P_tx |a1-a2| |b1-b2| mean(cos^m(sqrt(a^2+b^2))) / N_norm."""
    x, y, z = (geom.tx_xyz_m[..., i] for i in range(3))
    hdg_deg = np.degrees(geom.tx_heading_from_y_rad)
    half = side_m / 2
    a1 = 90.0 - np.degrees(np.arctan2(y, x - half)) - hdg_deg
    a2 = 90.0 - np.degrees(np.arctan2(y, x + half)) - hdg_deg
    b1 = 90.0 - np.degrees(np.arctan2(y, z - half))
    b2 = 90.0 - np.degrees(np.arctan2(y, z + half))
    corners = [np.cos(np.radians(np.hypot(a, b))) ** order for a in (a1, a2) for b in (b1, b2)]
    return power_w * np.abs(a1 - a2) * np.abs(b1 - b2) * np.mean(corners, axis=0) / _planar_norm_deg2(order)


def received_power_w(geom: LinkGeometry, model: ChannelModel) -> tuple[np.ndarray, np.ndarray]:
    """Optical power at the receiver aperture before weather attenuation [W], and a reason
    (:func:`received_power_at`).

    Reasons: BEHIND_RECEIVER (y <= 0), PATTERN_ZERO (no light toward the receiver).
    """
    tx = np.asarray(geom.tx_xyz_m, float).reshape(-1, 3)
    distance = np.asarray(geom.distance_m, float).reshape(-1)
    source, planar = _source(geom, model)
    power, reason = np.empty(len(tx)), np.empty(len(tx), np.int8)
    _received_powers(
        tx, distance, np.asarray(source, float).reshape(-1), planar, model.cfg.qrx.aperture_area_m2, power, reason
    )
    shape = np.shape(geom.tx_xyz_m)[:-1]
    return power.reshape(shape), reason.reshape(shape)


def _source(geom: LinkGeometry, model: ChannelModel):
    """(what the TX sends toward each receiver, planar): the intensity [W/sr] (Eq. 3), or with
    the survey's planar corner model its raw power [W] itself (SURVEY_PRESET.md 3; zero behind
    the lamp)."""
    cfg = model.cfg
    if cfg.qrx.power_model == "survey_planar_corners":
        h, _ = geom.tx_frame_angles_rad()
        power = _survey_planar_power_w(geom, cfg.tx.power_w, model.pattern.order, cfg.qrx.detector_side_m)
        return np.where(np.abs(h) < np.pi / 2, power, 0.0), True
    return model.pattern.intensity_toward(geom), False


_BEHIND, _PATTERN_ZERO = int(Reason.BEHIND_RECEIVER), int(Reason.PATTERN_ZERO)
_OUT_OF_RANGE, _OUT_OF_FOV = int(Reason.OUT_OF_RANGE), int(Reason.OUT_OF_FOV)


@inline_kernel
def received_power_at(source, y, d, planar, aperture_m2):
    """(P [W], reason) of one link, paper Eq. 3 / PHYSICS.md 2: P = I A_rx cos(psi) / d^2 from
    the intensity I toward the receiver (``planar``: ``source`` is the power itself), cos(psi)
    = y / d clipped at 0; zero with BEHIND_RECEIVER for y <= 0, PATTERN_ZERO without light."""
    p = source if planar else source * aperture_m2 * max(y / d, 0.0) / (d * d)
    if not y > 0.0:
        return 0.0, _BEHIND
    return p, (0 if p > 0.0 else _PATTERN_ZERO)


@inline_kernel
def attenuation_at(d, attenuation_db_per_m):
    """Weather power factor 10^(-a d / 10) (paper Table 'Attenuation', ref. fograin); 1 in clear
    weather (a = 0)."""
    return 1.0 if attenuation_db_per_m == 0.0 else 10.0 ** (-attenuation_db_per_m * d / 10.0)


@inline_kernel
def delay_at(x, y, d, delay_3d, speed_of_light):
    """One-way delay tau = d / c [s] (paper Eq. 4); d the 3-D distance or, not ``delay_3d``, the
    horizontal one."""
    return (d if delay_3d else np.hypot(x, y)) / speed_of_light


@kernel
def _received_powers(tx, distance, source, planar, aperture_m2, power, reason):
    for i in range(tx.shape[0]):
        power[i], reason[i] = received_power_at(source[i], tx[i, 1], distance[i], planar, aperture_m2)


@kernel
def _attenuations(d, attenuation_db_per_m, out):
    for i in range(d.size):
        out[i] = attenuation_at(d[i], attenuation_db_per_m)


@kernel
def _delays(tx, distance, delay_3d, speed_of_light, out):
    for i in range(distance.size):
        out[i] = delay_at(tx[i, 0], tx[i, 1], distance[i], delay_3d, speed_of_light)


def attenuation_factor(distance_m: np.ndarray, attenuation_db_per_m: float) -> np.ndarray:
    """Weather power factor 10^(-a d / 10) (:func:`attenuation_at`)."""
    d = np.ascontiguousarray(distance_m, float)
    out = np.empty(d.shape)
    _attenuations(d.reshape(-1), float(attenuation_db_per_m), out.reshape(-1))
    return out


def propagation_delay_s(geom: LinkGeometry, cfg: Config) -> np.ndarray:
    """One-way delay tau = d / c (:func:`delay_at`); d 3-D or horizontal per timing.delay_geometry."""
    tx = np.asarray(geom.tx_xyz_m, float).reshape(-1, 3)
    out = np.empty(len(tx))
    delay_3d = cfg.timing.delay_geometry == "3d"
    _delays(tx, np.asarray(geom.distance_m, float).reshape(-1), delay_3d, cfg.timing.speed_of_light_m_per_s, out)
    return out.reshape(np.shape(geom.tx_xyz_m)[:-1])


#: mean over peak optical power of the tone (P(t) = P_peak (1 + sin) / 2)
MEAN_OVER_PEAK = 0.5


def quadrant_noise_variance_a2(quadrant_power_w: np.ndarray, background_a: float, cfg: Config) -> np.ndarray:
    """Paper Eq. (5): noise variance of one quadrant's photocurrent in B = B_eff [A^2].

    sigma^2 = 2 q gamma P B + 2 q I_bg I_B2 B + 4 k T (I_B2 B / R + (2 pi C)^2 Gamma I_B3 B^3 / g)

    Shot noise follows the mean photocurrent: the tone's optical power swings between 0 and its
    peak ``quadrant_power_w`` (current amplitude gamma P / 2 about a mean of gamma P / 2), so P
    in the signal term is the mean power, half the peak (PHYSICS.md 4; the survey's simulator
    uses the peak, SURVEY_PRESET.md 7, kept in its per-sample model)."""
    per_watt, floor = _eq5_terms(background_a, cfg)
    return per_watt * np.asarray(quadrant_power_w) + floor


def _eq5_terms(background_a: float, cfg: Config) -> tuple[float, float]:
    """Eq. (5) as sigma^2 = a P + b (affine in the quadrant's peak power P): (a [A^2/W], b [A^2])."""
    n, gamma = cfg.noise, cfg.qrx.responsivity_a_per_w
    b = n.effective_bandwidth_hz
    q, k = ELEMENTARY_CHARGE_C, BOLTZMANN_J_PER_K
    per_watt = 2 * q * gamma * n.signal_shot_scale * MEAN_OVER_PEAK * b
    thermal = (
        4
        * k
        * n.temperature_k
        * (
            n.i_b2 * b / n.feedback_resistance_ohm
            + (2 * np.pi * n.capacitance_f) ** 2 * n.channel_noise_factor * n.i_b3 * b**3 / n.transconductance_s
        )
    )
    return per_watt, 2 * q * background_a * n.i_b2 * b + thermal


# Survey simulator's per-sample noise coefficients (SURVEY_PRESET.md 7), with its rounded
# q = 1.6e-19 C and k = 1.38e-23 J/K and B = 10 MHz; the 0.01 factors scale 10 MHz -> 100 kHz.
SURVEY_K_P_A2_PER_W = 1.6e-12  # 2 q gamma B_fe, not scaled to 100 kHz
SURVEY_BG_COEF_A = 1.7984e-12  # 2 q I_B2 B_fe
SURVEY_THERMAL_R_COEF_A2_PER_K = 1.092338e-19  # 4 k I_B2 B_fe / R
SURVEY_THERMAL_C_COEF_A2_PER_K = 1.868668e-20  # 4 k (2 pi C)^2 Gamma I_B3 B_fe^3 / g


def per_sample_noise_variance_a2(quadrant_power_w: np.ndarray, background_a: float, cfg: Config) -> np.ndarray:
    """Variance of one ADC sample of one quadrant's noise [A^2].

    ``psd``: N0 f_s / 2 with N0 = sigma^2(Eq. 5) / B_eff (PHYSICS.md 4).
    ``survey_per_sample``: K_P P + K_0 (SURVEY_PRESET.md 7); P is the quadrant's total power.
    Both are affine in P, evaluated as a P + b (one pass over the array)."""
    per_watt, floor = per_sample_noise_terms(background_a, cfg)
    return per_watt * np.asarray(quadrant_power_w) + floor


def per_sample_noise_terms(background_a: float, cfg: Config) -> tuple[float, float]:
    """:func:`per_sample_noise_variance_a2` = a P + b: (a [A^2/W], b [A^2])."""
    if cfg.noise.model == "survey_per_sample":
        t = cfg.noise.temperature_k
        k0 = 0.01 * SURVEY_BG_COEF_A * background_a + t * (
            0.01 * SURVEY_THERMAL_R_COEF_A2_PER_K + 0.01**3 * SURVEY_THERMAL_C_COEF_A2_PER_K
        )
        return SURVEY_K_P_A2_PER_W * cfg.noise.signal_shot_scale, k0
    per_watt, floor = _eq5_terms(background_a, cfg)
    to_sample = cfg.noise.adc_rate_hz / 2 / cfg.noise.effective_bandwidth_hz  # sigma^2 / B_eff * f_s / 2
    return per_watt * to_sample, floor * to_sample


def noise_psd_a2_per_hz(quadrant_power_w: np.ndarray, background_a: float, cfg: Config) -> np.ndarray:
    """One-sided noise PSD N0 of one quadrant in the pass band [A^2/Hz].

    ``psd``: sigma^2(Eq. 5, B = B_eff) / B_eff. ``survey_per_sample``: the PSD that the survey's
    per-sample variance implies at the ADC rate, 2 var / f_s.
    """
    if cfg.noise.model == "survey_per_sample":
        return 2 * per_sample_noise_variance_a2(quadrant_power_w, background_a, cfg) / cfg.noise.adc_rate_hz
    return quadrant_noise_variance_a2(quadrant_power_w, background_a, cfg) / cfg.noise.effective_bandwidth_hz


@dataclass(frozen=True)
class LinkBudget:
    """Per-link channel quantities (arrays of n links; NaN where ``reason`` is not OK).

    The noise quantities are computed on first use (the measurement stage needs only the powers
    and delays at the window's ends; it evaluates the noise at mid-window itself)."""

    distance_m: np.ndarray
    bearing_rad: np.ndarray
    power_w: np.ndarray  # after weather attenuation, all four quadrants
    quadrant_power_w: np.ndarray  # shape (n, 4): A, B, C, D
    delay_s: np.ndarray
    reason: np.ndarray
    cfg: Config = field(repr=False)
    background_a: float = 0.0  # daylight background current of the budget [A]

    @cached_property
    def noise_psd_a2_per_hz(self) -> np.ndarray:
        """(n, 4) one-sided noise PSD per quadrant [A^2/Hz]."""
        return noise_psd_a2_per_hz(self.quadrant_power_w, self.background_a, self.cfg)

    @cached_property
    def noise_sigma_per_sample_a(self) -> np.ndarray:
        """(n, 4) noise sigma of one ADC sample per quadrant [A]."""
        return np.sqrt(per_sample_noise_variance_a2(self.quadrant_power_w, self.background_a, self.cfg))

    @cached_property
    def noise_sigma_band_a(self) -> np.ndarray:
        """(n, 4) noise sigma per quadrant in the effective band B_eff [A]."""
        return np.sqrt(self.noise_psd_a2_per_hz * self.cfg.noise.effective_bandwidth_hz)

    @cached_property
    def snr_band_db(self) -> np.ndarray:
        """Tone power / noise power in B_eff, summed quadrants [dB]. Tone amplitude of the summed
        quadrant photocurrents: gamma P / 2 (SURVEY_PRESET.md 7: the LED is modulated between 0
        and its peak power), pass-band power A^2 / 2."""
        amplitude = self.cfg.qrx.responsivity_a_per_w * self.power_w / 2
        snr = amplitude**2 / 2 / (np.sum(self.noise_psd_a2_per_hz, axis=-1) * self.cfg.noise.effective_bandwidth_hz)
        with np.errstate(divide="ignore"):
            return np.where(self.reason == Reason.OK, 10 * np.log10(snr), np.nan)


def link_budget(
    geom: LinkGeometry, model: ChannelModel, weather: str | None = None, daylight: str | None = None
) -> LinkBudget:
    """Everything the measurement stage needs about each link, for one weather x daylight
    (default: the configured conditions).

    Two compiled passes (the geometry's :func:`_geometry_arrays`, :func:`_budget_arrays` with
    the per-link helpers :func:`received_power_at`, :func:`attenuation_at` and :func:`delay_at`
    that the array functions above loop over too) around the numpy array operations that are
    SIMD there (the bearing's arctan2, the pattern's cos^m)."""
    cfg, qrx = model.cfg, model.qrx
    tx = np.asarray(geom.tx_xyz_m, float)
    n = tx.shape[0]
    distance, theta = geom.distance_m, geom.bearing_rad
    source, planar = _source(geom, model)
    power, q_power, delay, reason = np.empty(n), np.empty((n, 4)), np.empty(n), np.empty(n, np.int8)
    breaks, cubics = qrx.tables[:2]
    _budget_arrays(
        tx,
        distance,
        theta,
        np.asarray(source, float),
        planar,
        cfg.qrx.aperture_area_m2,
        cfg.weather.attenuation_db_per_m(weather),
        cfg.qrx.max_range_m,
        np.radians(cfg.qrx.lens_fov_deg),
        cfg.timing.delay_geometry == "3d",
        cfg.timing.speed_of_light_m_per_s,
        breaks,
        cubics,
        qrx.imbalance[-1] if qrx.interpolation == "linear" else np.nan,
        power,
        q_power,
        delay,
        reason,
    )
    return LinkBudget(
        distance_m=distance,
        bearing_rad=theta,
        power_w=power,
        quadrant_power_w=q_power,
        delay_s=delay,
        reason=reason,
        cfg=cfg,
        background_a=cfg.daylight.background_a(daylight),
    )


@kernel
def _geometry_arrays(tx, bore, distance, boresight_cos, xy):
    """Per link: the 3-D distance sqrt(x^2 + y^2 + z^2), cos phi off the TX's boresight (the
    TX->RX direction -tx along the boresight, (n, 2) horizontal or (n, 3), over the distance)
    and the TX's (x, y) as two contiguous rows (for numpy's arctan2)."""
    tilted = bore.shape[1] == 3
    for i in range(tx.shape[0]):
        x, y, z = tx[i, 0], tx[i, 1], tx[i, 2]
        d = np.sqrt(x * x + y * y + z * z)
        distance[i] = d
        along = x * bore[i, 0] + y * bore[i, 1]
        if tilted:
            along += z * bore[i, 2]
        boresight_cos[i] = -along / d
        xy[0, i], xy[1, i] = x, y


@kernel
def _budget_arrays(
    tx, distance, theta, source, planar, aperture_m2, attenuation_db_per_m, max_range_m, lens_fov_rad,
    delay_3d, speed_of_light, breaks, cubics, right_end_imbalance,  # inputs
    power, q_power, delay, reason,  # outputs
):  # fmt: skip
    """Per link: the received power (:func:`received_power_at`) times the weather factor
    (:func:`attenuation_at`); the reason OUT_OF_RANGE beyond ``max_range_m``, OUT_OF_FOV
    outside the lens's FoV (earlier reasons win); the quadrant powers P (1 -+ phi_h) / 4 of
    the response at the clamped bearing (a linear table's right end exactly its last value,
    ``right_end_imbalance``, as linear interpolation gives it; NaN for PCHIP); the delay
    (:func:`delay_at`)."""
    first, last = breaks[0], breaks[breaks.size - 1]
    for i in range(tx.shape[0]):
        d, y = distance[i], tx[i, 1]
        p, code = received_power_at(source[i], y, d, planar, aperture_m2)
        p = p * attenuation_at(d, attenuation_db_per_m)
        if not d <= max_range_m:
            code = _OUT_OF_RANGE
        elif code == 0 and not abs(theta[i]) <= lens_fov_rad:
            code = _OUT_OF_FOV
        power[i], reason[i] = p, code
        t = min(max(theta[i], first), last)
        if t == last and np.isfinite(right_end_imbalance):
            phi = right_end_imbalance
        else:
            phi = cubic_at(t, breaks, cubics, 0, True)
        q_power[i, 0], q_power[i, 2] = quadrant_split_at(p, phi)
        q_power[i, 1], q_power[i, 3] = q_power[i, 0], q_power[i, 2]
        delay[i] = delay_at(tx[i, 0], y, d, delay_3d, speed_of_light)
