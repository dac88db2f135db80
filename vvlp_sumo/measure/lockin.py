"""Coherent (lock-in / single-bin DFT) estimates of each quadrant's complex tone amplitude.

For a window of N samples at f_s, zeta_q = j (2/N) sum_k r_q[k] exp(-j 2 pi f_e t_k), so that a
noiseless tone a sin(2 pi f_e t - phi) gives zeta = a exp(-j phi) (whole number of cycles).
Noise adds an independent complex Gaussian with variance 2 sigma_s^2 / N per component.

Two fidelities produce the same quantities (PHYSICS.md 4):

* :func:`waveform_lockin` synthesises the sampled quadrant currents (linearly varying amplitude
  and delay across the window), adds sampled noise and runs the DFT; it also returns the
  survey's mean-of-angles phase of the summed signal when asked.
* :func:`analytic_lockin` draws zeta directly from its sampling distribution (window-average
  amplitude and phase); no per-sample work.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import hilbert

from ..jit import kernel
from .signals import LinkSignals

#: Largest number of (link x channel x sample) values synthesised at once [values] (~80 MB).
_WAVEFORM_CHUNK_VALUES = 10_000_000


def analytic_lockin(sig: LinkSignals, rng: np.random.Generator, single_channel: bool) -> tuple[np.ndarray, np.ndarray]:
    """Draw (zeta_quadrants (n, 4), zeta_range (n,)) from their sampling distribution.

    ``zeta_range`` is the sum over quadrants, or with ``single_channel`` an independent front end
    that carries the whole link amplitude (the survey's ES1 set-up).
    """
    n = sig.amplitude_a.shape[0]
    noise_re, noise_im = rng.standard_normal((n, 4)), rng.standard_normal((n, 4))
    zq, zr = np.empty((n, 4), complex), np.empty(n, complex)
    _draw_quadrants(sig.amplitude_mid_a, sig.phase_mid_rad, sig.lockin_var_per_component_a2, noise_re, noise_im, zq, zr)
    if not single_channel:
        return zq, zr
    sd1 = np.sqrt(sig.single_lockin_var_per_component_a2)
    z1 = (
        sig.amplitude_total_a * np.exp(-1j * sig.phase_mid_rad)
        + (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * sd1
    )
    return zq, z1


@kernel
def _draw_quadrants(amp_a, phase_rad, var_a2, noise_re, noise_im, zq, zr):
    """zq[i, q] = amp[i, q] exp(-j phase[i]) + sqrt(var[i, q]) (noise_re + j noise_im)[i, q];
    zr[i] = sum_q zq[i, q] (the summed range signal)."""
    for i in range(amp_a.shape[0]):
        rot = complex(np.cos(phase_rad[i]), -np.sin(phase_rad[i]))
        total = 0j
        for q in range(4):
            sd = np.sqrt(var_a2[i, q])
            z = amp_a[i, q] * rot + complex(noise_re[i, q] * sd, noise_im[i, q] * sd)
            zq[i, q] = z
            total += z
        zr[i] = total


def waveform_lockin(
    sig: LinkSignals, rng: np.random.Generator, single_channel: bool, mean_of_angles: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Synthesise the sampled currents and estimate (zeta_quadrants, zeta_range, phase_moa).

    ``phase_moa`` is the survey's range phase (SURVEY_PRESET.md 9): both the received range
    signal and the ego's reference tone made analytic by zeroing the lower half-spectrum, then
    the mean over samples of angle(z1 conj(z2)); NaN unless ``mean_of_angles``.
    """
    n_links = sig.amplitude_a.shape[0]
    n = sig.n_samples
    t = np.arange(n) / sig.adc_rate_hz
    w = 2 * np.pi * sig.tone_frequency_hz
    frac = t / sig.window_s
    ref = np.exp(-1j * w * t)
    n_channels = 5 if single_channel else 4
    chunk = max(1, _WAVEFORM_CHUNK_VALUES // (n_channels * n))
    zq = np.empty((n_links, 4), complex)
    zr = np.empty(n_links, complex)
    moa = np.full(n_links, np.nan)
    for lo in range(0, n_links, chunk):
        s = slice(lo, min(lo + chunk, n_links))
        a0, a1 = sig.amplitude_a[s, 0], sig.amplitude_a[s, 1]  # (m, 4)
        tau0, tau1 = sig.delay_s[s, 0], sig.delay_s[s, 1]  # (m,)
        phase = 2 * w * (tau0[:, None] + (tau1 - tau0)[:, None] * frac)  # (m, n) round trip
        tone = np.sin(w * t - phase)  # (m, n)
        amp = a0[:, :, None] + (a1 - a0)[:, :, None] * frac  # (m, 4, n)
        sd = np.sqrt(sig.noise_var_per_sample_a2[s])[:, :, None]
        r = amp * tone[:, None, :] + rng.standard_normal(amp.shape) * sd
        zq[s] = 1j * (2.0 / n) * (r @ ref)
        if single_channel:
            sd1 = np.sqrt(sig.single_noise_var_per_sample_a2[s])[:, None]
            r_range = amp.sum(axis=1) * tone + rng.standard_normal(tone.shape) * sd1
            zr[s] = 1j * (2.0 / n) * (r_range @ ref)
        else:
            r_range = r.sum(axis=1)
            zr[s] = zq[s].sum(axis=-1)
        if mean_of_angles:
            z1 = hilbert(r_range, axis=-1)
            z2 = hilbert(np.sin(w * t))
            moa[s] = -np.mean(np.angle(z1 * np.conj(z2)), axis=-1)
    return zq, zr, moa
