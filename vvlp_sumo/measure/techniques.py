"""Measurement techniques of the survey's Table II, vectorised over links.

* QRX direct bearing (Soner, TVT): coherent per-quadrant amplitudes A_q (lock-in projected on
  the estimated phase of the summed signal, or on the true one with the survey's genie
  reference), horizontal imbalance phi_h = ((A_C + A_D) - (A_A + A_B)) / sum A,
  theta = f^-1(phi_h) through the QRX response.
* DFT-based direct range (Roberts' technique used against the known transmitted tone, survey
  Section III-C): round-trip phase phi of the summed signal, d = c phi / (4 pi f_e).
* DFT-based differential range: the phase of zeta_i conj(zeta_l) between two receivers of one TX,
  i.e. Delta d = d_i - d_l (Eq. 6).
* Differential bearing: difference of two direct bearings (survey Table II, note c).
* Auto-digital direct range: :mod:`vvlp_sumo.measure.autodigital`.

Each measurement comes with its predicted standard deviation from the analytic model (first
order in noise), used for weighting and CRLBs, and NaN plus a reason where there is none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..angles import atan2_near_zero
from ..channel import ChannelModel
from ..jit import inline_kernel, kernel
from ..optics.qrx import angle_at, slope_at
from ..reasons import Reason
from .lockin import analytic_lockin, analytic_noise, quadrant_estimate_at, waveform_lockin
from .signals import LinkSignals

#: Range phases are wrapped into [-PHASE_WRAP_LOW, 2 pi - PHASE_WRAP_LOW) so that noise on a
#: short range does not wrap to the far end of the 150 m ambiguity interval.
PHASE_WRAP_LOW_RAD = 0.5


@dataclass(frozen=True)
class LinkMeasurements:
    """Direct measurements per link (arrays over n links)."""

    bearing_rad: np.ndarray
    bearing_std_rad: np.ndarray  # predicted (analytic, first order)
    bearing_reason: np.ndarray
    range_m: np.ndarray
    range_std_m: np.ndarray  # predicted
    range_reason: np.ndarray
    snr_window_db: np.ndarray  # measured post-integration SNR of the range signal
    #: the link's reason by its budget and expected (noise-free) SNR: OK where the link is in
    #: view, whatever this window's noise did (:func:`expected_reason`)
    expected_reason: np.ndarray


def range_per_rad_m(sig: LinkSignals) -> float:
    """d(range)/d(phase) = c / (4 pi f_e) [m/rad] for the round-trip phase."""
    return sig.speed_of_light_m_per_s / (4 * np.pi * sig.tone_frequency_hz)


def range_component_var_a2(sig: LinkSignals, single_channel: bool) -> np.ndarray:
    """(n,) noise variance per I/Q component of the range signal's lock-in amplitude."""
    return sig.single_lockin_var_per_component_a2 if single_channel else sig.range_lockin_var_per_component_a2


def predicted_stds(
    sig: LinkSignals, model: ChannelModel, single_channel: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(bearing_std_rad, range_std_m) to first order in noise, from the true amplitudes, of
    every link (also those not in view; :func:`_predicted_stds_at`)."""
    n = sig.amplitude_a.shape[0]
    bearing_std, range_std = np.empty(n), np.empty(n)
    _predicted_stds(
        sig.amplitude_mid_a,
        sig.amplitude_total_a,
        sig.lockin_var_per_component_a2,
        range_component_var_a2(sig, single_channel),
        np.ascontiguousarray(sig.bearing_true_rad, float),
        range_per_rad_m(sig),
        model.qrx.tables,
        bearing_std,
        range_std,
    )
    return bearing_std, range_std


@inline_kernel
def _predicted_stds_at(mid, total, var_c, var_range, bearing_true, range_per_rad, qrx_tables):
    """(bearing std [rad], range std [m]) of one link: the range from the summed signal's phase
    std sqrt(var_range) / |A|; the bearing from the imbalance phi_h = (R - L) / (R + L) (R, L
    the right and left quadrant pairs' amplitudes), var phi_h = 4 (L^2 var_R + R^2 var_L) /
    |A|^4, through the response's slope at the true bearing. ``mid`` (4,), ``var_c`` (4,)."""
    range_std = range_per_rad * np.sqrt(var_range) / total
    left, right = mid[0] + mid[1], mid[2] + mid[3]
    total2 = total * total
    var_left, var_right = var_c[0] + var_c[1], var_c[2] + var_c[3]
    var_phi = 4 / (total2 * total2) * (left * left * var_right + right * right * var_left)
    return np.sqrt(var_phi) / slope_at(bearing_true, qrx_tables), range_std


@kernel
def _predicted_stds(mid, total, var_c, var_range, bearing_true, range_per_rad, qrx_tables, bearing_std, range_std):
    for i in range(total.size):
        bearing_std[i], range_std[i] = _predicted_stds_at(
            mid[i], total[i], var_c[i], var_range[i], bearing_true[i], range_per_rad, qrx_tables
        )


def measure_links(
    sig: LinkSignals, model: ChannelModel, rng: np.random.Generator | None, fidelity: str | None = None
) -> LinkMeasurements:
    """Direct bearing and DFT direct range of every link, at the configured fidelity.

    ``bound``: no noise drawn (``rng`` unused); each link in view (:func:`_link_measurements`'s
    expected reason) gets its noise-free values (the true bearing, the range its true delay
    gives) and predicted stds, the bearing only inside the usable FoV as for the other
    fidelities. ``analytic`` and ``waveform``: the lock-in estimates of
    :mod:`~vvlp_sumo.measure.lockin`, the range phase -angle(zeta_range) (analytic: the
    mean-of-angles estimator equals the ML one to first order) or the waveform's mean of angles.

    One compiled pass (:func:`_link_measurements`) draws the analytic estimates
    (:func:`~vvlp_sumo.measure.lockin.quadrant_estimate_at`, the normals drawn before it in
    :func:`~vvlp_sumo.measure.lockin.analytic_noise`'s order) and measures them; the waveform's
    estimates (and the survey's separate range front end) come in as arrays."""
    m = model.cfg.measure
    fidelity = fidelity or m.fidelity
    single = m.range_input == "single_channel"
    n = sig.amplitude_a.shape[0]
    none = np.empty((0, 4))
    noise_re, noise_im, zq, zr, phase = none, none, none.astype(complex), np.empty(0, complex), np.empty(0)
    if fidelity == "waveform":
        zq, zr, moa = waveform_lockin(sig, rng, single, m.phase_estimator == "mean_of_angles")
        phase = moa if m.phase_estimator == "mean_of_angles" else -np.angle(zr)
    elif fidelity != "bound" and single:  # the survey's separate range front end (ES1)
        zq, zr = analytic_lockin(sig, rng, single)
        phase = -np.angle(zr)
    elif fidelity != "bound":  # drawn inside the pass
        noise_re, noise_im = analytic_noise(rng, n)
    out = {k: np.empty(n) for k in ("bearing", "bearing_std", "range", "range_std", "snr")}
    reasons = {k: np.empty(n, np.int8) for k in ("bearing", "range", "expected")}
    _link_measurements(
        sig.amplitude_mid_a,
        sig.amplitude_total_a,
        sig.lockin_var_per_component_a2,
        range_component_var_a2(sig, single),
        sig.phase_mid_rad,
        np.ascontiguousarray(sig.bearing_true_rad, float),
        np.ascontiguousarray(sig.reason, np.int8),
        noise_re,
        noise_im,
        zq,
        zr,
        np.ascontiguousarray(phase, float),
        m.bearing_reference == "genie",
        range_per_rad_m(sig),
        10.0 ** (m.detection_snr_db / 10.0),
        # the threshold on Q_half = (a_q1 + a_q2) R_F / 2 as a sum of quadrant amplitudes [A]
        2.0 * m.bearing_min_lockin_v / model.cfg.noise.feedback_resistance_ohm,
        model.qrx.tables,
        out["bearing"],
        out["bearing_std"],
        reasons["bearing"],
        out["range"],
        out["range_std"],
        reasons["range"],
        out["snr"],
        reasons["expected"],
    )
    np.log10(out["snr"], out=out["snr"])
    out["snr"] *= 10.0
    return LinkMeasurements(
        bearing_rad=out["bearing"],
        bearing_std_rad=out["bearing_std"],
        bearing_reason=reasons["bearing"],
        range_m=out["range"],
        range_std_m=out["range_std"],
        range_reason=reasons["range"],
        snr_window_db=out["snr"],
        expected_reason=reasons["expected"],
    )


#: reason codes as plain ints (compile-time constants of the kernels)
_BELOW_THRESHOLD, _OUT_OF_FOV = int(Reason.BELOW_THRESHOLD), int(Reason.OUT_OF_FOV)


@inline_kernel
def _first_not_ok(a, b, c):
    """The first non-OK of three reason codes (earlier arguments win)."""
    return a if a != 0 else (b if b != 0 else c)


@kernel
def _link_measurements(
    mid, total, var_c, var_range, phase_mid, bearing_true, reason,  # the window's signals
    noise_re, noise_im, zq, zr, phase_given,  # the lock-in estimates: drawn here, or given
    genie, range_per_rad, detection_snr, min_half_a, qrx_tables,  # settings
    bearing, bearing_std, bearing_reason, range_m, range_std, range_reason, snr_window, expected_reason,  # out
):  # fmt: skip
    """Every link's measurements in one pass (NaN plus a reason where a link has none).

    * the lock-in estimates: drawn here from ``noise_re``, ``noise_im`` (analytic,
      :func:`~vvlp_sumo.measure.lockin.quadrant_estimate_at`, their sum the range signal, its
      phase -angle(zeta) as phase_mid - angle(zeta e^{j phase_mid}): a small angle,
      :func:`~vvlp_sumo.angles.atan2_near_zero`), or given (``zq``, ``zr`` and their range
      phase ``phase_given``), or none (both empty: the bound fidelity, noise-free values);
    * expected reason: the channel's, then BELOW_THRESHOLD where the noise-free SNR |A|^2 /
      var_range (the range signal's noise variance per I/Q component) misses
      ``detection_snr`` (linear): deterministic, so every fidelity has the same links in view;
    * range from the phase (wrapped into [-PHASE_WRAP_LOW_RAD, 2 pi - PHASE_WRAP_LOW_RAD), d = c
      phi / (4 pi f_e)) where detected: by the window's SNR |zeta|^2 / var_range, by the
      expected one without estimates (then with the true bearing and phase);
    * bearing where also inside the usable FoV at the true bearing (the response saturates
      beyond: noise cannot bring a saturated link back) and, measured, where the imbalance of
      the coherent quadrant amplitudes Re(zeta_q ref) lies in the usable table; the reference
      phasor is the true mid-window phase with ``genie`` (the survey's, amplitudes taken as |.|,
      SURVEY_PRESET.md 8), else the measured conj(zeta) / |zeta|; BELOW_THRESHOLD where either
      half's amplitude sum (A + B or C + D; noise-free without estimates) is below
      ``min_half_a`` [A];
    * predicted stds (:func:`_predicted_stds_at`) with the bearing's and range's availability;
    * ``snr_window``: the window's SNR (linear) wherever the channel has a link, else NaN."""
    two_pi = 2 * np.pi
    drawn = noise_re.shape[0] > 0
    measured = drawn or zr.size > 0
    _, _, _, a_use, f_use, c_use, buckets, fov_rad = qrx_tables
    for i in range(total.size):
        channel = reason[i]
        if channel != 0:  # no link: nothing measured, whatever the noise
            bearing[i] = bearing_std[i] = range_m[i] = range_std[i] = snr_window[i] = np.nan
            bearing_reason[i] = range_reason[i] = expected_reason[i] = channel
            continue
        expected_snr = total[i] * total[i] / var_range[i]
        expected = channel if channel != 0 else (0 if expected_snr >= detection_snr else _BELOW_THRESHOLD)
        b_std, r_std = _predicted_stds_at(
            mid[i], total[i], var_c[i], var_range[i], bearing_true[i], range_per_rad, qrx_tables
        )
        detected, snr, theta, in_table, phase = expected, expected_snr, bearing_true[i], 0, phase_mid[i]
        if measured:
            if drawn or genie:
                c, s = np.cos(phase_mid[i]), np.sin(phase_mid[i])
            if drawn:
                z0r, z0i = quadrant_estimate_at(mid[i, 0], c, s, var_c[i, 0], noise_re[i, 0], noise_im[i, 0])
                z1r, z1i = quadrant_estimate_at(mid[i, 1], c, s, var_c[i, 1], noise_re[i, 1], noise_im[i, 1])
                z2r, z2i = quadrant_estimate_at(mid[i, 2], c, s, var_c[i, 2], noise_re[i, 2], noise_im[i, 2])
                z3r, z3i = quadrant_estimate_at(mid[i, 3], c, s, var_c[i, 3], noise_re[i, 3], noise_im[i, 3])
                zr_re, zr_im = 0.0 + z0r + z1r + z2r + z3r, 0.0 + z0i + z1i + z2i + z3i
                # -angle(zeta) = phase_mid - angle(zeta e^{j phase_mid})
                phase = phase_mid[i] - atan2_near_zero(zr_re * s + zr_im * c, zr_re * c - zr_im * s)
            else:
                z0r, z0i, z1r, z1i = zq[i, 0].real, zq[i, 0].imag, zq[i, 1].real, zq[i, 1].imag
                z2r, z2i, z3r, z3i = zq[i, 2].real, zq[i, 2].imag, zq[i, 3].real, zq[i, 3].imag
                zr_re, zr_im = zr[i].real, zr[i].imag
                phase = phase_given[i]
            magnitude2 = zr_re * zr_re + zr_im * zr_im
            snr = magnitude2 / var_range[i]
            detected = channel if channel != 0 else (0 if snr >= detection_snr else _BELOW_THRESHOLD)
            if genie:
                rr, ri = c, s
            else:
                magnitude = np.sqrt(magnitude2)
                rr, ri = zr_re / magnitude, -zr_im / magnitude
            a0, a1 = z0r * rr - z0i * ri, z1r * rr - z1i * ri
            a2, a3 = z2r * rr - z2i * ri, z3r * rr - z3i * ri
            if genie:
                a0, a1, a2, a3 = abs(a0), abs(a1), abs(a2), abs(a3)
            left, right = a0 + a1, a2 + a3
            theta = angle_at((right - left) / (right + left), a_use, f_use, c_use, buckets)  # NaN outside the table
            in_table = 0 if np.isfinite(theta) else _OUT_OF_FOV
        else:
            left, right = mid[i, 0] + mid[i, 1], mid[i, 2] + mid[i, 3]
        if in_table == 0 and (left < min_half_a or right < min_half_a):
            in_table = _BELOW_THRESHOLD
        # the phase shifted by the wrap, modulo 2 pi (the divisor's sign, as numpy's mod)
        shifted = phase + PHASE_WRAP_LOW_RAD
        shifted -= two_pi * np.floor(shifted / two_pi)
        usable = 0 if abs(bearing_true[i]) <= fov_rad else _OUT_OF_FOV
        b_reason = _first_not_ok(detected, usable, in_table)
        bearing_reason[i], range_reason[i], expected_reason[i] = b_reason, detected, expected
        ok_b, ok_r = b_reason == 0, detected == 0
        bearing[i] = theta if ok_b else np.nan
        bearing_std[i] = b_std if ok_b else np.nan
        range_m[i] = range_per_rad * (shifted - PHASE_WRAP_LOW_RAD) if ok_r else np.nan
        range_std[i] = r_std if ok_r else np.nan
        snr_window[i] = snr if channel == 0 else np.nan


@dataclass(frozen=True)
class DifferentialMeasurement:
    value: np.ndarray  # Delta = (RX i) - (RX l), [m] or [rad]
    std: np.ndarray  # predicted
    reason: np.ndarray


def _difference(v_i, s_i, r_i, v_l, s_l, r_l) -> DifferentialMeasurement:
    ok_i, ok_l = r_i == Reason.OK, r_l == Reason.OK
    ok = ok_i & ok_l
    # one link missing: NO_SECOND_LINK; both missing: the first one's own reason
    reason = np.where(ok, Reason.OK, np.where(ok_i | ok_l, Reason.NO_SECOND_LINK, r_i)).astype(np.int8)
    return DifferentialMeasurement(np.where(ok, v_i - v_l, np.nan), np.where(ok, np.hypot(s_i, s_l), np.nan), reason)


def differential_range(m_i: LinkMeasurements, m_l: LinkMeasurements) -> DifferentialMeasurement:
    """DFT differential range Delta d_il/j = d_ij - d_lj (Eq. 6): the phase of
    zeta_i conj(zeta_l) equals the difference of the two round-trip phases."""
    return _difference(m_i.range_m, m_i.range_std_m, m_i.range_reason, m_l.range_m, m_l.range_std_m, m_l.range_reason)


def differential_bearing(m_i: LinkMeasurements, m_l: LinkMeasurements) -> DifferentialMeasurement:
    """Differential bearing Delta theta_il/j = theta_ij - theta_lj (Eq. 6)."""
    return _difference(
        m_i.bearing_rad,
        m_i.bearing_std_rad,
        m_i.bearing_reason,
        m_l.bearing_rad,
        m_l.bearing_std_rad,
        m_l.bearing_reason,
    )
