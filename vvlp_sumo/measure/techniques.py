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

from ..channel import ChannelModel
from ..jit import kernel
from ..reasons import Reason, combine
from .lockin import analytic_lockin, waveform_lockin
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
    """(bearing_std_rad, range_std_m) to first order in noise, from the true amplitudes."""
    a = sig.amplitude_mid_a
    var_c = sig.lockin_var_per_component_a2
    total = sig.amplitude_total_a
    var_range = range_component_var_a2(sig, single_channel)
    with np.errstate(divide="ignore", invalid="ignore"):
        range_std = range_per_rad_m(sig) * np.sqrt(var_range) / total
        left, right = a[:, 0] + a[:, 1], a[:, 2] + a[:, 3]
        total2 = total * total  # (numpy's power is ~10x a multiplication)
        var_left, var_right = var_c[:, 0] + var_c[:, 1], var_c[:, 2] + var_c[:, 3]
        var_phi = 4 / (total2 * total2) * (left**2 * var_right + right**2 * var_left)
        bearing_std = np.sqrt(var_phi) / model.qrx.slope_per_rad(sig.bearing_true_rad)
    return bearing_std, range_std


def expected_snr_db(sig: LinkSignals, single_channel: bool) -> np.ndarray:
    """(n,) the range signal's post-integration SNR without noise: |A|^2 / (noise variance per
    I/Q component of the lock-in amplitude) [dB]."""
    with np.errstate(divide="ignore"):
        return 10 * np.log10(sig.amplitude_total_a**2 / range_component_var_a2(sig, single_channel))


def expected_reason(sig: LinkSignals, model: ChannelModel, snr_db: np.ndarray | None = None) -> np.ndarray:
    """(n,) whether a link is in view: its channel reason, then BELOW_THRESHOLD where its expected
    SNR misses ``measure.detection_snr_db``. Deterministic (no noise), so every fidelity has the
    same links in view; a window's noise may still miss a detection (``range_reason``)."""
    m = model.cfg.measure
    if snr_db is None:
        snr_db = expected_snr_db(sig, m.range_input == "single_channel")
    return combine(sig.reason, np.where(snr_db >= m.detection_snr_db, Reason.OK, Reason.BELOW_THRESHOLD))


def bound_links(sig: LinkSignals, model: ChannelModel) -> LinkMeasurements:
    """The ``bound`` fidelity: no noise drawn. Each link in view (:func:`expected_reason`) gets
    its noise-free values (true bearing, the range its true delay gives) and predicted stds;
    the bearing only inside the usable FoV, as for the other fidelities."""
    single = model.cfg.measure.range_input == "single_channel"
    snr_db = expected_snr_db(sig, single)
    detected = expected_reason(sig, model, snr_db)
    usable = np.where(model.qrx.in_fov(sig.bearing_true_rad), Reason.OK, Reason.OUT_OF_FOV)
    bearing_reason = combine(detected, usable)
    bearing_std, range_std = predicted_stds(sig, model, single)
    phase = np.mod(sig.phase_mid_rad + PHASE_WRAP_LOW_RAD, 2 * np.pi) - PHASE_WRAP_LOW_RAD
    ok_b, ok_r = bearing_reason == Reason.OK, detected == Reason.OK
    return LinkMeasurements(
        bearing_rad=np.where(ok_b, sig.bearing_true_rad, np.nan),
        bearing_std_rad=np.where(ok_b, bearing_std, np.nan),
        bearing_reason=bearing_reason,
        range_m=np.where(ok_r, range_per_rad_m(sig) * phase, np.nan),
        range_std_m=np.where(ok_r, range_std, np.nan),
        range_reason=detected,
        snr_window_db=np.where(sig.reason == Reason.OK, snr_db, np.nan),
        expected_reason=detected,
    )


def measure_links(
    sig: LinkSignals, model: ChannelModel, rng: np.random.Generator | None, fidelity: str | None = None
) -> LinkMeasurements:
    """Direct bearing and DFT direct range of every link, at the configured fidelity (``bound``:
    :func:`bound_links`, no noise, ``rng`` unused)."""
    m = model.cfg.measure
    fidelity = fidelity or m.fidelity
    if fidelity == "bound":
        return bound_links(sig, model)
    single = m.range_input == "single_channel"
    if fidelity == "waveform":
        zq, zr, moa = waveform_lockin(sig, rng, single, m.phase_estimator == "mean_of_angles")
        phase = moa if m.phase_estimator == "mean_of_angles" else -np.angle(zr)
    else:  # analytic: the mean-of-angles estimator equals the ML one to first order
        zq, zr = analytic_lockin(sig, rng, single)
        phase = -np.angle(zr)
    phase = np.mod(phase + PHASE_WRAP_LOW_RAD, 2 * np.pi) - PHASE_WRAP_LOW_RAD
    range_m = range_per_rad_m(sig) * phase

    var_range = range_component_var_a2(sig, single)
    with np.errstate(divide="ignore"):
        snr_db = 10 * np.log10(np.abs(zr) ** 2 / var_range)
    detected = combine(sig.reason, np.where(snr_db >= m.detection_snr_db, Reason.OK, Reason.BELOW_THRESHOLD))

    # coherent amplitudes Re(zq exp(j ref)): the reference is the true mid-window phase (genie)
    # or the measured one, exp(-j angle(zr)) = conj(zr) / |zr|
    with np.errstate(invalid="ignore", divide="ignore"):
        ref = np.exp(1j * sig.phase_mid_rad) if m.bearing_reference == "genie" else np.conj(zr) / np.abs(zr)
    amp = np.empty(zq.shape)
    _project(zq, ref, amp)
    if m.bearing_reference == "genie":
        amp = np.abs(amp)  # SURVEY_PRESET.md 8: |mean(v sin(...))|
    left, right = amp[:, 0] + amp[:, 1], amp[:, 2] + amp[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        imbalance = (right - left) / (right + left)
    bearing, fov_reason = model.qrx.angle_of(np.where(np.isfinite(imbalance), imbalance, 2.0))
    # a link beyond the usable FoV (the response saturates there) has no bearing even where noise
    # pulls its saturated imbalance back inside the table (the link budget keeps such links to
    # the lens's FoV for their range; before, it cut them, bearing and range, at the usable FoV)
    usable = np.where(model.qrx.in_fov(sig.bearing_true_rad), Reason.OK, Reason.OUT_OF_FOV)
    bearing_reason = combine(detected, usable, fov_reason)
    bearing_std, range_std = predicted_stds(sig, model, single)
    ok_b, ok_r = bearing_reason == Reason.OK, detected == Reason.OK
    return LinkMeasurements(
        bearing_rad=np.where(ok_b, bearing, np.nan),
        bearing_std_rad=np.where(ok_b, bearing_std, np.nan),
        bearing_reason=bearing_reason,
        range_m=np.where(ok_r, range_m, np.nan),
        range_std_m=np.where(ok_r, range_std, np.nan),
        range_reason=detected,
        snr_window_db=np.where(sig.reason == Reason.OK, snr_db, np.nan),
        expected_reason=expected_reason(sig, model),
    )


@kernel
def _project(zq, ref, out):
    """out[i, q] = Re(zq[i, q] ref[i]) (the quadrant amplitudes on a unit reference phasor)."""
    for i in range(zq.shape[0]):
        for q in range(zq.shape[1]):
            out[i, q] = zq[i, q].real * ref[i].real - zq[i, q].imag * ref[i].imag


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
