"""What the measurement stage needs of each link over its measurement window.

The channel (:mod:`vvlp_sumo.channel`) is evaluated at the window's start and end; within the
window, tone amplitude and delay vary linearly (SUMO's motion is piecewise linear within a step,
and a 10 ms window is short against vehicle dynamics). With ``timing.channel_update =
"frozen_at_start"`` (survey) the end equals the start.

Signal model (PHYSICS.md 4, SURVEY_PRESET.md 7 and 9): quadrant q of the receiver carries the
photocurrent tone a_q(t) sin(2 pi f_e t - phi(t)) with a_q = gamma P_q / 2 and the round-trip
phase phi = 2 pi f_e * 2 tau: the target's unit returns the ego's tone (Bechadergue's
transponder scheme, co-located units by A2), so a phase measured against the ego's own tone gives
d = c phi / (4 pi f_e). The range ambiguity is c / (2 f_e) = 150 m at 1 MHz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..channel import ChannelModel, LinkBudget, LinkGeometry, link_budget, per_sample_noise_terms
from ..jit import kernel


@dataclass(frozen=True)
class LinkSignals:
    """Per-link tone parameters over one window (arrays over n links)."""

    amplitude_a: np.ndarray  # (n, 2, 4) quadrant tone amplitude at window start/end [A]
    delay_s: np.ndarray  # (n, 2) one-way delay at window start/end [s]
    noise_var_per_sample_a2: np.ndarray  # (n, 4) per quadrant, per ADC sample [A^2]
    single_noise_var_per_sample_a2: np.ndarray  # (n,) one front end with the whole link power
    bearing_true_rad: np.ndarray  # (n,) horizontal AoA at mid-window [rad]
    distance_true_m: np.ndarray  # (n,) 3-D distance at mid-window [m]
    reason: np.ndarray  # (n,) channel reason (OK where a link exists)
    #: (n, 4) window-average quadrant amplitude (exact for a linear ramp) [A]
    amplitude_mid_a: np.ndarray
    #: (n,) window-average tone amplitude of the summed quadrants [A]
    amplitude_total_a: np.ndarray
    #: (n,) window-average round-trip phase 4 pi f_e tau [rad]
    phase_mid_rad: np.ndarray
    #: (n, 4) variance of each I/Q component of a quadrant's lock-in amplitude estimate:
    #: 2 sigma_s^2 / N (= N0 / T for sigma_s^2 = N0 f_s / 2, PHYSICS.md 4) [A^2]
    lockin_var_per_component_a2: np.ndarray
    #: (n,) the same for the summed quadrants (independent noise: variances add) [A^2]
    range_lockin_var_per_component_a2: np.ndarray
    window_s: float
    tone_frequency_hz: float
    adc_rate_hz: float
    speed_of_light_m_per_s: float

    @property
    def n_samples(self) -> int:
        """ADC samples per window (the window holds a whole number of samples)."""
        return samples_per_window(self.window_s, self.adc_rate_hz)

    @property
    def single_lockin_var_per_component_a2(self) -> np.ndarray:
        """(n,) the same for one front end carrying the whole link power (single_channel)."""
        return 2 * self.single_noise_var_per_sample_a2 / self.n_samples


def samples_per_window(window_s: float, adc_rate_hz: float) -> int:
    """ADC samples per window (at least one; the window holds a whole number of samples)."""
    return max(1, int(round(window_s * adc_rate_hz)))


def link_signals(
    geom_start: LinkGeometry,
    geom_end: LinkGeometry | None,
    model: ChannelModel,
    weather: str | None = None,
    daylight: str | None = None,
    other_quadrant_power_w: np.ndarray | None = None,
) -> LinkSignals:
    """Channel at both ends of the window, reduced to what the measurements need.

    ``other_quadrant_power_w`` (n, 4): optical power that other lights (e.g. the target's second
    TX, in its own frequency band by A4) put on the same receiver's quadrants. It does not enter
    this link's lock-in, but its shot noise does (SURVEY_PRESET.md 7: K_P (P_q,txL + P_q,txR)).
    """
    lb0, lb1, geom_end = window_budgets(geom_start, geom_end, model, weather, daylight)
    return signals_from_budgets(lb0, lb1, geom_start, geom_end, model, daylight, other_quadrant_power_w)


def window_budgets(
    geom_start: LinkGeometry,
    geom_end: LinkGeometry | None,
    model: ChannelModel,
    weather: str | None = None,
    daylight: str | None = None,
):
    """(budget at the window's start, at its end, the end geometry actually used)."""
    if geom_end is None or model.cfg.timing.channel_frozen():
        geom_end = geom_start
    lb0 = link_budget(geom_start, model, weather, daylight)
    lb1 = lb0 if geom_end is geom_start else link_budget(geom_end, model, weather, daylight)
    return lb0, lb1, geom_end


def signals_from_budgets(
    lb0: LinkBudget,
    lb1: LinkBudget,
    geom_start: LinkGeometry,
    geom_end: LinkGeometry,
    model: ChannelModel,
    daylight: str | None = None,
    other_quadrant_power_w: np.ndarray | None = None,
    partner_light: bool = False,
) -> LinkSignals:
    """:func:`link_signals` from the two budgets of :func:`window_budgets` (one compiled pass,
    :func:`_signal_arrays`, and the true bearing's arctan2 as a numpy array operation).

    ``partner_light``: the links are face pairs' in (pair, rx, tx) order and each link's other
    light is its pair's other TX at the same receiver (link i ^ 1), window-averaged (instead of
    ``other_quadrant_power_w``)."""
    cfg = model.cfg
    n = len(lb0.reason)
    per_watt, floor = per_sample_noise_terms(cfg.daylight.background_a(daylight), cfg)
    other = np.empty((0, 4)) if other_quadrant_power_w is None else np.asarray(other_quadrant_power_w, float)
    window_s, adc_rate_hz = cfg.timing.window_length_s(), cfg.noise.adc_rate_hz
    amp, noise_var, single_var = np.empty((n, 2, 4)), np.empty((n, 4)), np.empty(n)
    delay, mid_xy, distance, reason = np.empty((n, 2)), np.empty((2, n)), np.empty(n), np.empty(n, np.int8)
    mid, total, phase, var, var_range = np.empty((n, 4)), np.empty(n), np.empty(n), np.empty((n, 4)), np.empty(n)
    _signal_arrays(
        lb0.quadrant_power_w,
        lb1.quadrant_power_w,
        lb0.delay_s,
        lb1.delay_s,
        np.asarray(lb0.reason, np.int8),
        np.asarray(lb1.reason, np.int8),
        geom_start.tx_xyz_m,
        geom_end.tx_xyz_m,
        cfg.qrx.responsivity_a_per_w / 2,
        per_watt,
        floor,
        other,
        partner_light,
        float(samples_per_window(window_s, adc_rate_hz)),
        2 * np.pi * cfg.tx.tone_frequency_hz,
        amp,
        delay,
        noise_var,
        single_var,
        mid_xy,
        distance,
        reason,
        mid,
        total,
        phase,
        var,
        var_range,
    )
    return LinkSignals(
        amplitude_a=amp,
        delay_s=delay,
        noise_var_per_sample_a2=noise_var,
        single_noise_var_per_sample_a2=single_var,
        bearing_true_rad=np.arctan2(mid_xy[0], mid_xy[1]),
        distance_true_m=distance,
        reason=reason,
        amplitude_mid_a=mid,
        amplitude_total_a=total,
        phase_mid_rad=phase,
        lockin_var_per_component_a2=var,
        range_lockin_var_per_component_a2=var_range,
        window_s=window_s,
        tone_frequency_hz=cfg.tx.tone_frequency_hz,
        adc_rate_hz=adc_rate_hz,
        speed_of_light_m_per_s=cfg.timing.speed_of_light_m_per_s,
    )


@kernel
def _signal_arrays(
    q0, q1, delay0, delay1, r0, r1, tx0, tx1, half_gamma, per_watt, floor, other, partner, n_samples, two_pi_f,  # in
    amp, delay, noise_var, single_var, mid_xy, distance, reason, mid, total_a, phase, var, var_range,  # out
):  # fmt: skip
    """Per link i: the quadrant tone amplitudes gamma P_q / 2 at the window's ends (0 where the
    start has no channel: no tone), the delays side by side, the per-sample noise variance
    a P + b of each quadrant's window-average power plus ``other``'s (when it has rows; with
    ``partner`` the window-average power of link i ^ 1) and of
    their sum (one front end with the whole power, :func:`per_sample_noise_terms`), the TX's
    mid-window (x, y) and 3-D distance, and the first non-OK of the two channel reasons; the
    window moments: each quadrant's mean amplitude (a_start + a_end) / 2, their sum, the lock-in
    variance 2 sigma_q^2 / N per I/Q component and its sum over the quadrants, and the
    mid-window phase 2 pi f_e (tau_start + tau_end)."""
    has_other = other.shape[0] > 0
    for i in range(q0.shape[0]):
        none = r0[i] != 0
        reason[i] = r0[i] if none else r1[i]
        delay[i, 0], delay[i, 1] = delay0[i], delay1[i]
        total = 0.0
        for q in range(4):
            amp[i, 0, q] = 0.0 if none else q0[i, q] * half_gamma
            amp[i, 1, q] = 0.0 if none else q1[i, q] * half_gamma
            p = 0.5 * (q0[i, q] + q1[i, q])
            if has_other:
                p = p + other[i, q]
            elif partner:
                p = p + 0.5 * (q0[i ^ 1, q] + q1[i ^ 1, q])
            noise_var[i, q] = per_watt * p + floor
            total = p if q == 0 else total + p
        single_var[i] = per_watt * total + floor
        for q in range(4):
            mid[i, q] = 0.5 * (amp[i, 0, q] + amp[i, 1, q])
            var[i, q] = 2.0 * noise_var[i, q] / n_samples
        total_a[i] = mid[i, 0] + mid[i, 1] + mid[i, 2] + mid[i, 3]
        var_range[i] = var[i, 0] + var[i, 1] + var[i, 2] + var[i, 3]
        phase[i] = two_pi_f * (delay0[i] + delay1[i])
        x, y, z = 0.5 * (tx0[i, 0] + tx1[i, 0]), 0.5 * (tx0[i, 1] + tx1[i, 1]), 0.5 * (tx0[i, 2] + tx1[i, 2])
        mid_xy[0, i], mid_xy[1, i] = x, y
        distance[i] = np.sqrt(x * x + y * y + z * z)
